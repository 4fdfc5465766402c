"""edgegroups: isosurface extraction with well-shaped triangles.

Python bindings of the edgegroups C++ library: multithreaded Marching Cubes whose meshes
are welded, watertight on closed surfaces and consistently oriented, in a quality mode
(the default) that keeps every triangle's radius ratio at 0.35 or more on the usual CT
volumes, with the edge-group analysis of Dietrich et al. (IEEE Vis 2008).

    >>> import edgegroups as eg
    >>> volume, spacing, origin = eg.read_volume("bonsai_256x256x256_uint8.raw.gz")
    >>> mesh = eg.extract(volume, 49.5, spacing=spacing, origin=origin)
    >>> eg.write_mesh(mesh, "bonsai.ply")
    >>> mesh.stats["quality"]["min"]

Axis convention: x is the fastest axis in memory, as in the C++ library. A C-contiguous
array is indexed ``volume[z, y, x]`` (shape (Z, Y, X): NumPy's default, and what
read_volume returns); an F-contiguous array ``volume[x, y, z]`` (shape (X, Y, Z): e.g.
``volume.T``, or the arrays nibabel returns). Both are used in place, without a copy.
Every per-axis triple -- spacing, origin, dims, vertices, normals -- is (x, y, z).
So skimage.measure.marching_cubes(volume, spacing=(sz, sy, sx)) on a C-ordered volume
gives the vertices of extract(volume, spacing=(sx, sy, sz), mode="plain") with the
columns reversed (``verts[:, ::-1]``). Note that np.asfortranarray(volume) keeps the
indexing but moves x to the first axis of memory: transpose (``volume.T``) instead.

World position of sample (i, j, k) = origin + (i, j, k) * spacing. A sample is below the
surface when its value < iso. Triangles are wound so that their normals point toward
decreasing values (-grad f); ``normals=True`` gives -grad f / |grad f| per vertex.

Errors: ValueError for bad arguments and unsupported inputs (InvalidInputError, a
ValueError, for malformed data), OSError for files that cannot be read or written,
Cancelled when a progress callback returns False, KeyboardInterrupt for Ctrl-C,
RuntimeError for internal errors; the messages are the command line's. The GIL is
released while the C++ code runs, so extractions in several Python threads run at once.
"""

from __future__ import annotations

import os
import warnings

import numpy as np

from . import _edgegroups as _ext
from ._edgegroups import Cancelled, InvalidInputError

__version__ = _ext.__version__

__all__ = [
    "Cancelled",
    "InvalidInputError",
    "Mesh",
    "brick",
    "extract",
    "extract_file",
    "groups",
    "quality",
    "read_mesh",
    "read_volume",
    "write_mesh",
]


class Mesh:
    """A triangle mesh: what extract and read_mesh return, what write_mesh and quality take.

    Attributes:
        vertices: (N, 3) float32, world coordinates (x, y, z).
        faces: (M, 3) uint32, vertex indices; each triangle's right-hand normal points
            toward decreasing values.
        normals: (N, 3) float32 unit normals along -grad f, or None.
        face_groups: (M,) uint8, each triangle's edge group (cube 0-7, kuhn 0-9, bcc 0-3),
            or None.
        values: (N,) float32, a second volume sampled at every vertex (extract's
            ``values``: trilinear in the cell holding the vertex), or None.
        stats: the extraction's report, the same dict as ``edgegroups extract --stats``
            writes (triangles, vertices, quality, topology, timing, input, isovalue, table,
            cell, cut_policy, repair, edge_groups, isovalue_error), or None. The isovalue
            distance is quality(mesh, volume, iso)'s.
    """

    __slots__ = ("vertices", "faces", "normals", "face_groups", "values", "stats")

    def __init__(self, vertices, faces, normals=None, face_groups=None, values=None, stats=None):
        self.vertices = vertices
        self.faces = faces
        self.normals = normals
        self.face_groups = face_groups
        self.values = values
        self.stats = stats

    def __repr__(self):
        extras = [name for name in ("normals", "face_groups", "values", "stats") if getattr(self, name) is not None]
        return "Mesh({} vertices, {} triangles{})".format(
            len(self.vertices), len(self.faces), "".join(", " + name for name in extras))


