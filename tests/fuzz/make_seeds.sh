#!/usr/bin/env bash
# Writes the seed inputs of every fuzz target into tests/fuzz/corpus/<target>/seed_*:
# small valid files of each format and variant (a fuzzer starting from valid files gets
# past the magic numbers at once). Crashes found later are added next to them as
# crash_*. Needs a built CLI (for .vdb tiles and meshes), OpenVDB's headers (for
# seed_vdb_plain.cpp), Debian's python3 with numpy, and gzip. Usage: tests/fuzz/make_seeds.sh [BUILD_DIR]
set -euo pipefail
cd "$(dirname "$0")"
build=$(cd "../../${1:-build}" && pwd)
cli="$build/edgegroups"
py=/usr/bin/python3
c=corpus
mkdir -p $c/{raw,nrrd,nhdr,mhd,vdb_tiled,vdb_plain,ply,obj,stl,drc,glb,options}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# A 12^3 uint8 ball (values 0..255 falling off from the centre) and its float copy.
$py - "$tmp" <<'PY'
import sys, numpy as np
d = sys.argv[1]
z, y, x = np.mgrid[0:12, 0:12, 0:12]
r = np.sqrt((x - 5.5)**2 + (y - 5.5)**2 + (z - 5.5)**2)
ball = np.clip(255 - 40 * r, 0, 255).astype(np.uint8)
ball.tofile(d + "/ball_12x12x12_uint8.raw")
ball[:4, :4, :5].tofile(d + "/small.raw")          # 5 x 4 x 4 uint8
(ball[:4, :4, :5].astype(np.float32) / 7).tofile(d + "/small_f32.raw")
np.clip(255 - 20 * np.sqrt((np.mgrid[0:10, 0:10, 0:70][2] - 35.0)**2 + (np.mgrid[0:10, 0:10, 0:70][1] - 4.5)**2), 0, 255).astype(np.uint8).tofile(d + "/long_70x10x10_uint8.raw")
PY

# ---- raw: 5 bytes (gz flag, dims - 1 mod 16, type index), then the file -------------
printf '\x00\x04\x03\x03\x00' | cat - "$tmp/small.raw" > $c/raw/seed_uint8.raw
gzip -9c "$tmp/small_f32.raw" > "$tmp/small_f32.raw.gz"
printf '\x01\x04\x03\x03\x06' | cat - "$tmp/small_f32.raw.gz" > $c/raw/seed_float_gz
printf '\x00\x01\x01\x01\x03' | cat - <(head -c 16 "$tmp/small.raw") > $c/raw/seed_int16_2x2x2

