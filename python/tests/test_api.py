"""The package's surface: every public name documented, the type stubs (__init__.pyi)
matching the signatures of __init__.py, the installed files present."""

import ast
import inspect
from pathlib import Path

import edgegroups as eg
from conftest import SOURCE_DIR

STUB = Path(eg.__file__).with_name("__init__.pyi")


def stub_definitions():
    tree = ast.parse(STUB.read_text())
    return {node.name: node for node in tree.body if isinstance(node, (ast.FunctionDef, ast.ClassDef))}


def parameters_of_stub(function):
    args = function.args
    return ([a.arg for a in args.posonlyargs + args.args], [a.arg for a in args.kwonlyargs],
            len(args.defaults) + sum(d is not None for d in args.kw_defaults))


def parameters_of(function):
    params = inspect.signature(function).parameters.values()
    positional = [p.name for p in params if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    keyword = [p.name for p in params if p.kind == p.KEYWORD_ONLY]
    return positional, keyword, sum(p.default is not p.empty for p in params)


def test_every_public_name_is_documented_and_stubbed():
    stubs = stub_definitions()
    for name in eg.__all__:
        obj = getattr(eg, name)
        assert inspect.getdoc(obj), name
        assert name in stubs, name
    assert set(stubs) == set(eg.__all__)
    assert "volume[z, y, x]" in eg.__doc__ and "volume[x, y, z]" in eg.__doc__


def test_stub_signatures_match():
    stubs = stub_definitions()
    for name in eg.__all__:
        obj = getattr(eg, name)
        if inspect.isfunction(obj):
            assert parameters_of_stub(stubs[name]) == parameters_of(obj), name
    init = next(n for n in stubs["Mesh"].body if isinstance(n, ast.FunctionDef) and n.name == "__init__")
    assert parameters_of_stub(init) == parameters_of(eg.Mesh.__init__)


def test_exceptions():
    assert issubclass(eg.Cancelled, Exception) and not issubclass(eg.Cancelled, ValueError)
    assert issubclass(eg.InvalidInputError, ValueError)
    assert eg.Cancelled.__module__ == "edgegroups" and eg.InvalidInputError.__module__ == "edgegroups"


def test_version_is_the_projects():
    cmake = (SOURCE_DIR / "CMakeLists.txt").read_text()
    assert "project(edgegroups VERSION {} ".format(eg.__version__) in cmake


def test_package_files():
    package = Path(eg.__file__).parent
    assert (package / "py.typed").exists() and STUB.exists()
    assert len(list(package.glob("_edgegroups*.so"))) == 1