def _options(mode, cell, table, displace, macet, macet_strength, macet_max_move, macet_distance, repair,
             repair_threshold, repair_passes, normals, face_groups, threads, box=None):
    # displace=True is the paper's gain (as `--displace` without a value), False none.
    if displace is True:
        displace = 0.3
    elif displace is False:
        displace = 0.0
    return dict(mode=mode, cell=cell, table=table, displace=displace, macet=macet, macet_strength=macet_strength,
                macet_max_move=macet_max_move, macet_distance=macet_distance, repair=repair,
                repair_threshold=repair_threshold, repair_passes=repair_passes, normals=normals,
                face_groups=face_groups, threads=threads, box=_box(box))


def _box(box):
    """box as six ints (x0, y0, z0, x1, y1, z1), from that or from ((x0, y0, z0), (x1, y1, z1))."""
    if box is None:
        return None
    try:
        flat = [int(v) for part in box for v in (part if hasattr(part, "__len__") else (part,))]
    except (TypeError, ValueError):
        flat = []
    if len(flat) != 6:
        raise TypeError("box must be (x0, y0, z0, x1, y1, z1) or ((x0, y0, z0), (x1, y1, z1)), got {!r}".format(box))
    return tuple(flat)


def _isovalues(iso):
    """(values as floats, whether several were given)."""
    if np.ndim(iso) == 0:
        return [float(iso)], False
    values = [float(v) for v in np.asarray(iso, dtype=float).ravel()]
    if not values:
        raise ValueError("iso must be a number or a non-empty sequence of numbers")
    return values, True


def _read_options(dims, dtype, spacing, origin):
    if dtype is not None and not isinstance(dtype, str):
        dtype = np.dtype(dtype).name
    return dict(dims=dims, dtype=dtype, spacing=spacing, origin=origin)


def _triple(name, value):
    try:
        x, y, z = (float(v) for v in value)
    except (TypeError, ValueError):
        raise TypeError("{} must be three numbers (x, y, z), got {!r}".format(name, value)) from None
    return x, y, z


