#!/usr/bin/python3
"""The hostile-input cases of the README's promises, run through the CLI, as a Markdown
table: each case's command, its exit code, its stderr (one line expected) and a check of
what it wrote (files left behind, peak memory, the mesh's box or topology).

Usage: /usr/bin/python3 tests/fuzz/hostile_cases.py [BUILD_DIR] > table.md
(BUILD_DIR defaults to build/; needs Debian's python3 with numpy and pyopenvdb, which
writes the .vdb files "from another tool": `tools/install_deps.sh python3-openvdb`.) Every
input is made in a temporary directory.
The table lists what happens; it asserts nothing (tests/test_hostile_input.cpp does).
"""
import gzip
import json
import os
import random
import resource
import signal
import stat
import struct
import subprocess
import sys
import tempfile
import time

import numpy as np
import pyopenvdb as vdb

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "build"))
CLI = os.path.join(BUILD, "edgegroups")
TMP = tempfile.mkdtemp(prefix="hostile_cases_")


def path(name):
    return os.path.join(TMP, name)


def run(args, env=None, timeout=120):
    """(exit code, stderr, peak RSS in MB) of the CLI with args (a list), in TMP. The peak
    comes from GNU time, a small process that starts the CLI (a child forked from this
    Python would report Python's own resident size)."""
    err_file = tempfile.TemporaryFile()  # not a pipe: a long message cannot block the child
    rss = path(".rss")
    try:
        proc = subprocess.run(["/usr/bin/time", "-q", "-o", rss, "-f", "%M", CLI] + args, cwd=TMP,
                              stdout=subprocess.DEVNULL, stderr=err_file, env=dict(os.environ, **(env or {})),
                              timeout=timeout)
        code = proc.returncode
    except subprocess.TimeoutExpired:
        code = -1
    err_file.seek(0)
    err = err_file.read().decode("utf-8", "backslashreplace")
    with open(rss) as f:
        lines = f.read().split()
    os.remove(rss)
    # GNU time exits with the CLI's code, or 128 + N after signal N.
    return code, err, int(lines[-1]) // 1024 if lines else -1


def hidden_files():
    return sorted(f for f in os.listdir(TMP) if f.startswith(".") and f != ".rss")


def write(name, data):
    with open(path(name), "wb") as f:
        f.write(data)
    return name


def clear(*names):
    for n in names:
        if os.path.lexists(path(n)):
            os.remove(path(n))


# ---- inputs --------------------------------------------------------------------------

def ball(n=16, dtype=np.uint8):
    z, y, x = np.mgrid[0:n, 0:n, 0:n]
    r = np.sqrt((x - n / 2 + 0.3) ** 2 + (y - n / 2 + 0.4) ** 2 + (z - n / 2 + 0.1) ** 2)
    return np.clip(250 - 40 * r, 0, 255).astype(dtype)


def sprinkled(values, n=20):
    """A float32 sphere (positive inside, radius 6) with 8% of its samples set to values."""
    z, y, x = np.mgrid[0:n, 0:n, 0:n]
    f = (6 - np.sqrt((x - 9.3) ** 2 + (y - 9.7) ** 2 + (z - 8.1) ** 2)).astype(np.float32)
    rng = np.random.default_rng(11)
    mask = rng.random(f.shape) < 0.08
    f[mask] = rng.choice(np.array(values, dtype=np.float32), size=int(mask.sum()))
    return f