# ---- nrrd (attached) ------------------------------------------------------------------
nrrd() {  # TYPE ENCODING EXTRA-LINES
  printf 'NRRD0004\ntype: %s\ndimension: 3\nsizes: 5 4 4\nencoding: %s\nendian: little\n%s\n\n' "$1" "$2" "$3"
}
{ nrrd uint8 raw 'space: left-posterior-superior
space directions: (-0.7,0,0) (0,-0.9,0) (0,0,1)
space origin: (10,20,30)'; cat "$tmp/small.raw"; } > $c/nrrd/seed_flipped_raw.nrrd
{ nrrd float gzip 'spacings: 1 0.5 2'; cat "$tmp/small_f32.raw.gz"; } > $c/nrrd/seed_float_gzip.nrrd
{ printf 'NRRD0005\ntype: uchar\ndimension: 4\nsizes: 1 5 4 4\nencoding: raw\nbyte skip: -1\nspace dimension: 3\nspace directions: none (0,1,0) (1,0,0) (0,0,1)\n\n'; cat "$tmp/small.raw"; } > $c/nrrd/seed_4d_permuted.nrrd

# ---- nhdr: header, "\n@@DATA@@\n", the data file's bytes ------------------------------
{ nrrd uint8 raw 'data file: data.raw'; printf '\n@@DATA@@\n'; cat "$tmp/small.raw"; } > $c/nhdr/seed_raw
{ nrrd float gzip 'data file: data.gz
byte skip: 0'; printf '\n@@DATA@@\n'; cat "$tmp/small_f32.raw.gz"; } > $c/nhdr/seed_gzip

# ---- mhd: .mha files, or a .mhd header with "\n@@DATA@@\n" and its data file ----------
mhd() {  # TYPE EXTRA DATAFILE
  printf 'ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n%sDimSize = 5 4 4\nElementType = %s\nElementDataFile = %s\n' "$2" "$1" "$3"
}
{ mhd MET_UCHAR 'TransformMatrix = -1 0 0 0 -1 0 0 0 1
Offset = 10 20 30
ElementSpacing = 0.7 0.9 1
AnatomicalOrientation = RAI
' LOCAL; cat "$tmp/small.raw"; } > $c/mhd/seed_flipped.mha
$py -c "import zlib,sys; sys.stdout.buffer.write(zlib.compress(open('$tmp/small_f32.raw','rb').read(), 9))" > "$tmp/small_f32.zraw"
{ mhd MET_FLOAT "CompressedData = True
CompressedDataSize = $(stat -c %s "$tmp/small_f32.zraw")
" LOCAL; cat "$tmp/small_f32.zraw"; } > $c/mhd/seed_zlib.mha
{ mhd MET_UCHAR 'HeaderSize = 0
' data.raw; printf '\n@@DATA@@\n'; cat "$tmp/small.raw"; } > $c/mhd/seed_detached

# ---- vdb_tiled: files from `edgegroups brick` -------------------------------------------
# (No --compression none seed: without mask compression each grid stores its 32^3 top
# node values raw, 170 KB, which only slows the fuzzer down.)
# seed_index_*: with the grid index in the file metadata (io/vdb_index.h), as brick writes
# them; the others without it (--no-index: the files brick wrote before the index).
for comp in zip blosc; do
  "$cli" brick "$tmp/ball_12x12x12_uint8.raw" -o $c/vdb_tiled/seed_ball_$comp.vdb --compression $comp -q --no-index
done
"$cli" brick "$tmp/long_70x10x10_uint8.raw" -o $c/vdb_tiled/seed_two_tiles.vdb --compression zip --brick 32 -q --no-index
"$cli" brick $c/nrrd/seed_flipped_raw.nrrd -o $c/vdb_tiled/seed_flipped.vdb --compression zip -q --no-index
"$cli" brick "$tmp/ball_12x12x12_uint8.raw" -o $c/vdb_tiled/seed_index_ball_blosc.vdb --compression blosc -q
"$cli" brick "$tmp/long_70x10x10_uint8.raw" -o $c/vdb_tiled/seed_index_two_tiles.vdb --compression zip --brick 32 -q
# (seed_format2_*.vdb and seed_format3_*.vdb, kept from before: the same files in format 2,
# one-sample aprons, and format 3, the apron in each tile's tree: older layouts the reader
# still takes)

# ---- vdb_plain: files other tools write (tests/fuzz/seed_vdb_plain.cpp) ----------------
g++ -std=c++17 -O1 seed_vdb_plain.cpp -o "$tmp/seed_vdb_plain" -lopenvdb -ltbb -lImath-3_1
"$tmp/seed_vdb_plain" $c/vdb_plain

# ---- meshes --------------------------------------------------------------------------
"$cli" extract "$tmp/small.raw" --dims 5 4 4 --type uint8 -o "$tmp/m.ply" --iso 100.5 -q --normals --face-groups
cp "$tmp/m.ply" $c/ply/seed_binary_normals_groups.ply
printf 'ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n4 0 1 2 3\n' > $c/ply/seed_ascii_quad.ply
$py - $c/ply/seed_big_endian.ply <<'PY'
import sys, struct
h = b"ply\nformat binary_big_endian 1.0\ncomment x\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\nproperty uchar red\nelement face 1\nproperty list uchar ushort vertex_indices\nelement extra 1\nproperty list int float stuff\nend_header\n"
body = b"".join(struct.pack(">dddB", *v, 7) for v in [(0, 0, 0), (1, 0, 0), (0, 1, 0)])
body += struct.pack(">BHHH", 3, 0, 1, 2) + struct.pack(">if", 1, 2.5)
open(sys.argv[1], "wb").write(h + body)
PY
"$cli" extract "$tmp/small.raw" --dims 5 4 4 --type uint8 -o $c/obj/seed_normals.obj --iso 100.5 -q --normals --plain
printf '# a quad and a triangle\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0 1.0\nvt 0 0\nvn 0 0 1\ng part\nf 1/1/1 2/1/1 3/1/1 4/1/1\nf -4//1 -3//1 -1//1\n' > $c/obj/seed_quad.obj
"$cli" extract "$tmp/small.raw" --dims 5 4 4 --type uint8 -o $c/stl/seed_binary.stl --iso 100.5 -q --plain
printf 'solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n' > $c/stl/seed_ascii.stl
"$cli" extract "$tmp/small.raw" --dims 5 4 4 --type uint8 -o $c/drc/seed_mesh_groups_metadata.drc --iso 100.5 -q --normals --face-groups
# (seed_mesh.drc, kept from before: face groups as a per-face attribute, the older layout the reader still takes)
"$cli" extract "$tmp/small.raw" --dims 5 4 4 --type uint8 -o $c/drc/seed_plain_8bits.drc --iso 100.5 -q --plain --draco-bits 8
"$cli" extract "$tmp/small.raw" --dims 5 4 4 --type uint8 -o $c/glb/seed_draco.glb --iso 100.5 -q --normals --values "$tmp/small.raw"
"$cli" extract "$tmp/small.raw" --dims 5 4 4 --type uint8 -o $c/glb/seed_plain_groups.glb --iso 100.5 -q --normals --face-groups --values "$tmp/small.raw" --no-draco
"$cli" extract "$tmp/small.raw" --dims 5 4 4 --type uint8 -o $c/glb/seed_empty.glb --iso 300 -q --no-draco 2>/dev/null

# ---- options: text for the small parsers -------------------------------------------------
i=0
for s in 512M 2GiB 100000 1.5t uint16 float64 dynamic "1 0.5 -2e-3 nan" "+7" \
         silicium_98x34x34_uint8.raw sub/../data.raw ../../etc/passwd "a/./b/../../c"; do
  printf '%s' "$s" > $c/options/seed_$i
  i=$((i + 1))
done
echo "seeds written under tests/fuzz/$c"
