#!/usr/bin/env python3
"""The Markdown tables of bench/run_throughput.sh from its JSON lines (standard library only).

Usage: throughput_tables.py OUT.json [--started T --commit C --load-before L ...] > OUT.md

Every process is one JSON line with engine, volume, threads, malloc, round, role (timed,
stats, check, cli) and, for ours, mode. A cell is (volume, threads, allocator mode,
engine column); over the rounds it reports the best Mvox/s (voxels / the best warm run of
the best round) and the median Mvox/s (voxels / the median over rounds of each process's
median warm run), and the largest peak RSS.
"""

import argparse
import json
import statistics
import sys

FE = "vtkFlyingEdges3D"
VDB = "volumeToMesh"
OUR_MODES = ["plain", "quality", "quality-repair"]
LABELS = {
    FE: "Flying Edges",
    VDB: "volumeToMesh",
    "plain": "ours plain",
    "quality": "ours quality",
    "quality-repair": "ours default",
}
# Goals of the speed work: plain MC >= 1.3x Flying Edges with no more memory; the quality
# and default modes >= 1.0x.
GOALS = {"plain": 1.3, "quality": 1.0, "quality-repair": 1.0}


def column(line):
    if line.get("engine") == "edgegroups":
        mode = line.get("mode", "plain")
        return "quality-repair" if mode == "repair" else mode
    return line.get("engine")


def fmt(x, digits=1):
    if x is None:
        return "-"
    return f"{x:.{digits}f}"


class Cell:
    """The processes of one (volume, threads, allocator mode, engine column)."""

    def __init__(self):
        self.best = None      # Mvox/s of the best warm run over all rounds
        self.medians = []     # each round's median warm seconds
        self.voxels = None
        self.rss_kb = None
        self.cpu_best = None
        self.triangles = None
        self.error = None

    def add(self, line):
        if "error" in line:
            self.error = line["error"]
            return
        dims = line.get("dims") or [0, 0, 0]
        self.voxels = dims[0] * dims[1] * dims[2]
        m = line.get("mvoxels_per_second")
        if m is not None and (self.best is None or m > self.best):
            self.best = m
        if line.get("seconds_median"):
            self.medians.append(line["seconds_median"])
        rss = line.get("peak_rss_kb")
        if rss is not None and (self.rss_kb is None or rss > self.rss_kb):
            self.rss_kb = rss
        cpu = line.get("cpu_seconds_best")
        if cpu is not None and (self.cpu_best is None or cpu < self.cpu_best):
            self.cpu_best = cpu
        self.triangles = line.get("triangles")

    @property
    def median(self):
        if not self.medians or not self.voxels:
            return None
        return self.voxels / statistics.median(self.medians) / 1e6

    def speed(self):
        if self.error:
            return "error"
        if self.best is None:
            return "-"
        return f"{fmt(self.best)} / {fmt(self.median)}"