def make_inputs():
    write("ball_16x16x16_uint8.raw", ball().tobytes())
    write("s_12x12x12_uint8.raw", bytes((i * 37) % 251 for i in range(12 ** 3)))
    write("nan_20x20x20_float32.raw", sprinkled([np.nan]).tobytes())
    write("inf_20x20x20_float32.raw", sprinkled([np.inf, -np.inf]).tobytes())
    rng = np.random.default_rng(7)
    write("noise_64x64x64_uint8.raw", rng.integers(0, 256, 64 ** 3, dtype=np.uint8).tobytes())
    # Flipped axes, as the NRRD and MetaImage.
    data = ball(12).tobytes()
    write("flipped.nrrd", b"NRRD0004\ntype: uint8\ndimension: 3\nsizes: 12 12 12\nencoding: raw\n"
          b"space: left-posterior-superior\nspace directions: (-0.7,0,0) (0,-0.9,0) (0,0,1)\n"
          b"space origin: (0,0,0)\n\n" + data)
    write("flipped.mha", b"ObjectType = Image\nNDims = 3\nBinaryData = True\nDimSize = 12 12 12\n"
          b"TransformMatrix = -1 0 0 0 -1 0 0 0 1\nOffset = 0 0 0\nElementSpacing = 1 1 1\n"
          b"ElementType = MET_UCHAR\nElementDataFile = LOCAL\n" + data)
    # A gzip'd NRRD inflating past its sizes.
    write("long.nrrd", b"NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 4 4\nencoding: gzip\n\n" +
          gzip.compress(bytes(64 + 100)))
    # Data files outside the header's directory.
    os.makedirs(path("sub"), exist_ok=True)
    write("sub/passwd.nhdr", b"NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 4 4\nencoding: raw\n"
          b"data file: ../../../../etc/passwd\n")
    write("outside.raw", bytes(64))
    write("sub/abs.mhd", b"NDims = 3\nDimSize = 4 4 4\nElementType = MET_UCHAR\nElementDataFile = " +
          path("outside.raw").encode() + b"\n")
    # .vdb files from another tool (OpenVDB's Python module).
    fog = vdb.FloatGrid(0.0)
    fog.name = "density"
    fog.gridClass = vdb.GridClass.FOG_VOLUME
    acc = fog.getAccessor()
    for (k, j, i), v in np.ndenumerate(ball(16).astype(np.float32) / 250):
        if v > 0:
            acc.setValueOn((i, j, k), float(v))
    vdb.write(path("fog.vdb"), grids=[fog])
    sphere = vdb.createLevelSetSphere(radius=5.0, center=(1, 2, 3), voxelSize=0.5, halfWidth=3.0)
    sphere.name = "surface"
    vdb.write(path("level_set.vdb"), grids=[sphere])
    other = vdb.FloatGrid(0.0)
    other.name = "temperature"
    other.getAccessor().setValueOn((1, 1, 1), 1.0)
    vdb.write(path("two_grids.vdb"), grids=[fog, other])


# ---- checks of what was written ------------------------------------------------------

def obj_mesh(name):
    v, f = [], []
    with open(path(name)) as fh:
        for line in fh:
            if line.startswith("v "):
                v.append([float(t) for t in line.split()[1:4]])
            elif line.startswith("f "):
                f.append([int(t.split("/")[0]) - 1 for t in line.split()[1:4]])
    return np.array(v, dtype=np.float64).reshape(-1, 3), np.array(f, dtype=np.int64).reshape(-1, 3)


def box_text(name):
    v, f = obj_mesh(name)
    if len(f) == 0:
        return "empty mesh"
    lo, hi = v.min(axis=0), v.max(axis=0)
    return "mesh x [%.2f, %.2f], y [%.2f, %.2f], z [%.2f, %.2f]" % (lo[0], hi[0], lo[1], hi[1], lo[2], hi[2])


def finite_text(name):
    text = open(path(name)).read()
    v, f = obj_mesh(name)
    bad = sum(text.count(w) for w in ("nan", "inf"))
    return "%d triangles, %d non-finite numbers" % (len(f), bad)


def signed_volume(name):
    v, f = obj_mesh(name)
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def stats_text(name):
    s = json.load(open(path(name)))
    return "%d triangles, %d boundary edges" % (s["triangles"], s["topology"]["boundary_edges"])


# ---- the table -----------------------------------------------------------------------

ROWS = []


def row(case, args, check=None, env=None, shown=None):
    code, err, mb = run(args, env)
    lines = [l for l in err.split("\n") if l]
    message = lines[0] if lines else ""
    if len(lines) > 1:
        message += " (+%d more lines)" % (len(lines) - 1)
    try:
        result = check(code, mb) if check else ""
    except (OSError, ValueError, KeyError) as e:
        result = "(nothing to check: %s)" % type(e).__name__
    ROWS.append((case, shown or " ".join(args), code, message, result))


def peak(code, mb):
    return "peak %d MB" % mb


def after(fn):
    return lambda code, mb: fn()