def _direction(direction):
    """A direction matrix as the library takes it: nine numbers, row by row."""
    if direction is None:
        return (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
    try:
        matrix = np.asarray(direction, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError("direction must be a 3x3 matrix of numbers, got {!r}".format(direction)) from None
    if matrix.shape != (3, 3):
        raise ValueError("direction must be a 3x3 matrix, got shape {}".format(matrix.shape))
    return tuple(float(v) for v in matrix.ravel())


def _progress(progress):
    if progress is not None and not callable(progress):
        raise TypeError("progress must be a callable taking the fraction done, or None")
    return progress


def _warn(messages):
    for message in messages:
        warnings.warn(message, stacklevel=3)


def extract(volume, iso, *, spacing=(1.0, 1.0, 1.0), origin=(0.0, 0.0, 0.0), direction=None, mode="quality", cell="cube",
            table=None, displace=None, macet=None, macet_strength=None, macet_max_move=None, macet_distance=None,
            repair=None, repair_threshold=None, repair_passes=None, normals=False, face_groups=False, values=None,
            box=None, threads=0, progress=None):
    """Extracts the isosurface of a volume in memory and measures it.

    Args:
        volume: a 3-D NumPy array, C- or F-contiguous (used in place, never copied), of
            dtype uint8, int8, uint16, int16, uint32, int32, float32 or float64 in native
            byte order. C order is volume[z, y, x], F order volume[x, y, z] (the module's
            docstring has the axis convention).
        iso: the isovalue; samples below it are inside. A sequence of isovalues gives a
            list of meshes, one per value.
        spacing, origin: (x, y, z) world placement of the samples.
        direction: None (axis-aligned) or a 3x3 matrix whose column a is the unit
            direction of index axis a (x, y, z), as read_volume(..., with_direction=True)
            returns it: sample (i, j, k) is at origin + direction @ ((i, j, k) * spacing).
            Normals follow, and a mirror keeps the triangles' orientation rule.
        mode: "quality" (the default: dynamic table, displaced cut points, Macet's
            grid-point warp, the repair pass) or "plain" (classic Marching
            Cubes: Bourke's table, linear cut points, the fastest). Options given
            explicitly override the mode's, as on the command line.
        cell: "cube" (Marching Cubes), "kuhn" or "bcc" (Marching Tetrahedra).
        table: "classic", "edgegroup" or "dynamic".
        displace: Perlin gain on the cut parameters in [0, 1) (True: 0.3, False: 0).
        macet: "none", "projection", "transform" or "warp"; macet_strength in (0, 1],
            macet_max_move in cells, macet_distance (the warp's trigger) in (0, 1] cells.
        repair: the repair pass on or off; repair_threshold in (0, 1]; repair_passes >= 1.
        normals: also compute per-vertex normals.
        face_groups: keep each triangle's edge group in Mesh.face_groups (the report
            counts them either way).
        values: a second volume of the same shape (any supported dtype, the same memory
            order as volume), sampled at every vertex by trilinear interpolation in the
            cell holding it: Mesh.values (float32).
        box: a region of interest (x0, y0, z0, x1, y1, z1) in index space, the samples
            x0 <= x < x1 (likewise y, z) -- note the (x, y, z) order, the reverse of a
            C-ordered array's indices. The mesh is the part of the whole-volume mesh in
            the box's cells (the samples around it are read for gradients; with the
            repair pass the box is repaired with a margin and cropped).
        threads: worker threads (0: all cores).
        progress: called with the fraction done in [0, 1] about every 50 ms on the
            calling thread, over the extraction, the repair pass and the measurements
            (and every isovalue); returning False cancels (raises Cancelled). Ctrl-C
            cancels with KeyboardInterrupt, with or without a callback. Both are looked
            at while the cells are extracted and between the stages.

    Returns:
        A Mesh with vertices, faces, normals (or None), face_groups (or None), values
        (or None) and stats; a list of them for a sequence of isovalues. A warning is
        issued when an isovalue is outside the data (the mesh is empty).
    """
    options = _options(mode, cell, table, displace, macet, macet_strength, macet_max_move, macet_distance, repair,
                       repair_threshold, repair_passes, normals, face_groups, threads, box)
    if not isinstance(volume, np.ndarray):
        raise TypeError("volume must be a NumPy array, got " + type(volume).__name__)
    if values is not None and not isinstance(values, np.ndarray):
        raise TypeError("values must be a NumPy array, got " + type(values).__name__)
    if values is not None and values.shape != volume.shape:
        raise ValueError("values must have the volume's shape {}, got {}".format(volume.shape, values.shape))
    matrix = _direction(direction)
    isos, several = _isovalues(iso)
    progress = _progress(progress)
    meshes = []
    for i, value in enumerate(isos):
        step = progress
        if progress is not None and several:
            step = (lambda i: lambda f: progress((i + f) / len(isos)))(i)
        arrays, stats, messages = _ext.extract(volume, value, _triple("spacing", spacing), _triple("origin", origin),
                                               matrix, options, values, step)
        _warn(messages)
        meshes.append(Mesh(*arrays, stats=stats))
    return meshes if several else meshes[0]


def extract_file(input, output, iso, *, memory_limit=None, brick=None, dims=None, dtype=None, spacing=None,
                 origin=None, draco_bits=16, draco=True, mode="quality", cell="cube", table=None, displace=None,
                 macet=None, macet_strength=None, macet_max_move=None, macet_distance=None, repair=None,
                 repair_threshold=None, repair_passes=None, normals=False, face_groups=False, values=None, box=None,
                 threads=0, progress=None):
    """Extracts from a volume file into a mesh file, as ``edgegroups extract INPUT -o OUTPUT``.

    The input is any volume file read_volume reads, or a .vdb (from brick, or another
    tool's scalar grid); the output's format follows its extension (.ply, .obj, .stl,
    .drc, .glb), written all or nothing; an option the format cannot carry (normals in
    .stl, face groups or values in .obj or .stl, face groups in a Draco .glb) raises
    ValueError before any work. With memory_limit (bytes, or a size such as "512M")
    or brick (cells per brick edge), or for a .vdb input, the extraction runs out of
    core: only the bricks the surface crosses are read and the welded mesh streams to
    the output (the same mesh as in core). dims, dtype, spacing and origin are the raw
    file overrides of read_volume; draco_bits the .drc and .glb position quantization;
    draco=False writes a .glb with plain buffers; values a second volume file on the
    same grid sampled at every vertex; the other options are extract's. A sequence of
    isovalues reads the volume once (in core) and writes one mesh per value: output
    must then contain "{iso}" (e.g. "out_{iso}.ply"). progress sees the whole run:
    reading, extracting, repairing, measuring and writing.

    Returns:
        The report, the same dict as ``edgegroups extract --stats`` writes (with a
        "bricks" entry out of core); a list of them for a sequence of isovalues.
    """
    options = _options(mode, cell, table, displace, macet, macet_strength, macet_max_move, macet_distance, repair,
                       repair_threshold, repair_passes, normals, face_groups, threads, box)
    if memory_limit is not None and not isinstance(memory_limit, (int, str)):
        raise TypeError("memory_limit must be a size in bytes or a text like '512M'")
    isos, several = _isovalues(iso)
    results = _ext.extract_file(os.fspath(input), os.fspath(output), isos,
                                _read_options(dims, dtype, spacing, origin), options, memory_limit, brick,
                                int(draco_bits), bool(draco), "" if values is None else os.fspath(values),
                                _progress(progress))
    reports = []
    for stats, messages in results:
        _warn(messages)
        reports.append(stats)
    return reports if several else reports[0]


def read_volume(path, *, dims=None, dtype=None, spacing=None, origin=None, with_direction=False):
    """Reads a volume file: .raw, .raw.gz, .nrrd, .nhdr, .mhd, .mha.

    A raw file needs dims (X, Y, Z) and dtype, given here or in an Open SciVis style
    name NAME_XxYxZ_TYPE.raw[.gz]; spacing and origin (x, y, z) override the file's.

    Returns:
        (volume, spacing, origin): volume a C-ordered array of shape (Z, Y, X), indexed
        volume[z, y, x], that extract uses as it is; spacing and origin (x, y, z) tuples.
        With with_direction=True, (volume, spacing, origin, direction): direction the
        file's 3x3 direction matrix (NRRD space directions, MetaImage TransformMatrix;
        the identity for raw files), column a the unit direction of index axis a. Pass
        it to extract(direction=...) to place an oriented volume's mesh in world space
        (as extract_file does); without it the mesh is in the axis-aligned frame.
    """
    volume, file_spacing, file_origin, direction = _ext.read_volume(os.fspath(path),
                                                                    _read_options(dims, dtype, spacing, origin))
    if with_direction:
        return volume, tuple(file_spacing), tuple(file_origin), np.array(direction, dtype=np.float64).reshape(3, 3)
    return volume, tuple(file_spacing), tuple(file_origin)


def _mesh_arrays(mesh):
    """The mesh's arrays in the types the library takes (copies only where they differ)."""
    vertices = np.ascontiguousarray(mesh.vertices, dtype=np.float32)
    if vertices.size == 0:
        vertices = vertices.reshape(0, 3)
    if vertices.ndim != 2 or vertices.shape[1] != 3:
        raise ValueError("mesh.vertices must be an N x 3 array, got shape {}".format(vertices.shape))
    faces = np.asarray(mesh.faces)
    if faces.size == 0:
        faces = np.zeros((0, 3), dtype=np.uint32)
    if faces.dtype.kind not in "iu":
        raise ValueError("mesh.faces must hold integer vertex indices, got dtype {}".format(faces.dtype))
    if faces.ndim != 2 or faces.shape[1] != 3:
        raise ValueError("mesh.faces must be an M x 3 array, got shape {}".format(faces.shape))
    if faces.size and (faces.min() < 0 or faces.max() > np.iinfo(np.uint32).max):
        raise ValueError("mesh.faces holds an index outside 0..2^32-1")
    faces = np.ascontiguousarray(faces, dtype=np.uint32)
    normals = getattr(mesh, "normals", None)
    if normals is not None:
        normals = np.ascontiguousarray(normals, dtype=np.float32)
    groups = getattr(mesh, "face_groups", None)
    if groups is not None:
        groups = np.ascontiguousarray(groups, dtype=np.uint8)
    values = getattr(mesh, "values", None)
    if values is not None:
        values = np.ascontiguousarray(values, dtype=np.float32)
    return vertices, faces, normals, groups, values


def write_mesh(mesh, path, *, draco_bits=16, draco=True):
    """Writes a mesh file by extension: .ply (binary; normals, values and face groups
    when present), .obj (normals), .stl (binary), .drc (Draco: positions quantized to
    draco_bits, normals, values, face groups in the metadata) or .glb (binary glTF:
    Draco-compressed, or with draco=False plain buffers, where face groups become one
    primitive per group).

    mesh is a Mesh, or anything with vertices (N x 3) and faces (M x 3 integers) and
    optionally normals, face_groups and values. What the format cannot carry is left out
    with a warning. The file is written to a temporary file and renamed: a failure
    leaves nothing.
    """
    vertices, faces, normals, groups, values = _mesh_arrays(mesh)
    path = os.fspath(path)
    carries = _ext.format_carries(path, bool(draco))
    dropped = [name.replace("_", " ") for name, array in (("normals", normals), ("values", values),
                                                            ("face_groups", groups))
               if array is not None and not carries[name]]
    if "face groups" in dropped and path.lower().endswith(".glb"):
        raise ValueError("cannot write {}: face groups in a .glb need plain buffers (draco=False)".format(path))
    if dropped:
        warnings.warn("{} cannot carry {}: not written to {}".format(carries["format"], " and ".join(dropped), path),
                      stacklevel=2)
        normals = None if "normals" in dropped else normals
        values = None if "values" in dropped else values
        groups = None if "face groups" in dropped else groups
    _ext.write_mesh(path, vertices, faces, normals, groups, values, int(draco_bits), bool(draco))


def read_mesh(path):
    """Reads a mesh file: PLY (ascii or binary), OBJ, STL (corners welded by exact
    position), Draco or binary glTF (.glb). Returns a Mesh (stats None) with the
    normals, face groups and values the file has."""
    return Mesh(*_ext.read_mesh(os.fspath(path)))


def quality(mesh, volume=None, iso=None, *, spacing=(1.0, 1.0, 1.0), origin=(0.0, 0.0, 0.0)):
    """The quality and topology report of any mesh, as ``edgegroups quality MESH --json``.

    Returns {"triangles", "vertices", "quality": {"min", "p01", "mean", "below_0_1",
    "degenerate", "histogram"}, "topology": {...}}; with volume and iso (the volume the
    mesh came from, placed by spacing and origin as for extract) also "isovalue_error"
    and "isovalue_distance" ({"max", "mean", "samples_per_triangle", "samples", "capped",
    "cap"}: the distance in voxels to the tricubic Catmull-Rom isosurface).
    """
    if (volume is None) != (iso is None):
        raise ValueError("quality needs both volume and iso, or neither")
    if volume is not None and not isinstance(volume, np.ndarray):
        raise TypeError("volume must be a NumPy array, got " + type(volume).__name__)
    vertices, faces = _mesh_arrays(mesh)[:2]
    return _ext.quality(vertices, faces, volume, 0.0 if iso is None else float(iso), _triple("spacing", spacing),
                        _triple("origin", origin))


_GROUP_TABLES = {
    "cube": ("cube", "cube_transformed"),
    "bcc": ("bcc",),
    "kuhn": ("kuhn",),
    "all": ("cube", "cube_transformed", "bcc", "kuhn"),
}


def groups(cell="cube", *, samples=101):
    """The quality bounds of the edge groups, as ``edgegroups groups --json --cell CELL``.

    cell "cube" gives {"cube": Table 1, "cube_transformed": Table 4} of the paper, "bcc"
    and "kuhn" Table 5's {"bcc": ...} or {"kuhn": ...}, "all" all four. Each table is a
    list with one dict per group: group, min, max, mean, below_0_05, below_0_1,
    below_0_2, histogram (20 fractions over [0, 1]), from samples^3 cut parameters.
    """
    if cell not in _GROUP_TABLES:
        raise ValueError("unknown cell '{}' (use cube, bcc, kuhn or all)".format(cell))
    return {name: _ext.group_table(name, int(samples)) for name in _GROUP_TABLES[cell]}


def brick(input, output, *, brick=64, compression="blosc", apron=True, index=True, dims=None, dtype=None,
          spacing=None, origin=None, progress=None):
    """Converts a volume file into a bricked OpenVDB file, as ``edgegroups brick``.

    The .vdb keeps every value exactly, with the per-brick value ranges that let
    extract_file read only the bricks the surface crosses. brick: cells per brick edge
    for the stored ranges (32 or 64 are what extract_file picks up); compression "blosc",
    "zip" or "none"; apron=False: no apron beside each tile (``--no-apron``: a brick read
    with its halo then reads neighbouring tiles; for comparing sizes); index=False: no grid
    index (``--no-index``: opening walks every grid's descriptor); dims, dtype, spacing,
    origin as for read_volume; progress as for extract. Returns a dict: dims, dtype,
    brick, bricks, grids, tile, leaves, tiles, bytes_in, bytes_out, seconds,
    mb_per_second, apron_bytes.
    """
    return _ext.brick(os.fspath(input), os.fspath(output), _read_options(dims, dtype, spacing, origin), int(brick),
                      compression, bool(apron), bool(index), _progress(progress))
