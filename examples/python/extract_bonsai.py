#!/usr/bin/python3
"""Extracts the Bonsai's isosurface with edgegroups and renders it to a PNG, headless.

    /usr/bin/python3 examples/python/extract_bonsai.py [DATA_DIR] [-o bonsai.png] [--mesh bonsai.ply]

DATA_DIR holds bonsai_256x256x256_uint8.raw.gz (default: ../shared/data next to the
repository). --volume and --iso pick another volume, e.g. the bundled Silicium:
    examples/python/extract_bonsai.py data --volume silicium_98x34x34_uint8.raw.gz --iso 140.5
The mesh is shaded by the angle of its normals (-grad f, pointing out of the bright
tree) to a light, and drawn with matplotlib's Agg backend, farthest triangles first.
"""

import argparse
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # headless: no display needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import PolyCollection  # noqa: E402

import edgegroups as eg  # noqa: E402

REPOSITORY = Path(__file__).resolve().parents[2]


# World axes cycled so that the chosen one points up (a rotation: handedness is kept).
UP_AXIS = {"x": [[0, 1, 0], [0, 0, 1], [1, 0, 0]], "y": [[0, 0, 1], [1, 0, 0], [0, 1, 0]],
           "z": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}


def view_rotation(azimuth_deg, elevation_deg, up_axis):
    """World (x, y, z) to view (right, up, depth toward the viewer)."""
    a, e = np.radians(azimuth_deg), np.radians(elevation_deg)
    right = np.array([np.cos(a), np.sin(a), 0.0])
    toward = np.array([np.sin(a) * np.cos(e), -np.cos(a) * np.cos(e), np.sin(e)])  # to the viewer
    up = np.cross(toward, right)  # (right, up, toward) is right-handed: no mirror image
    return np.stack([right, up, toward]) @ np.array(UP_AXIS[up_axis], dtype=float)


def render(mesh, path, up_axis="y", azimuth=30.0, elevation=20.0, size_px=900):
    """An orthographic picture of the mesh: one flat-shaded polygon per triangle."""
    rotation = view_rotation(azimuth, elevation, up_axis)
    view = (mesh.vertices - mesh.vertices.mean(axis=0)) @ rotation.T
    triangles = view[mesh.faces]  # (M, 3 corners, right/up/depth)
    normals = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
    facing = normals[:, 2] > 0  # the surface is closed: back faces are hidden anyway
    light = np.array([-0.4, 0.5, 0.77]) / np.linalg.norm([-0.4, 0.5, 0.77])
    shade = 0.15 + 0.85 * np.clip(normals @ light, 0.0, 1.0)
    order = np.argsort(triangles[facing][:, :, 2].mean(axis=1))  # painter's algorithm
    polygons = triangles[facing][order][:, :, :2]
    colours = np.outer(shade[facing][order], [0.55, 0.78, 0.45])  # a green tree

    figure = plt.figure(figsize=(size_px / 100, size_px / 100), dpi=100)
    axes = figure.add_axes([0, 0, 1, 1])
    axes.add_collection(PolyCollection(polygons, facecolors=colours, edgecolors="none", antialiased=False))
    extent = np.abs(view[:, :2]).max() * 1.05
    axes.set_xlim(-extent, extent)
    axes.set_ylim(-extent, extent)
    axes.set_aspect("equal")
    axes.set_axis_off()
    figure.patch.set_facecolor("white")
    figure.savefig(path, dpi=100)
    plt.close(figure)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("data_dir", nargs="?", type=Path, default=REPOSITORY.parent / "shared" / "data",
                        help="directory holding the volume (default: %(default)s)")
    parser.add_argument("--volume", default="bonsai_256x256x256_uint8.raw.gz", help="volume file in DATA_DIR")
    parser.add_argument("--iso", type=float, default=49.5, help="isovalue (default: %(default)s)")
    parser.add_argument("-o", "--output", type=Path, default=Path("bonsai.png"), help="PNG to write")
    parser.add_argument("--mesh", type=Path, help="also write the mesh (.ply, .obj, .stl, .drc or .glb)")
    parser.add_argument("--up", choices=["x", "y", "z"], default="y",
                        help="world axis drawn upward (default: %(default)s, the Bonsai's)")
    args = parser.parse_args()

    volume, spacing, origin = eg.read_volume(args.data_dir / args.volume)
    print("volume {} (z, y, x) {}, spacing {}".format(volume.shape, volume.dtype, spacing))
    start = time.perf_counter()
    mesh = eg.extract(volume, args.iso, spacing=spacing, origin=origin)
    seconds = time.perf_counter() - start
    q = mesh.stats["quality"]
    print("{}: {} vertices, {} triangles in {:.2f} s; radius ratio min {:.3f}, mean {:.3f}; {} boundary edges"
          .format(args.volume, len(mesh.vertices), len(mesh.faces), seconds, q["min"], q["mean"],
                  mesh.stats["topology"]["boundary_edges"]))
    if args.mesh:
        eg.write_mesh(mesh, args.mesh)
        print("wrote", args.mesh)
    render(mesh, args.output, args.up)
    print("wrote", args.output)


if __name__ == "__main__":
    main()