def wait_for_temporary(pid, seconds=10):
    """Until process pid holds a file of TMP open (the output's temporary: named, or an
    O_TMPFILE one, whose /proc link reads "TMP/#INODE (deleted)"), at most seconds."""
    fds = "/proc/%d/fd" % pid
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        try:
            for fd in os.listdir(fds):
                link = os.readlink(os.path.join(fds, fd))
                if link.startswith(TMP + "/.") or link.startswith(TMP + "/#"):  # not the input
                    return
        except OSError:
            pass  # an fd closed while listed
        time.sleep(0.002)


def signal_row(sig, named):
    """A slow extraction (noise to .drc) stopped by sig while its temporary is open (a fixed
    delay would not do: the extraction can end first)."""
    clear("n.drc")
    env = dict(os.environ, EDGEGROUPS_NO_TMPFILE="1") if named else None
    proc = subprocess.Popen([CLI, "extract", "noise_64x64x64_uint8.raw", "-o", "n.drc", "--iso", "127.5", "-q",
                             "--plain"], cwd=TMP, stderr=subprocess.PIPE, env=env)
    wait_for_temporary(proc.pid)
    os.kill(proc.pid, sig)
    proc.wait()
    err = proc.stderr.read().decode()
    code = proc.returncode if proc.returncode >= 0 else 128 - proc.returncode
    left = hidden_files() + (["n.drc"] if os.path.exists(path("n.drc")) else [])
    ROWS.append(("%s during a write%s" % (signal.Signals(sig).name, " (named temporary)" if named else " (O_TMPFILE)"),
                 "extract noise_64x64x64_uint8.raw -o n.drc --iso 127.5 --plain; kill -%s" % signal.Signals(sig).name[3:],
                 code, err.strip().split("\n")[0] if err.strip() else "",
                 "left behind: " + (", ".join(left) if left else "nothing")))
    for f in left:
        clear(f)


def mutation_row(source, count, what, mutate):
    """count mutations of source (bytes) by mutate(bytes, rng), each extracted."""
    rng = random.Random(1)
    codes, worst, multi, max_mb = {}, None, 0, 0
    for _ in range(count):
        write("mut.vdb", mutate(bytearray(source), rng))
        clear("m.ply")
        code, err, mb = run(["extract", "mut.vdb", "-o", "m.ply", "--iso", "60.5", "-q"], timeout=60)
        codes[code] = codes.get(code, 0) + 1
        max_mb = max(max_mb, mb)
        if len([l for l in err.split("\n") if l]) > 1:
            multi += 1
        if code not in (0, 2) and worst is None:
            worst = err.strip().split("\n")[0]
    tally = ", ".join("exit %d: %d" % (c, n) for c, n in sorted(codes.items()))
    ROWS.append((what, "extract mut.vdb -o m.ply --iso 60.5 (x%d)" % count, "/".join(str(c) for c in sorted(codes)),
                 "%d with several lines" % multi if multi else (worst or "(one line each)"),
                 "%s; peak %d MB at most" % (tally, max_mb)))


