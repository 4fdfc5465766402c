# Type stubs of the edgegroups package (python/edgegroups/__init__.py has the docstrings;
# python/tests/test_api.py checks that these signatures match it).
import os
from typing import Any, Callable, Literal, Optional, Sequence, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

__version__: str

_Path = Union[str, os.PathLike[str]]
_Triple = Sequence[float]
_Progress = Optional[Callable[[float], Optional[bool]]]
_VoxelDType = Union[str, npt.DTypeLike]
_Mode = Literal["quality", "plain"]
_CellName = Literal["cube", "kuhn", "bcc"]
_TableName = Literal["classic", "edgegroup", "dynamic"]
_MacetName = Literal["none", "projection", "transform", "warp"]
_Box = Union[Sequence[int], Sequence[Sequence[int]]]

class Cancelled(Exception): ...
class InvalidInputError(ValueError): ...

class Mesh:
    vertices: npt.NDArray[np.float32]
    faces: npt.NDArray[np.uint32]
    normals: Optional[npt.NDArray[np.float32]]
    face_groups: Optional[npt.NDArray[np.uint8]]
    values: Optional[npt.NDArray[np.float32]]
    stats: Optional[dict[str, Any]]
    def __init__(
        self,
        vertices: npt.ArrayLike,
        faces: npt.ArrayLike,
        normals: Optional[npt.ArrayLike] = None,
        face_groups: Optional[npt.ArrayLike] = None,
        values: Optional[npt.ArrayLike] = None,
        stats: Optional[dict[str, Any]] = None,
    ) -> None: ...

@overload
def extract(
    volume: npt.NDArray[Any],
    iso: float,
    *,
    spacing: _Triple = (1.0, 1.0, 1.0),
    origin: _Triple = (0.0, 0.0, 0.0),
    direction: Optional[npt.ArrayLike] = None,
    mode: _Mode = "quality",
    cell: _CellName = "cube",
    table: Optional[_TableName] = None,
    displace: Union[float, bool, None] = None,
    macet: Optional[_MacetName] = None,
    macet_strength: Optional[float] = None,
    macet_max_move: Optional[float] = None,
    macet_distance: Optional[float] = None,
    repair: Optional[bool] = None,
    repair_threshold: Optional[float] = None,
    repair_passes: Optional[int] = None,
    normals: bool = False,
    face_groups: bool = False,
    values: Optional[npt.NDArray[Any]] = None,
    box: Optional[_Box] = None,
    threads: int = 0,
    progress: _Progress = None,
) -> Mesh: ...
@overload
def extract(
    volume: npt.NDArray[Any],
    iso: Sequence[float],
    *,
    spacing: _Triple = (1.0, 1.0, 1.0),
    origin: _Triple = (0.0, 0.0, 0.0),
    direction: Optional[npt.ArrayLike] = None,
    mode: _Mode = "quality",
    cell: _CellName = "cube",
    table: Optional[_TableName] = None,
    displace: Union[float, bool, None] = None,
    macet: Optional[_MacetName] = None,
    macet_strength: Optional[float] = None,
    macet_max_move: Optional[float] = None,
    macet_distance: Optional[float] = None,
    repair: Optional[bool] = None,
    repair_threshold: Optional[float] = None,
    repair_passes: Optional[int] = None,
    normals: bool = False,
    face_groups: bool = False,
    values: Optional[npt.NDArray[Any]] = None,
    box: Optional[_Box] = None,
    threads: int = 0,
    progress: _Progress = None,
) -> list[Mesh]: ...
def extract_file(
    input: _Path,
    output: _Path,
    iso: Union[float, Sequence[float]],
    *,
    memory_limit: Union[int, str, None] = None,
    brick: Optional[int] = None,
    dims: Optional[Sequence[int]] = None,
    dtype: Optional[_VoxelDType] = None,
    spacing: Optional[_Triple] = None,
    origin: Optional[_Triple] = None,
    draco_bits: int = 16,
    draco: bool = True,
    mode: _Mode = "quality",
    cell: _CellName = "cube",
    table: Optional[_TableName] = None,
    displace: Union[float, bool, None] = None,
    macet: Optional[_MacetName] = None,
    macet_strength: Optional[float] = None,
    macet_max_move: Optional[float] = None,
    macet_distance: Optional[float] = None,
    repair: Optional[bool] = None,
    repair_threshold: Optional[float] = None,
    repair_passes: Optional[int] = None,
    normals: bool = False,
    face_groups: bool = False,
    values: Optional[_Path] = None,
    box: Optional[_Box] = None,
    threads: int = 0,
    progress: _Progress = None,
) -> Union[dict[str, Any], list[dict[str, Any]]]: ...
def read_volume(
    path: _Path,
    *,
    dims: Optional[Sequence[int]] = None,
    dtype: Optional[_VoxelDType] = None,
    spacing: Optional[_Triple] = None,
    origin: Optional[_Triple] = None,
    with_direction: bool = False,
) -> Union[
    Tuple[npt.NDArray[Any], Tuple[float, float, float], Tuple[float, float, float]],
    Tuple[npt.NDArray[Any], Tuple[float, float, float], Tuple[float, float, float], npt.NDArray[np.float64]],
]: ...
def write_mesh(mesh: Mesh, path: _Path, *, draco_bits: int = 16, draco: bool = True) -> None: ...
def read_mesh(path: _Path) -> Mesh: ...
def quality(
    mesh: Mesh,
    volume: Optional[npt.NDArray[Any]] = None,
    iso: Optional[float] = None,
    *,
    spacing: _Triple = (1.0, 1.0, 1.0),
    origin: _Triple = (0.0, 0.0, 0.0),
) -> dict[str, Any]: ...
def groups(
    cell: Literal["cube", "bcc", "kuhn", "all"] = "cube", *, samples: int = 101
) -> dict[str, list[dict[str, Any]]]: ...
def brick(
    input: _Path,
    output: _Path,
    *,
    brick: int = 64,
    compression: Literal["blosc", "zip", "none"] = "blosc",
    apron: bool = True,
    index: bool = True,
    dims: Optional[Sequence[int]] = None,
    dtype: Optional[_VoxelDType] = None,
    spacing: Optional[_Triple] = None,
    origin: Optional[_Triple] = None,
    progress: _Progress = None,
) -> dict[str, Any]: ...
