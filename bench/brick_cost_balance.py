#!/usr/bin/python3
"""Which per-brick cost estimate balances the ranks (bench/results/scaling.md).

Reads the CSV of bench/brick_costs.cpp (one row per active brick, Morton order) and, for
N = 2, 4, ..., 256 ranks, cuts the order into N contiguous runs by each estimate, with
mpi::balanced_runs' rule (an item goes to the run its cost midpoint falls in), and prints
the load imbalance max/mean of the MEASURED seconds per run, and each estimate's
correlation with the measured seconds. Markdown on stdout.

    bench/brick_cost_balance.py NAME=costs.csv [NAME=costs.csv ...]

Estimates (the first four known to every rank before extracting, from the brick grid
and the brick ranges; the last three oracles):
  geometry     mpi::brick_cost (samples + 16 x largest cross-section): today's
  width        the brick range's width, max - min
  geom*(w+m)   geometry x (width + mean width): half geometry, half range
  geom*(1+c)   geometry x (1 + centre), centre = 1 - |2 (iso - min) / width - 1| (1 when
               the isovalue is mid-range: a surface through the brick's middle)
  triangles    the brick's triangle count: what an active-edge count approaches; needs a
               pre-pass over the samples
  geom+k*tri   geometry + k x triangles, k fitted to the measured seconds (least squares)
  measured     the measured seconds themselves: the best contiguous cut for these times
"""
import sys

import numpy as np

RANKS = [2, 4, 8, 16, 32, 64, 128, 256]


def balanced_runs(costs, ranks):
    """mpi::balanced_runs (mpi/partition.cpp): begin[r] .. begin[r + 1] is run r."""
    costs = np.asarray(costs, dtype=float)
    total = costs.sum()
    n = len(costs)
    begin = [n] * (ranks + 1)
    begin[0] = 0
    before = 0.0
    run = 0
    for i, c in enumerate(costs):
        mid = (before + 0.5 * c) / total if total > 0 else i / n
        r = min(ranks - 1, int(mid * ranks))
        while run < r:
            run += 1
            begin[run] = i
        before += c
    return begin


def imbalance(measured, estimate, ranks):
    begin = balanced_runs(estimate, ranks)
    loads = [measured[begin[r]:begin[r + 1]].sum() for r in range(ranks)]
    return max(loads) / (measured.sum() / ranks)


def triangle_fit(d):
    """Least squares seconds = a geometry + k triangles."""
    return np.linalg.lstsq(np.vstack([d["estimate"], d["triangles"].astype(float)]).T, d["seconds"], rcond=None)[0]


def estimates(d):
    width = d["width"]
    geom = d["estimate"]
    tri = d["triangles"].astype(float)
    a, k = triangle_fit(d)
    return {
        "geometry": geom,
        "width": width,
        "geom*(w+m)": geom * (width + width.mean()),
        "geom*(1+c)": geom * (1.0 + d["centre"]),
        "triangles": tri + 1.0,
        "geom+k*tri": geom + max(k / a, 0.0) * tri,
        "measured": d["seconds"],
    }


def report(name, path):
    d = np.genfromtxt(path, delimiter=",", names=True)
    measured = d["seconds"]
    est = estimates(d)
    print(f"### {name}: {len(measured)} active bricks, {measured.sum():.3f} s measured in all, "
          f"per brick {measured.min() * 1e3:.2f} to {measured.max() * 1e3:.2f} ms "
          f"(max/mean {measured.max() / measured.mean():.2f}); fit: one triangle costs "
          f"{triangle_fit(d)[1] / triangle_fit(d)[0]:.1f} estimate units\n")
    # gmean: the geometric mean over the N, one figure per estimate.
    print("| estimate | corr. | " + " | ".join(f"N={n}" for n in RANKS) + " | gmean |")
    print("|---|---|" + "---|" * (len(RANKS) + 1))
    for key, e in est.items():
        corr = np.corrcoef(e, measured)[0, 1] if np.std(e) > 0 else float("nan")
        ratios = [imbalance(measured, e, n) for n in RANKS]
        cells = " | ".join(f"{x:.2f}" for x in ratios)
        print(f"| {key} | {corr:.2f} | {cells} | {np.exp(np.mean(np.log(ratios))):.3f} |")
    print()


def main(argv):
    if len(argv) < 2:
        sys.stderr.write(__doc__)
        return 2
    for arg in argv[1:]:
        name, _, path = arg.partition("=")
        report(name, path or name)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
