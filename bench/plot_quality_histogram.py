#!/usr/bin/python3
"""Radius-ratio histograms of meshes in one PNG, with axes, tick labels, a legend and a
title (matplotlib from Debian, headless): the README's quality picture.

    PYTHONPATH=build/python /usr/bin/python3 bench/plot_quality_histogram.py OUT.png \\
        plain.ply quality.ply --label "plain MC" --label "quality mode" --title "Bonsai, iso 49.5"

Each mesh (any format edgegroups reads) is a step outline over 50 equal bins of
q = 2 r_in / r_circ in [0, 1], counts on a log scale; the legend gives each mesh's
triangle count and worst q (from edgegroups.quality, the CLI's numbers).
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # headless
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import edgegroups as eg  # noqa: E402

BINS = 50
COLOURS = ["#d62728", "#1f77b4", "#2ca02c", "#ff7f0e"]


def radius_ratios(mesh):
    """q = 2 r_in / r_circ = (b + c - a)(c + a - b)(a + b - c) / (a b c) per triangle."""
    corners = mesh.vertices.astype(np.float64)[mesh.faces]
    a = np.linalg.norm(corners[:, 1] - corners[:, 2], axis=1)
    b = np.linalg.norm(corners[:, 2] - corners[:, 0], axis=1)
    c = np.linalg.norm(corners[:, 0] - corners[:, 1], axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        q = (b + c - a) * (c + a - b) * (a + b - c) / (a * b * c)
    return np.clip(np.nan_to_num(q, nan=0.0), 0.0, 1.0)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("output", type=Path, help="PNG to write")
    parser.add_argument("meshes", nargs="+", type=Path, help="mesh files")
    parser.add_argument("--label", action="append", default=[], help="legend name of each mesh, in order")
    parser.add_argument("--title", default="Triangle quality", help="title of the plot")
    args = parser.parse_args()

    figure, axes = plt.subplots(figsize=(8, 4.2), dpi=110)
    edges = np.linspace(0.0, 1.0, BINS + 1)
    for i, path in enumerate(args.meshes):
        mesh = eg.read_mesh(path)
        counts, _ = np.histogram(radius_ratios(mesh), bins=edges)
        report = eg.quality(mesh)
        name = args.label[i] if i < len(args.label) else path.stem
        label = "{}: {:,} triangles, worst q {:.4f}".format(name, report["triangles"], report["quality"]["min"])
        colour = COLOURS[i % len(COLOURS)]
        axes.stairs(counts, edges, color=colour, linewidth=1.6, label=label)
        axes.stairs(counts, edges, color=colour, alpha=0.15, fill=True)
    axes.set_yscale("log")
    axes.set_xlim(0.0, 1.0)
    axes.set_ylim(bottom=0.8)
    axes.set_xticks(np.linspace(0.0, 1.0, 11))
    axes.set_xlabel("radius ratio q = 2 r_in / r_circ  (0 degenerate, 1 equilateral)")
    axes.set_ylabel("triangles per bin (log scale)")
    axes.set_title(args.title)
    axes.grid(True, which="major", color="#dddddd", linewidth=0.8)
    axes.set_axisbelow(True)
    axes.legend(loc="upper left", frameon=True)
    figure.tight_layout()
    figure.savefig(args.output)
    print("wrote", args.output)


if __name__ == "__main__":
    main()