def main():
    make_inputs()
    B = "ball_16x16x16_uint8.raw"
    # .vdb files that crashed or took gigabytes.
    run(["brick", "s_12x12x12_uint8.raw", "-o", "s.vdb", "--compression", "zip", "-q"])
    s = open(path("s.vdb"), "rb").read()
    write("bad.vdb", s[:9360] + bytes(71) + s[9360:])
    row("corrupt .vdb (71 zero bytes at 9360)", ["extract", "bad.vdb", "-o", "m.ply", "--iso", "60.5"])
    at = s.find(b"edgegroups_voxel_type")
    write("huge.vdb", s[:at + 31] + struct.pack("<I", 0xFFFFFFF0) + s[at + 35:])
    row("a .vdb metadata string claiming 4 GB", ["extract", "huge.vdb", "-o", "m.ply", "--iso", "60.5"], peak)
    # The grid index `brick` writes (io/vdb_index.h): the first grid's position off by one digit.
    i = s.find(b"EGINDEX1") + 40 + 11
    write("index.vdb", s[:i] + (b"1" if s[i:i + 1] != b"1" else b"2") + s[i + 1:])
    row("a .vdb whose grid index names a wrong position", ["extract", "index.vdb", "-o", "m.ply", "--iso", "60.5"])
    fog = open(path("fog.vdb"), "rb").read()
    d = fog.find(b"__delayedload")

    def delayed(b, rng):
        i = d + rng.randrange(13, 60)  # past the name: its type, size and value
        b[i] = rng.randrange(256)
        return bytes(b)

    mutation_row(fog, 150, "one byte changed in `__delayedload` of a %d KB .vdb" % (len(fog) // 1024), delayed)

    def anywhere(b, rng):
        for _ in range(rng.randrange(1, 4)):
            op = rng.randrange(3)
            i = rng.randrange(len(b))
            if op == 0:
                b[i] = rng.randrange(256)
            elif op == 1:
                b[i:i] = bytes(rng.randrange(1, 80))
            else:
                del b[i:i + rng.randrange(1, 80)]
        return bytes(b)

    mutation_row(s, 200, "random mutations of a bricked .vdb", anywhere)
    mutation_row(fog, 200, "random mutations of another tool's .vdb", anywhere)
    # Threads.
    for n in ("2147483647", "1000000"):
        row("--threads %s" % n, ["extract", B, "-o", "m.ply", "--iso", "100.5", "--threads", n, "-q"], peak)
    # Signals.
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP, signal.SIGKILL):
        signal_row(sig, named=False)
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal_row(sig, named=True)
    # NaN and infinity.
    for mode in ([], ["--no-repair"], ["--plain"], ["--macet", "transform"], ["--cell", "bcc"], ["--cell", "kuhn"],
                 ["--memory-limit", "64M"], ["--memory-limit", "64M", "--no-repair"]):
        for name in ("nan", "inf"):
            clear("m.obj")
            row("%s voxels%s" % ("NaN" if name == "nan" else "±inf", ", " + " ".join(mode) if mode else ", default mode"),
                ["extract", "%s_20x20x20_float32.raw" % name, "-o", "m.obj", "--iso", "0.5", "--normals", "-q"] + mode,
                lambda code, mb: finite_text("m.obj") if code == 0 else "")
    for iso in ("nan", "inf", ""):
        for mode in ([], ["--memory-limit", "64M"]):
            row("--iso %s%s" % (iso or "''", " out of core" if mode else ""), ["extract", B, "-o", "m.ply", "--iso", iso] + mode,
                shown="extract %s -o m.ply --iso %s %s" % (B, iso or "''", " ".join(mode)))
    for sp in (["1e308", "1", "1"], ["1", "1.2e37", "1"]):
        for mode in ([], ["--memory-limit", "64M"]):
            row("--spacing %s%s" % (" ".join(sp), " out of core" if mode else ""),
                ["extract", B, "-o", "m.ply", "--iso", "100.5", "--spacing"] + sp + mode)
    row("brick --spacing 1e-320 1 1", ["brick", B, "-o", "b.vdb", "--spacing", "1e-320", "1", "1"])
    # Oriented volumes.
    clear("m.obj")
    row("NRRD space directions (-0.7,0,0) (0,-0.9,0) (0,0,1)", ["extract", "flipped.nrrd", "-o", "m.obj", "--iso", "100.5", "-q"],
        after(lambda: box_text("m.obj") + "; samples x [-7.70, 0], y [-9.90, 0], z [0, 11]"))
    row("MetaImage TransformMatrix = -1 0 0 0 -1 0 0 0 1", ["extract", "flipped.mha", "-o", "m.obj", "--iso", "100.5", "-q"],
        after(lambda: box_text("m.obj") + "; samples x [-11, 0], y [-11, 0], z [0, 11]"))
    # OpenVDB inputs from another tool.
    row("fog volume (background 0, active ball)", ["extract", "fog.vdb", "-o", "m.obj", "--iso", "0.2", "-q", "--stats", "s.json"],
        after(lambda: stats_text("s.json")))
    row("level set, no --iso", ["extract", "level_set.vdb", "-o", "m.obj", "-q", "--stats", "s.json"],
        after(lambda: stats_text("s.json") + ", signed volume %+.1f (outward > 0)" % signed_volume("m.obj")))
    row("two scalar grids, no --grid", ["extract", "two_grids.vdb", "-o", "m.ply", "--iso", "0.2"])
    row("two scalar grids, --grid density", ["extract", "two_grids.vdb", "-o", "m.ply", "--iso", "0.2", "--grid", "density", "-q"])
    # Exit 1 that were input errors; Draco's memory.
    row("empty mesh to .drc", ["extract", B, "-o", "e.drc", "--iso", "1000", "-q"],
        after(lambda: "e.drc: %d bytes, `quality` reads it: exit %d" % (os.path.getsize(path("e.drc")),
                                                                     run(["quality", "e.drc"])[0])))
    row("--draco-bits 30, a small mesh", ["extract", B, "-o", "m.drc", "--iso", "100.5", "--draco-bits", "30", "-q"], peak)
    # Mesh readers.
    run(["extract", B, "-o", "m.ply", "--iso", "100.5", "-q"])
    write("long.ply", open(path("m.ply"), "rb").read() + bytes(26))
    row("binary PLY with bytes past its counts", ["quality", "long.ply"])
    write("f.ply", b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
          b"element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n")
    row("PLY face with 2 vertices", ["quality", "f.ply"])
    write("g.obj", b"\x7fELF\x02\x01\x01\n\x00\x00garbage")
    row("garbage named .obj (raw bytes quoted)", ["quality", "g.obj"])
    # Draco files found by fuzzing (tests/fuzz/corpus/drc).
    corpus = os.path.join(ROOT, "tests", "fuzz", "corpus", "drc")
    for name, what in (("crash_point_cloud_claiming_1GB.drc", "Draco point cloud that made Draco allocate 1.1 GB"),
                       ("crash_edgebreaker_claiming_16GB.drc", "Draco 1.2 mesh that made Draco fill 16 GB"),
                       ("crash_bool_positions.drc", "Draco mesh with bool positions (UB in Draco)")):
        row(what, ["quality", os.path.join(corpus, name)], peak, shown="quality corpus/drc/" + name)
    write("claim.drc", b"DRACO\x02\x02\x01\x01\x00\x00" + b"\x00\xe8\x07\xa0\x8d\x06\x00\x01\x00")
    row("Draco 2.2 mesh claiming 100000 faces in 20 bytes", ["quality", "claim.drc"], peak)
    # Outputs.
    row("--stats equal to -o", ["extract", B, "-o", "m.ply", "--iso", "100.5", "--stats", "./m.ply"])
    row("--stats equal to the input", ["extract", B, "-o", "x.ply", "--iso", "100.5", "--stats", B])
    row("-o /dev/null (a device, no extension)", ["extract", B, "-o", "/dev/null", "--iso", "100.5"])
    if os.geteuid() == 0:  # a device node that looks like a mesh file
        clear("null.ply")
        os.mknod(path("null.ply"), 0o666 | stat.S_IFCHR, os.makedev(1, 3))
        row("-o a device node named null.ply", ["extract", B, "-o", "null.ply", "--iso", "100.5"],
            after(lambda: "null.ply still a device: %s" % stat.S_ISCHR(os.lstat(path("null.ply")).st_mode)))
    clear("link.ply")
    os.symlink("/dev/null", path("link.ply"))
    row("-o a symlink to /dev/null", ["extract", B, "-o", "link.ply", "--iso", "100.5", "-q"],
        after(lambda: "link.ply now a regular file: %s; /dev/null still a device: %s" %
              (stat.S_ISREG(os.lstat(path("link.ply")).st_mode), stat.S_ISCHR(os.stat("/dev/null").st_mode))))
    clear("fifo.ply")
    os.mkfifo(path("fifo.ply"))
    row("-o a FIFO", ["extract", B, "-o", "fifo.ply", "--iso", "100.5"])
    # Volume readers.
    row("gzip NRRD inflating past its sizes", ["extract", "long.nrrd", "-o", "m.ply", "--iso", "0.5"])
    row("NRRD data file: ../../../../etc/passwd", ["extract", "sub/passwd.nhdr", "-o", "m.ply", "--iso", "0.5"])
    row("MetaImage ElementDataFile absolute", ["extract", "sub/abs.mhd", "-o", "m.ply", "--iso", "0.5"],
        shown="extract sub/abs.mhd -o m.ply --iso 0.5")

    print("| case | command | exit | stderr | check |")
    print("|---|---|---|---|---|")
    for case, cmd, code, message, result in ROWS:
        cell = lambda t: str(t).replace("|", "\\|").replace(TMP + "/", "$TMP/").replace(ROOT + "/tests/fuzz/", "")
        print("| %s | `%s` | %s | %s | %s |" % (cell(case), cell(cmd), code, cell(message), cell(result)))
    subprocess.run(["rm", "-rf", TMP])


if __name__ == "__main__":
    main()