def ratio(a, b):
    return a / b if a is not None and b else None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("json")
    ap.add_argument("--started", default="?")
    ap.add_argument("--commit", default="?")
    ap.add_argument("--load-before", default="?")
    ap.add_argument("--load-after", default="?")
    ap.add_argument("--repeat", default="?")
    ap.add_argument("--min-time", default="?")
    ap.add_argument("--rounds", default="?")
    ap.add_argument("--malloc-modes", default="default warmheap")
    ap.add_argument("--threads", default="1 2")
    ap.add_argument("--warmheap", default="")
    a = ap.parse_args()

    lines = []
    with open(a.json) as f:
        for text in f:
            text = text.strip()
            if text.startswith("{"):
                lines.append(json.loads(text))

    volumes = []          # in run order
    cells = {}            # (volume, threads, malloc, column) -> Cell
    stats = {}            # (volume, threads, mode) -> stats line
    cli = {}              # (volume, mode) -> CLI line
    check = {}            # volume -> complemented VTK line
    versions = {}
    backend = None
    for line in lines:
        v = line.get("volume")
        if v not in volumes:
            volumes.append(v)
        role = line.get("role", "timed")
        col = column(line)
        if role == "cli":
            cli[(v, line.get("mode"))] = line
        elif role == "check" or line.get("complemented"):
            check[v] = line
        elif role == "stats":
            stats[(v, line.get("threads"), col)] = line
        else:
            key = (v, line.get("threads"), line.get("malloc", "default"), col)
            cells.setdefault(key, Cell()).add(line)
        if "version" in line and "error" not in line:
            versions[line.get("engine")] = line["version"]
        if line.get("smp_backend"):
            backend = line["smp_backend"]

    threads = [int(t) for t in a.threads.split()]
    mallocs = a.malloc_modes.split()
    present = {k[3] for k in cells}
    peers = [c for c in (FE, VDB) if c in present]
    ours = [m for m in OUR_MODES if m in present]
    rows = [(v, t) for v in volumes for t in threads if any((v, t, m, c) in cells for m in mallocs for c in present)]

    out = sys.stdout.write
    out(f"Run {a.started}, commit {a.commit}; per process {a.repeat} runs or more until {a.min_time} s of "
        f"extraction, {a.rounds} round(s) alternating the engines; load average {a.load_before} before, "
        f"{a.load_after} after.\n")
    out("Versions: " + ", ".join(f"{e} {v}" for e, v in sorted(versions.items())) +
        (f"; VTK SMP backend {backend}" if backend else "") + ".\n")

    for malloc in mallocs:
        title = "allocator as shipped (glibc malloc defaults)" if malloc == "default" else (
            f"warm heap (GLIBC_TUNABLES={a.warmheap})" if malloc == "warmheap" else f"allocator mode {malloc}")
        out(f"\n### Mvox/s, {title}\n\n")
        out("Each cell: best / median Mvox/s over the rounds; ours and volumeToMesh with their ratio to "
            "Flying Edges (best / median).\n\n")
        heads = ["volume", "threads"] + [LABELS[c] for c in peers + ours]
        out("| " + " | ".join(heads) + " |\n")
        out("|" + "---|" * len(heads) + "\n")
        tally = {m: [0, 0, []] for m in ours}
        for v, t in rows:
            fe = cells.get((v, t, malloc, FE))
            cells_out = [v, str(t)]
            for c in peers + ours:
                cell = cells.get((v, t, malloc, c))
                if cell is None:
                    cells_out.append("-")
                    continue
                text = cell.speed()
                if c != FE and fe is not None and cell.best is not None and fe.best:
                    rb, rm = ratio(cell.best, fe.best), ratio(cell.median, fe.median)
                    text += f" ({fmt(rb, 2)} / {fmt(rm, 2)})"
                    if c in tally:
                        tally[c][1] += 1
                        rss_ok = c != "plain" or (cell.rss_kb or 0) <= (fe.rss_kb or 0)
                        if rb >= GOALS[c] and rss_ok:
                            tally[c][0] += 1
                        else:
                            tally[c][2].append(f"{v}@{t} {rb:.2f}")
                cells_out.append(text)
            out("| " + " | ".join(cells_out) + " |\n")
        out("\n")
        for m in ours:
            met, n, missed = tally[m]
            if n == 0:
                continue
            memory = ", peak memory no higher" if m == "plain" else ""
            out(f"Goal ({LABELS[m]} >= {GOALS[m]}x Flying Edges, best run{memory}): met on {met} of {n} rows"
                + (f"; missed: {', '.join(missed)}" if missed else "") + ".\n")

    out("\n### Peak RSS per process, MB (largest over the rounds)\n\n")
    heads = ["volume", "threads", "allocator"] + [LABELS[c] for c in peers + ours]
    out("| " + " | ".join(heads) + " |\n")
    out("|" + "---|" * len(heads) + "\n")
    for v, t in rows:
        for malloc in mallocs:
            r = [v, str(t), malloc]
            for c in peers + ours:
                cell = cells.get((v, t, malloc, c))
                r.append(fmt(cell.rss_kb / 1024, 0) if cell and cell.rss_kb else "-")
            out("| " + " | ".join(r) + " |\n")

    if threads and 1 in threads:
        out("\n### CPU seconds (user + sys) of the best warm run at 1 thread, and the ratio Flying Edges / engine\n\n")
        out("CPU time is less sensitive to other load than wall time.\n\n")
        heads = ["volume", "allocator"] + [LABELS[c] for c in peers + ours]
        out("| " + " | ".join(heads) + " |\n")
        out("|" + "---|" * len(heads) + "\n")
        for v in volumes:
            for malloc in mallocs:
                fe = cells.get((v, 1, malloc, FE))
                r = [v, malloc]
                for c in peers + ours:
                    cell = cells.get((v, 1, malloc, c))
                    if cell is None or cell.cpu_best is None:
                        r.append("-")
                        continue
                    text = f"{cell.cpu_best:.4f}"
                    if c != FE and fe is not None and fe.cpu_best and cell.cpu_best:
                        text += f" ({fe.cpu_best / cell.cpu_best:.2f})"
                    r.append(text)
                if any(x != "-" for x in r[2:]):
                    out("| " + " | ".join(r) + " |\n")

    if ours:
        out("\n### Our modes: worst radius ratio, triangles, the repair pass's share\n\n")
        out("Worst radius ratio q = 2 r_in / r_circ from `eg_throughput --stats` (eg::measure_quality, as "
            "`edgegroups extract --stats` quality.min; the CLI's value, run on the file volumes, must agree: "
            "a differing one is shown in brackets and flagged). Repair share: the pass's seconds over the "
            "whole extraction of the untimed stats run of the default mode.\n\n")
        heads = ["volume"] + [f"worst q {LABELS[m]}" for m in ours] + ["triangles " + LABELS[c] for c in peers + ours]
        if "quality-repair" in ours:
            heads += [f"repair share, {t} thr." for t in threads] + ["repair vertices changed"]
        out("| " + " | ".join(heads) + " |\n")
        out("|" + "---|" * len(heads) + "\n")
        disagreements = 0
        for v in volumes:
            r = [v]
            for m in ours:
                s = next((stats[(v, t, m)] for t in threads if (v, t, m) in stats), None)
                q = s.get("quality_min") if s else None
                text = fmt(q, 4)
                c = cli.get((v, m))
                if c is not None and q is not None and abs(c["quality_min"] - q) > 5e-7:
                    text += f" [CLI {c['quality_min']:.4f}] **DIFFERS**"
                    disagreements += 1
                r.append(text)
            for c in peers + ours:
                tri = next((cells[k].triangles for k in cells if k[0] == v and k[3] == c and cells[k].triangles), None)
                r.append(str(tri) if tri is not None else "-")
            if "quality-repair" in ours:
                s = None
                for t in threads:
                    s = stats.get((v, t, "quality-repair"))
                    if s and s.get("stats_run_seconds"):
                        r.append(f"{s['repair_seconds']:.4f} / {s['stats_run_seconds']:.4f} s "
                                 f"({100 * s['repair_seconds'] / s['stats_run_seconds']:.0f} %)")
                    else:
                        r.append("-")
                r.append(str(s.get("repair_vertices_changed", "-")) if s else "-")
            if any(x != "-" for x in r[1:]):
                out("| " + " | ".join(r) + " |\n")
        checked = sum(1 for k in cli)
        out(f"\nCLI cross-check of the worst radius ratio: {checked} (volume, mode) pairs, {disagreements} differ.\n")

    if check and FE in present:
        out("\n### Count check\n\n")
        bad = []
        for v in volumes:
            c = check.get(v)
            ours_plain = next((cells[k] for k in cells if k[0] == v and k[3] == "plain" and cells[k].triangles), None)
            if c is None or ours_plain is None or "error" in c:
                continue
            plain_line = next(line for line in lines if line.get("volume") == v and column(line) == "plain"
                              and "error" not in line and line.get("role", "timed") == "timed")
            if c.get("triangles") != plain_line.get("triangles") or c.get("vertices") != plain_line.get("vertices"):
                bad.append(f"{v} (ours {plain_line.get('triangles')} / {plain_line.get('vertices')}, VTK complemented "
                           f"{c.get('triangles')} / {c.get('vertices')})")
        out(f"VTK on the complemented volume must give exactly our plain triangles and vertices: checked "
            f"{len(check)} volumes, **{len(bad)} mismatch**" + (": " + "; ".join(bad) if bad else "") + ".\n")
        out("Flying Edges' own triangle counts differ from ours on volumes with ambiguous cells: it sets a case "
            "bit for a corner above the isovalue, we for one below, so ambiguous faces split the other way. "
            "volumeToMesh's count is triangles + 2 x quads (one point per crossed cell, one quad per crossed "
            "edge): twice our vertex count where the surface stays inside the volume, more where it reaches "
            "the volume's side, which VDB closes against the background outside.\n")


if __name__ == "__main__":
    main()
