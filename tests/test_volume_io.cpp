// Volume reading (io/volume_*.cpp) and voxel types (engine/voxel_type.cpp): every format
// and voxel type round-trips, geometry is parsed, and bad input fails with one clear line.
#include <gtest/gtest.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <limits>
#include <random>
#include <tuple>

#include "edgegroups/edgegroups.h"
#include "support/test_support.h"
#include "support/volume_files.h"

namespace eg::test {
namespace {

constexpr VoxelType kAllTypes[] = {VoxelType::UInt8,   VoxelType::Int8,   VoxelType::UInt16,
                                   VoxelType::Int16,   VoxelType::UInt32, VoxelType::Int32,
                                   VoxelType::Float32, VoxelType::Float64};
const Dims kDims{5, 4, 3};  // small and not cubic, so a swapped axis shows

// ---- writing test files -------------------------------------------------------------

std::string random_bytes(std::size_t n, unsigned seed = 1) {
  std::mt19937 rng(seed);
  std::string s(n, '\0');
  for (char& c : s) c = static_cast<char>(rng() & 0xff);
  return s;
}

std::string zlib_bytes(const std::string& bytes) {  // a bare zlib stream (MetaImage)
  uLongf n = compressBound(uLong(bytes.size()));
  std::string out(n, '\0');
  EXPECT_EQ(compress2(reinterpret_cast<Bytef*>(&out[0]), &n, reinterpret_cast<const Bytef*>(bytes.data()),
                      uLong(bytes.size()), 6),
            Z_OK);
  out.resize(n);
  return out;
}

std::string sizes_text(const Dims& d) {
  return std::to_string(d[0]) + " " + std::to_string(d[1]) + " " + std::to_string(d[2]);
}

const char* met_type(VoxelType t) {
  switch (t) {
    case VoxelType::UInt8: return "MET_UCHAR";
    case VoxelType::Int8: return "MET_CHAR";
    case VoxelType::UInt16: return "MET_USHORT";
    case VoxelType::Int16: return "MET_SHORT";
    case VoxelType::UInt32: return "MET_UINT";
    case VoxelType::Int32: return "MET_INT";
    case VoxelType::Float32: return "MET_FLOAT";
    case VoxelType::Float64: return "MET_DOUBLE";
  }
  return "?";
}

std::string nrrd_header(VoxelType t, const Dims& d, const std::string& encoding,
                        const std::string& extra = "") {
  return "NRRD0004\n# written by the test\ntype: " + std::string(nrrd_type(t)) +
         "\ndimension: 3\nsizes: " + sizes_text(d) + "\nencoding: " + encoding + "\nendian: little\n" + extra;
}

std::string mhd_header(VoxelType t, const Dims& d, const std::string& extra, const std::string& data_file) {
  return "ObjectType = Image\nNDims = 3\nDimSize = " + sizes_text(d) + "\nElementType = " + met_type(t) +
         "\n" + extra + "ElementDataFile = " + data_file + "\n";
}

// ---- round trips: every format x every voxel type -----------------------------------

enum class Format { Raw, RawGz, NrrdRaw, NrrdGzip, NhdrRaw, NhdrGzip, Mhd, Mha, MhaZlib, NrrdBig, MhdBig };

const char* format_name(Format f) {
  const char* names[] = {"Raw", "RawGz", "NrrdRaw", "NrrdGzip", "NhdrRaw", "NhdrGzip",
                         "Mhd", "Mha",   "MhaZlib", "NrrdBig",  "MhdBig"};
  return names[int(f)];
}

// Writes `data` (little endian) as format f; returns the path to read.
std::string write_volume(const TempDir& dir, Format f, VoxelType t, const Dims& d, const std::string& data) {
  const std::string big = byte_swapped(data, voxel_size(t));
  const std::string scivis = std::string("vol_") + std::to_string(d[0]) + "x" + std::to_string(d[1]) + "x" +
                             std::to_string(d[2]) + "_" + voxel_type_name(t);
  switch (f) {
    case Format::Raw: write_file(dir.file(scivis + ".raw"), data); return dir.file(scivis + ".raw");
    case Format::RawGz: write_gzip(dir.file(scivis + ".raw.gz"), data); return dir.file(scivis + ".raw.gz");
    case Format::NrrdRaw: write_file(dir.file("v.nrrd"), nrrd_header(t, d, "raw") + "\n" + data); break;
    case Format::NrrdGzip:
      write_file(dir.file("v.nrrd"), nrrd_header(t, d, "gzip") + "\n" + gzip_bytes(data));
      break;
    case Format::NrrdBig:
      write_file(dir.file("v.nrrd"), "NRRD0005\ntype: " + std::string(nrrd_type(t)) +
                                         "\ndimension: 3\nsizes: " + sizes_text(d) +
                                         "\nencoding: raw\nendian: big\n\n" + big);
      break;
    case Format::NhdrRaw:
    case Format::NhdrGzip: {
      const bool gz = f == Format::NhdrGzip;
      write_file(dir.file("data.bin"), gz ? gzip_bytes(data) : data);
      write_file(dir.file("v.nhdr"), nrrd_header(t, d, gz ? "gz" : "raw", "data file: data.bin\n"));
      return dir.file("v.nhdr");
    }
    case Format::Mhd:
      write_file(dir.file("v.raw"), data);
      write_file(dir.file("v.mhd"),
                 mhd_header(t, d, "BinaryData = True\nBinaryDataByteOrderMSB = False\n", "v.raw"));
      return dir.file("v.mhd");
    case Format::MhdBig:
      write_file(dir.file("v.raw"), big);
      write_file(dir.file("v.mhd"), mhd_header(t, d, "ElementByteOrderMSB = True\n", "v.raw"));
      return dir.file("v.mhd");
    case Format::Mha:
      write_file(dir.file("v.mha"), mhd_header(t, d, "", "LOCAL") + data);
      return dir.file("v.mha");
    case Format::MhaZlib:
      write_file(dir.file("v.mha"), mhd_header(t, d, "CompressedData = True\n", "LOCAL") + zlib_bytes(data));
      return dir.file("v.mha");
  }
  return dir.file("v.nrrd");
}

class RoundTrip : public ::testing::TestWithParam<std::tuple<Format, VoxelType>> {};

TEST_P(RoundTrip, ReadsBackTheSameVoxels) {
  const auto [format, type] = GetParam();
  TempDir dir;
  const std::string data =
      random_bytes(std::size_t(kDims[0] * kDims[1] * kDims[2]) * voxel_size(type), unsigned(type) + 7);
  const Volume v = read_volume(write_volume(dir, format, type, kDims, data));
  EXPECT_EQ(v.dims, kDims);
  EXPECT_EQ(v.type, type);
  EXPECT_EQ(v.spacing, (Vec3{1, 1, 1}));
  EXPECT_EQ(v.origin, (Vec3{0, 0, 0}));
  ASSERT_EQ(v.bytes.size(), data.size());
  EXPECT_EQ(std::memcmp(v.bytes.data(), data.data(), data.size()), 0);
}

INSTANTIATE_TEST_SUITE_P(
    AllFormatsAllTypes, RoundTrip,
    ::testing::Combine(::testing::Values(Format::Raw, Format::RawGz, Format::NrrdRaw, Format::NrrdGzip,
                                         Format::NhdrRaw, Format::NhdrGzip, Format::Mhd, Format::Mha,
                                         Format::MhaZlib, Format::NrrdBig, Format::MhdBig),
                       ::testing::ValuesIn(kAllTypes)),
    [](const auto& info) {
      return std::string(format_name(std::get<0>(info.param))) + "_" +
             voxel_type_name(std::get<1>(info.param));
    });

// Byte swapping gives the right numbers, not merely the same bytes back.
TEST(VolumeIo, BigEndianValues) {
  TempDir dir;
  const Dims d{2, 1, 1};
  write_file(dir.file("s.nrrd"),
             "NRRD0004\ntype: short\ndimension: 3\nsizes: 2 1 1\nendian: big\nencoding: raw\n\n"
             "\xff\xfe\x01\x02");
  const Volume s = read_volume(dir.file("s.nrrd"));
  std::int16_t sv[2];
  std::memcpy(sv, s.bytes.data(), 4);
  EXPECT_EQ(sv[0], -2);
  EXPECT_EQ(sv[1], 0x0102);

  const double values[2] = {1.5, -0.25};
  std::string le(reinterpret_cast<const char*>(values), sizeof values);
  write_file(dir.file("d.raw"), byte_swapped(le, 8));
  write_file(dir.file("d.mhd"),
             mhd_header(VoxelType::Float64, d, "BinaryDataByteOrderMSB = True\n", "d.raw"));
  const Volume m = read_volume(dir.file("d.mhd"));
  double mv[2];
  std::memcpy(mv, m.bytes.data(), 16);
  EXPECT_EQ(mv[0], 1.5);
  EXPECT_EQ(mv[1], -0.25);
}

TEST(VolumeIo, MultiMemberGzipIsOneStream) {
  TempDir dir;
  const std::string data = random_bytes(5 * 4 * 3);
  const std::string p = dir.file("v_5x4x3_uint8.raw.gz");
  write_file(p, gzip_bytes(data.substr(0, 17)) + gzip_bytes(data.substr(17)));
  const Volume v = read_volume(p);
  EXPECT_EQ(std::string(v.bytes.begin(), v.bytes.end()), data);
}

// ---- geometry and file names ---------------------------------------------------------

TEST(VolumeIo, NrrdSpacingsAndOrigin) {
  TempDir dir;
  const std::string data = random_bytes(60);
  write_file(dir.file("a.nrrd"),
             nrrd_header(VoxelType::UInt8, kDims, "raw", "spacings: 0.5 2 1.25\n") + "\n" + data);
  EXPECT_EQ(read_volume(dir.file("a.nrrd")).spacing, (Vec3{0.5, 2, 1.25}));

  write_file(dir.file("b.nrrd"), nrrd_header(VoxelType::UInt8, kDims, "raw",
                                             "space: right-anterior-superior\n"
                                             "space directions: (0.5,0,0) ( 0, 2, 0 ) (0,0,-1.25)\n"
                                             "space origin: (10,-20.5,3e1)\nkinds: domain domain domain\n"
                                             "key:=value with: colons\n") +
                                     "\n" + data);
  const Volume b = read_volume(dir.file("b.nrrd"));
  EXPECT_EQ(b.spacing, (Vec3{0.5, 2, 1.25}));  // a flipped axis keeps its length
  EXPECT_EQ(b.origin, (Vec3{10, -20.5, 30}));

  // 4-D with a first axis of size 1: the axis is dropped.
  write_file(dir.file("c.nrrd"),
             "NRRD0004\ntype: uint8\ndimension: 4\nsizes: 1 5 4 3\nencoding: raw\n"
             "space directions: none (3,0,0) (0,4,0) (0,0,5)\n\n" +
                 data);
  const Volume c = read_volume(dir.file("c.nrrd"));
  EXPECT_EQ(c.dims, kDims);
  EXPECT_EQ(c.spacing, (Vec3{3, 4, 5}));
}

TEST(VolumeIo, NrrdByteSkip) {
  TempDir dir;
  const std::string data = random_bytes(60);
  write_file(dir.file("d.bin"), "JUNK!!!" + data);
  write_file(dir.file("a.nhdr"),
             nrrd_header(VoxelType::UInt8, kDims, "raw", "data file: d.bin\nbyte skip: 7\n"));
  write_file(dir.file("b.nhdr"),
             nrrd_header(VoxelType::UInt8, kDims, "raw", "datafile: ./d.bin\nbyte skip: -1\n"));
  write_file(dir.file("g.bin"), gzip_bytes("JUNK!!!" + data));
  write_file(dir.file("c.nhdr"),
             nrrd_header(VoxelType::UInt8, kDims, "gzip", "data file: g.bin\nbyte skip: 7\n"));
  for (const char* name : {"a.nhdr", "b.nhdr", "c.nhdr"}) {
    const Volume v = read_volume(dir.file(name));
    EXPECT_EQ(std::string(v.bytes.begin(), v.bytes.end()), data) << name;
  }
}

TEST(VolumeIo, MetaImageSpacingOriginAndSynonyms) {
  TempDir dir;
  const std::string data = random_bytes(60);
  write_file(dir.file("a.mha"),
             mhd_header(VoxelType::UInt8, kDims,
                        "ElementSpacing = 0.5 0.25 2\nOffset = 1 -2 3.5\n"
                        "TransformMatrix = 1 0 0 0 1 0 0 0 1\nAnatomicalOrientation = RAI\n",
                        "LOCAL") +
                 data);
  const Volume a = read_volume(dir.file("a.mha"));
  EXPECT_EQ(a.spacing, (Vec3{0.5, 0.25, 2}));
  EXPECT_EQ(a.origin, (Vec3{1, -2, 3.5}));

  write_file(dir.file("b.mha"),
             mhd_header(VoxelType::UInt8, kDims, "ElementSize = 3 4 5\nOrigin = 7 8 9\n", "LOCAL") + data);
  const Volume b = read_volume(dir.file("b.mha"));
  EXPECT_EQ(b.spacing, (Vec3{3, 4, 5}));
  EXPECT_EQ(b.origin, (Vec3{7, 8, 9}));

  // Data in a subdirectory, with a header to skip, and CRLF line ends.
  ASSERT_EQ(std::system(("mkdir '" + dir.file("sub") + "'").c_str()), 0);
  write_file(dir.file("sub/d.dat"), "HDR" + data);
  write_file(dir.file("c.mhd"),
             "NDims = 3\r\nDimSize = 5 4 3\r\nElementType = MET_UCHAR\r\nHeaderSize = 3\r\n"
             "ElementDataFile = sub/d.dat\r\n");
  const Volume c = read_volume(dir.file("c.mhd"));
  EXPECT_EQ(std::string(c.bytes.begin(), c.bytes.end()), data);
}

TEST(VolumeIo, OptionsOverrideFileGeometry) {
  TempDir dir;
  write_file(dir.file("a.nrrd"),
             nrrd_header(VoxelType::UInt8, kDims, "raw", "spacings: 9 9 9\n") + "\n" + random_bytes(60));
  ReadOptions o;
  o.spacing = Vec3{1, 2, 3};
  o.origin = Vec3{-1, -2, -3};
  const Volume v = read_volume(dir.file("a.nrrd"), o);
  EXPECT_EQ(v.spacing, (Vec3{1, 2, 3}));
  EXPECT_EQ(v.origin, (Vec3{-1, -2, -3}));
}

TEST(VolumeIo, RawDimsAndTypeFromTheFileName) {
  TempDir dir;
  write_file(dir.file("my_cool_vol_5x4x3_int16.raw"), random_bytes(120));
  Volume v = read_volume(dir.file("my_cool_vol_5x4x3_int16.raw"));
  EXPECT_EQ(v.dims, kDims);
  EXPECT_EQ(v.type, VoxelType::Int16);

  write_file(dir.file("7X8X9_float64.RAW"), random_bytes(7 * 8 * 9 * 8));
  v = read_volume(dir.file("7X8X9_float64.RAW"));
  EXPECT_EQ(v.dims, (Dims{7, 8, 9}));
  EXPECT_EQ(v.type, VoxelType::Float64);

  // Options override the name, dims and type independently.
  ReadOptions o;
  o.dims = Dims{3, 4, 5};
  v = read_volume(dir.file("my_cool_vol_5x4x3_int16.raw"), o);
  EXPECT_EQ(v.dims, (Dims{3, 4, 5}));
  EXPECT_EQ(v.type, VoxelType::Int16);
  o.type = VoxelType::UInt8;
  o.dims = Dims{10, 4, 3};
  v = read_volume(dir.file("my_cool_vol_5x4x3_int16.raw"), o);
  EXPECT_EQ(v.type, VoxelType::UInt8);
  EXPECT_EQ(v.dims, (Dims{10, 4, 3}));

  // A plain name works with options alone.
  write_file(dir.file("plain.raw"), random_bytes(60));
  o.dims = kDims;
  EXPECT_EQ(read_volume(dir.file("plain.raw"), o).dims, kDims);
}

// ---- bad input: the right code and one line naming the file and the problem ----------

void expect_error(const std::function<void()>& f, ErrorCode code, const std::string& path,
                  std::initializer_list<const char*> words) {
  try {
    f();
    ADD_FAILURE() << "no error for " << path;
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_EQ(int(e.code()), int(code)) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    if (!path.empty()) {
      EXPECT_NE(m.find(path), std::string::npos) << m;
    }
    for (const char* w : words) EXPECT_NE(m.find(w), std::string::npos) << "'" << w << "' not in: " << m;
  }
}

void expect_read_error(const std::string& path, ErrorCode code, std::initializer_list<const char*> words,
                       const ReadOptions& options = {}) {
  expect_error([&] { read_volume(path, options); }, code, path, words);
}

TEST(VolumeIoErrors, MissingAndUnreadableFiles) {
  TempDir dir;
  expect_read_error(dir.file("nope_5x4x3_uint8.raw"), ErrorCode::IoError, {"cannot open", "No such file"});
  expect_read_error(dir.file("nope.nrrd"), ErrorCode::IoError, {"No such file"});
  ASSERT_EQ(std::system(("mkdir '" + dir.file("d_1x1x1_uint8.raw") + "'").c_str()), 0);
  expect_read_error(dir.file("d_1x1x1_uint8.raw"), ErrorCode::IoError, {"directory"});
  // Detached data that is missing: the message names the data file.
  write_file(dir.file("a.nhdr"), nrrd_header(VoxelType::UInt8, kDims, "raw", "data file: gone.raw\n"));
  expect_error([&] { read_volume(dir.file("a.nhdr")); }, ErrorCode::IoError, dir.file("gone.raw"),
               {"No such file"});
  write_file(dir.file("a.mhd"), mhd_header(VoxelType::UInt8, kDims, "", "gone.raw"));
  expect_error([&] { read_volume(dir.file("a.mhd")); }, ErrorCode::IoError, dir.file("gone.raw"),
               {"No such file"});
  write_file(dir.file("v.vtk"), "x");
  expect_read_error(dir.file("v.vtk"), ErrorCode::Unsupported, {"unknown volume format", ".nrrd"});
}

TEST(VolumeIoErrors, RawSizeMismatch) {
  TempDir dir;
  write_file(dir.file("v_5x4x3_uint16.raw"), random_bytes(100));
  expect_read_error(dir.file("v_5x4x3_uint16.raw"), ErrorCode::InvalidInput,
                    {"truncated", "expected 120", "got 100"});
  write_file(dir.file("w_5x4x3_uint16.raw"), random_bytes(130));
  expect_read_error(dir.file("w_5x4x3_uint16.raw"), ErrorCode::InvalidInput,
                    {"larger than expected", "120", "130"});
  write_gzip(dir.file("x_5x4x3_uint16.raw.gz"), random_bytes(100));
  expect_read_error(dir.file("x_5x4x3_uint16.raw.gz"), ErrorCode::InvalidInput,
                    {"truncated", "expected 120", "got 100"});
  write_gzip(dir.file("y_5x4x3_uint16.raw.gz"), random_bytes(130));
  expect_read_error(dir.file("y_5x4x3_uint16.raw.gz"), ErrorCode::InvalidInput,
                    {"larger than expected", "120", "130"});
  write_file(dir.file("t.nrrd"), nrrd_header(VoxelType::UInt16, kDims, "raw") + "\n" + random_bytes(50));
  expect_read_error(dir.file("t.nrrd"), ErrorCode::InvalidInput, {"truncated", "expected 120", "got 50"});
  write_file(dir.file("t.mha"), mhd_header(VoxelType::Float32, kDims, "", "LOCAL") + random_bytes(10));
  expect_read_error(dir.file("t.mha"), ErrorCode::InvalidInput, {"truncated", "expected 240", "got 10"});
}

TEST(VolumeIoErrors, RawWithoutDimsOrType) {
  TempDir dir;
  for (const char* name : {"plain.raw", "vol_uint8.raw", "vol_5x4_uint8.raw", "v_5xAx3_uint8.raw"}) {
    write_file(dir.file(name), random_bytes(60));
    expect_read_error(dir.file(name), ErrorCode::InvalidInput, {"--dims X Y Z", "--type T"});
  }
  ReadOptions only_dims;
  only_dims.dims = kDims;
  expect_read_error(dir.file("plain.raw"), ErrorCode::InvalidInput, {"--type"}, only_dims);
}

TEST(VolumeIoErrors, UnknownAndUnsupportedTypes) {
  TempDir dir;
  write_file(dir.file("v_5x4x3_uint128.raw"), random_bytes(60));
  expect_read_error(dir.file("v_5x4x3_uint128.raw"), ErrorCode::InvalidInput,
                    {"unknown voxel type 'uint128'"});
  write_file(dir.file("v_5x4x3_int64.raw"), random_bytes(480));
  expect_read_error(dir.file("v_5x4x3_int64.raw"), ErrorCode::Unsupported, {"'int64' is not supported"});
  write_file(dir.file("a.nrrd"), "NRRD0004\ntype: quaternion\ndimension: 3\nsizes: 5 4 3\nencoding: raw\n\n");
  expect_read_error(dir.file("a.nrrd"), ErrorCode::InvalidInput, {"unknown voxel type 'quaternion'"});
  write_file(dir.file("b.nrrd"), "NRRD0004\ntype: unsigned long long int\ndimension: 3\nsizes: 5 4 3\n\n");
  expect_read_error(dir.file("b.nrrd"), ErrorCode::Unsupported, {"not supported"});
  write_file(dir.file("a.mha"),
             "NDims = 3\nDimSize = 5 4 3\nElementType = MET_FOO\nElementDataFile = LOCAL\n");
  expect_read_error(dir.file("a.mha"), ErrorCode::InvalidInput, {"unknown ElementType 'MET_FOO'"});
  write_file(dir.file("b.mha"),
             "NDims = 3\nDimSize = 5 4 3\nElementType = MET_LONG_LONG\nElementDataFile = LOCAL\n");
  expect_read_error(dir.file("b.mha"), ErrorCode::Unsupported, {"MET_LONG_LONG", "not supported"});
  write_file(dir.file("c.mha"),
             "NDims = 3\nDimSize = 5 4 3\nElementType = MET_FLOAT_ARRAY\nElementDataFile = LOCAL\n");
  expect_read_error(dir.file("c.mha"), ErrorCode::Unsupported, {"MET_FLOAT_ARRAY", "not supported"});
}

TEST(VolumeIoErrors, BadDims) {
  TempDir dir;
  write_file(dir.file("v_0x4x3_uint8.raw"), "");
  expect_read_error(dir.file("v_0x4x3_uint8.raw"), ErrorCode::InvalidInput, {"positive", "0 x 4 x 3"});
  write_file(dir.file("v_5x-4x3_uint8.raw"), random_bytes(60));
  expect_read_error(dir.file("v_5x-4x3_uint8.raw"), ErrorCode::InvalidInput, {"positive"});
  write_file(dir.file("neg.nrrd"), "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 5 -4 3\nencoding: raw\n\n");
  expect_read_error(dir.file("neg.nrrd"), ErrorCode::InvalidInput, {"positive"});
  write_file(dir.file("neg.mha"),
             "NDims = 3\nDimSize = 5 0 3\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n");
  expect_read_error(dir.file("neg.mha"), ErrorCode::InvalidInput, {"positive"});
  write_file(dir.file("txt.mha"),
             "NDims = 3\nDimSize = 5 four 3\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n");
  expect_read_error(dir.file("txt.mha"), ErrorCode::InvalidInput, {"bad DimSize"});
  // X*Y*Z*size overflows int64.
  write_file(dir.file("huge.nrrd"),
             "NRRD0004\ntype: double\ndimension: 3\nsizes: 4000000000 4000000000 4000000000\n\n");
  expect_read_error(dir.file("huge.nrrd"), ErrorCode::InvalidInput, {"overflow"});
  write_file(dir.file("v_99999999999x99999999999x9_uint8.raw"), "x");
  expect_read_error(dir.file("v_99999999999x99999999999x9_uint8.raw"), ErrorCode::InvalidInput, {"overflow"});
  // Far more than the file holds (1 TB): refused before allocating.
  write_file(dir.file("big.nrrd"), "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 10000 10000 10000\n\nabc");
  expect_read_error(dir.file("big.nrrd"), ErrorCode::InvalidInput,
                    {"truncated", "expected 1000000000000", "got 3"});
  write_file(dir.file("bigz.nrrd"),
             "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 10000 10000 10000\nencoding: gzip\n\n" +
                 gzip_bytes("abc"));
  expect_read_error(dir.file("bigz.nrrd"), ErrorCode::InvalidInput,
                    {"1000000000000", "compressed bytes can hold"});
  ReadOptions o;
  o.dims = Dims{5, 0, 3};
  o.type = VoxelType::UInt8;
  write_file(dir.file("p.raw"), "");
  expect_error([&] { read_volume(dir.file("p.raw"), o); }, ErrorCode::InvalidArgument, "",
               {"dims must be positive"});
}

TEST(VolumeIoErrors, CorruptGzip) {
  TempDir dir;
  const std::string gz = gzip_bytes(random_bytes(6000));  // random data: stored blocks, so
  std::string bad = gz;                                   // corrupt the deflate header itself
  bad[10] = char(0xff);
  write_file(dir.file("a_6000x1x1_uint8.raw.gz"), bad);
  expect_read_error(dir.file("a_6000x1x1_uint8.raw.gz"), ErrorCode::InvalidInput,
                    {"corrupt compressed data"});
  std::string bad_crc = gz;
  bad_crc[gz.size() - 6] ^= 1;  // the CRC32 in the trailer
  write_file(dir.file("b_6000x1x1_uint8.raw.gz"), bad_crc);
  expect_read_error(dir.file("b_6000x1x1_uint8.raw.gz"), ErrorCode::InvalidInput, {"corrupt", "check"});
  write_file(dir.file("c_6000x1x1_uint8.raw.gz"), gz.substr(0, gz.size() / 2));
  expect_read_error(dir.file("c_6000x1x1_uint8.raw.gz"), ErrorCode::InvalidInput, {"truncated"});
  write_file(dir.file("d_6000x1x1_uint8.raw.gz"), "this is not gzip at all");
  expect_read_error(dir.file("d_6000x1x1_uint8.raw.gz"), ErrorCode::InvalidInput, {"corrupt", "header"});
  write_file(dir.file("e_1x1x1_uint8.raw.gz"), "");
  expect_read_error(dir.file("e_1x1x1_uint8.raw.gz"), ErrorCode::InvalidInput, {"empty"});
  write_file(dir.file("z.mha"),
             mhd_header(VoxelType::UInt8, {6000, 1, 1}, "CompressedData = True\n", "LOCAL") +
                 zlib_bytes(random_bytes(6000)).substr(0, 3000));
  expect_read_error(dir.file("z.mha"), ErrorCode::InvalidInput, {"truncated"});
}

TEST(VolumeIoErrors, UnsupportedEncodings) {
  TempDir dir;
  for (const char* enc : {"ascii", "hex", "bzip2", "text"}) {
    write_file(dir.file("a.nrrd"), nrrd_header(VoxelType::UInt8, kDims, enc) + "\n1 2 3\n");
    expect_read_error(dir.file("a.nrrd"), ErrorCode::Unsupported, {"encoding", enc, "not supported"});
  }
  write_file(dir.file("b.nrrd"), nrrd_header(VoxelType::UInt8, kDims, "zstd") + "\n");
  expect_read_error(dir.file("b.nrrd"), ErrorCode::InvalidInput, {"unknown encoding 'zstd'"});
  write_file(dir.file("a.mha"),
             mhd_header(VoxelType::UInt8, kDims, "BinaryData = False\n", "LOCAL") + "1 2 3");
  expect_read_error(dir.file("a.mha"), ErrorCode::Unsupported, {"ASCII"});
  write_file(dir.file("l.nhdr"),
             nrrd_header(VoxelType::UInt8, kDims, "raw", "data file: LIST\na.raw\nb.raw\n"));
  expect_read_error(dir.file("l.nhdr"), ErrorCode::Unsupported, {"LIST"});
}

TEST(VolumeIoErrors, MissingRequiredFields) {
  TempDir dir;
  const std::string data = "\n" + random_bytes(60);
  write_file(dir.file("a.nrrd"), "NRRD0004\ntype: uint8\ndimension: 3\nencoding: raw\n" + data);
  expect_read_error(dir.file("a.nrrd"), ErrorCode::InvalidInput, {"missing required field 'sizes'"});
  write_file(dir.file("b.nrrd"), "NRRD0004\ndimension: 3\nsizes: 5 4 3\nencoding: raw\n" + data);
  expect_read_error(dir.file("b.nrrd"), ErrorCode::InvalidInput, {"missing required field 'type'"});
  write_file(dir.file("c.nrrd"), "NRRD0004\ntype: uint8\nsizes: 5 4 3\nencoding: raw\n" + data);
  expect_read_error(dir.file("c.nrrd"), ErrorCode::InvalidInput, {"missing required field 'dimension'"});
  write_file(dir.file("d.nhdr"), "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 5 4 3\nencoding: raw\n");
  expect_read_error(dir.file("d.nhdr"), ErrorCode::InvalidInput, {"missing required field 'data file'"});
  write_file(dir.file("e.nrrd"), "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 5 4\nencoding: raw\n" + data);
  expect_read_error(dir.file("e.nrrd"), ErrorCode::InvalidInput, {"'sizes' has 2 values"});
  write_file(dir.file("a.mha"), "NDims = 3\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n" + data);
  expect_read_error(dir.file("a.mha"), ErrorCode::InvalidInput, {"missing required field 'DimSize'"});
  write_file(dir.file("b.mha"), "NDims = 3\nDimSize = 5 4 3\nElementDataFile = LOCAL\n" + data);
  expect_read_error(dir.file("b.mha"), ErrorCode::InvalidInput, {"missing required field 'ElementType'"});
  write_file(dir.file("c.mhd"), "NDims = 3\nDimSize = 5 4 3\nElementType = MET_UCHAR\n");
  expect_read_error(dir.file("c.mhd"), ErrorCode::InvalidInput, {"missing required field 'ElementDataFile'"});
}

TEST(VolumeIoErrors, BadHeaders) {
  TempDir dir;
  write_file(dir.file("a.nrrd"), "NRRX0004\ntype: uint8\n\n");
  expect_read_error(dir.file("a.nrrd"), ErrorCode::InvalidInput, {"not a NRRD file", "bad magic"});
  write_file(dir.file("b.nrrd"), random_bytes(5000));
  expect_read_error(dir.file("b.nrrd"), ErrorCode::InvalidInput, {"bad magic"});
  write_file(dir.file("c.nrrd"), "NRRD0004\n# " + std::string(2 << 20, 'x'));  // no end of header
  expect_read_error(dir.file("c.nrrd"), ErrorCode::InvalidInput, {"longer than 1 MiB"});
  write_file(dir.file("d.nrrd"), "NRRD0004\ntype uint8\n\n");
  expect_read_error(dir.file("d.nrrd"), ErrorCode::InvalidInput, {"malformed header line 2"});
  write_file(dir.file("a.mha"), "\x89PNG garbage\n");
  expect_read_error(dir.file("a.mha"), ErrorCode::InvalidInput, {"not a MetaImage header"});
  write_file(dir.file("e.nrrd"), nrrd_header(VoxelType::UInt8, kDims, "raw", "endian: middle\n") + "\n");
  expect_read_error(dir.file("e.nrrd"), ErrorCode::InvalidInput, {"bad 'endian'"});
  write_file(dir.file("f.nrrd"),
             nrrd_header(VoxelType::UInt8, kDims, "raw", "spacings: 1 0 1\n") + "\n" + random_bytes(60));
  expect_read_error(dir.file("f.nrrd"), ErrorCode::InvalidInput, {"spacing must be finite and at least"});
  write_file(dir.file("g.nrrd"), nrrd_header(VoxelType::UInt8, kDims, "raw", "space origin: 1,2,3\n") + "\n");
  expect_read_error(dir.file("g.nrrd"), ErrorCode::InvalidInput, {"space origin"});
}

TEST(VolumeIoErrors, UnsupportedGeometry) {
  TempDir dir;
  const std::string data = "\n" + random_bytes(60);
  write_file(dir.file("a.nrrd"), "NRRD0004\ntype: uint8\ndimension: 2\nsizes: 5 12\n" + data);
  expect_read_error(dir.file("a.nrrd"), ErrorCode::Unsupported, {"dimension 2"});
  write_file(dir.file("b.nrrd"), "NRRD0004\ntype: uint8\ndimension: 4\nsizes: 3 5 4 1\n" + data);
  expect_read_error(dir.file("b.nrrd"), ErrorCode::Unsupported, {"dimension 4"});
  write_file(dir.file("b.mha"),
             "NDims = 2\nDimSize = 5 12\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n" + data);
  expect_read_error(dir.file("b.mha"), ErrorCode::Unsupported, {"NDims 2"});
  write_file(dir.file("c.mha"),
             mhd_header(VoxelType::UInt8, kDims, "ElementNumberOfChannels = 3\n", "LOCAL") + data);
  expect_read_error(dir.file("c.mha"), ErrorCode::Unsupported, {"ElementNumberOfChannels"});
}

// Rotated, permuted and flipped grids: the direction matrix's column a is the unit
// direction of index axis a, its length the spacing (NRRD vectors as teem reads them,
// MetaImage matrices as ITK does: axis a's direction is numbers 3a..3a+2).
TEST(VolumeIo, OrientedGrids) {
  TempDir dir;
  const std::string data = "\n" + random_bytes(60);
  write_file(dir.file("c.nrrd"), nrrd_header(VoxelType::UInt8, kDims, "raw",
                                             "space directions: (0.6,0.8,0) (-1.6,1.2,0) (0,0,1)\n") +
                                     data);
  Volume v = read_volume(dir.file("c.nrrd"));
  EXPECT_EQ(v.spacing, (Vec3{1, 2, 1}));
  EXPECT_EQ(v.direction, (Mat3{0.6, -0.8, 0, 0.8, 0.6, 0, 0, 0, 1}));
  write_file(dir.file("d.nrrd"), nrrd_header(VoxelType::UInt8, kDims, "raw",
                                             "space directions: (0,-0.5,0) (3,0,0) (0,0,1)\n") + data);
  v = read_volume(dir.file("d.nrrd"));
  EXPECT_EQ(v.spacing, (Vec3{0.5, 3, 1}));
  EXPECT_EQ(v.direction, (Mat3{0, 1, 0, -1, 0, 0, 0, 0, 1}));
  write_file(dir.file("e.nrrd"), nrrd_header(VoxelType::UInt8, kDims, "raw", "spacings: -2 1 0.5\n") + data);
  v = read_volume(dir.file("e.nrrd"));
  EXPECT_EQ(v.spacing, (Vec3{2, 1, 0.5}));
  EXPECT_EQ(v.direction, (Mat3{-1, 0, 0, 0, 1, 0, 0, 0, 1}));
  write_file(dir.file("a.mha"), mhd_header(VoxelType::UInt8, kDims,
                                           "TransformMatrix = 0 1 0 -1 0 0 0 0 1\nElementSpacing = 0.5 2 3\n"
                                           "AnatomicalOrientation = RAI\n", "LOCAL") + data);
  v = read_volume(dir.file("a.mha"));
  EXPECT_EQ(v.spacing, (Vec3{0.5, 2, 3}));
  EXPECT_EQ(v.direction, (Mat3{0, -1, 0, 1, 0, 0, 0, 0, 1}));
  // A singular matrix has no orientation.
  write_file(dir.file("b.mha"), mhd_header(VoxelType::UInt8, kDims, "TransformMatrix = 1 0 0 1 0 0 0 0 1\n", "LOCAL") + data);
  expect_read_error(dir.file("b.mha"), ErrorCode::InvalidInput, {"singular"});
}

TEST(VolumeIoErrors, BadOverrides) {
  TempDir dir;
  write_file(dir.file("v_5x4x3_uint8.raw"), random_bytes(60));
  ReadOptions o;
  o.spacing = Vec3{1, -1, 1};
  expect_error([&] { read_volume(dir.file("v_5x4x3_uint8.raw"), o); }, ErrorCode::InvalidArgument, "",
               {"spacing"});
  o.spacing.reset();
  o.origin = Vec3{0, std::nan(""), 0};
  expect_error([&] { read_volume(dir.file("v_5x4x3_uint8.raw"), o); }, ErrorCode::InvalidArgument, "",
               {"origin"});
}

// ---- voxel types, validate, value_range ----------------------------------------------

TEST(VoxelTypes, NamesSizesAndAliases) {
  const std::size_t sizes[] = {1, 1, 2, 2, 4, 4, 4, 8};
  for (std::size_t i = 0; i < 8; ++i) {
    EXPECT_EQ(voxel_size(kAllTypes[i]), sizes[i]);
    EXPECT_EQ(parse_voxel_type(voxel_type_name(kAllTypes[i])), kAllTypes[i]);
  }
  EXPECT_STREQ(voxel_type_name(VoxelType::Float32), "float32");
  const std::pair<const char*, VoxelType> aliases[] = {{"uchar", VoxelType::UInt8},
                                                       {"unsigned char", VoxelType::UInt8},
                                                       {"uint8_t", VoxelType::UInt8},
                                                       {"signed char", VoxelType::Int8},
                                                       {"int8_t", VoxelType::Int8},
                                                       {"short", VoxelType::Int16},
                                                       {"signed short int", VoxelType::Int16},
                                                       {"ushort", VoxelType::UInt16},
                                                       {"unsigned short", VoxelType::UInt16},
                                                       {"int", VoxelType::Int32},
                                                       {"uint", VoxelType::UInt32},
                                                       {"unsigned int", VoxelType::UInt32},
                                                       {"float", VoxelType::Float32},
                                                       {"double", VoxelType::Float64},
                                                       {"  Unsigned   CHAR ", VoxelType::UInt8}};
  for (const auto& [name, type] : aliases) EXPECT_EQ(parse_voxel_type(name), type) << name;
  for (const char* bad : {"", "uint128", "char", "int64", "unsigned"})
    EXPECT_FALSE(parse_voxel_type(bad)) << bad;
}

TEST(VoxelTypes, NrrdAcceptsEveryAlias) {
  TempDir dir;
  for (const char* alias : {"unsigned char", "uint8_t", "uchar", "uint8"}) {
    write_file(dir.file("a.nrrd"), "NRRD0004\ntype: " + std::string(alias) +
                                       "\ndimension: 3\nsizes: 5 4 3\nencoding: raw\n\n" + random_bytes(60));
    EXPECT_EQ(read_volume(dir.file("a.nrrd")).type, VoxelType::UInt8) << alias;
  }
}

TEST(VoxelTypes, Validate) {
  const float f[8] = {};
  VolumeView v{f, {2, 2, 2}, VoxelType::Float32};
  EXPECT_NO_THROW(v.validate());
  const auto bad = [&](VolumeView w, const char* word) {
    expect_error([&] { w.validate(); }, ErrorCode::InvalidArgument, "", {word});
  };
  VolumeView w = v;
  w.data = nullptr;
  bad(w, "null");
  w = v;
  w.dims = {2, 0, 2};
  bad(w, "positive");
  w = v;
  w.spacing = {1, 0, 1};
  bad(w, "spacing");
  w.spacing = {1, std::numeric_limits<double>::infinity(), 1};
  bad(w, "spacing");
  w = v;
  w.dims = {std::int64_t(1) << 31, std::int64_t(1) << 31, std::int64_t(1) << 2};
  bad(w, "overflows");
}

TEST(ValueRange, IgnoresNanAndInfinity) {
  const float inf = std::numeric_limits<float>::infinity();
  const float f[6] = {std::nanf(""), -inf, 3.5f, -1.25f, inf, 2.0f};
  EXPECT_EQ(value_range(VolumeView{f, {6, 1, 1}, VoxelType::Float32}), (std::array<double, 2>{-1.25, 3.5}));
  const double none[3] = {std::nan(""), HUGE_VAL, -HUGE_VAL};
  const auto r = value_range(VolumeView{none, {3, 1, 1}, VoxelType::Float64});
  EXPECT_TRUE(std::isnan(r[0]) && std::isnan(r[1]));
}

TEST(ValueRange, IntegerTypesAndExtremes) {
  const std::int8_t i8[4] = {-128, 5, 127, 0};
  EXPECT_EQ(value_range(VolumeView{i8, {2, 2, 1}, VoxelType::Int8}), (std::array<double, 2>{-128, 127}));
  const std::uint32_t u32[2] = {4294967295u, 7};
  EXPECT_EQ(value_range(VolumeView{u32, {1, 1, 2}, VoxelType::UInt32}),
            (std::array<double, 2>{7, 4294967295.0}));
  const std::int32_t i32[2] = {std::numeric_limits<std::int32_t>::min(), -3};
  EXPECT_EQ(value_range(VolumeView{i32, {1, 2, 1}, VoxelType::Int32}),
            (std::array<double, 2>{-2147483648.0, -3}));
  const std::uint16_t u16[1] = {65535};
  EXPECT_EQ(value_range(VolumeView{u16, {1, 1, 1}, VoxelType::UInt16}),
            (std::array<double, 2>{65535, 65535}));
}

TEST(ValueRange, LargeVolumeMatchesSerialScan) {
  const Dims d{160, 150, 140};  // 3.4 M voxels: many parallel chunks
  std::vector<float> f(std::size_t(d[0] * d[1] * d[2]));
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-100.f, 100.f);
  for (float& x : f) x = u(rng);
  f[12345] = -1000.f;
  f[f.size() - 1] = 1000.f;
  f[0] = std::nanf("");
  EXPECT_EQ(value_range(view_of(f, d)), (std::array<double, 2>{-1000, 1000}));
  std::vector<std::int16_t> s(f.size());
  for (std::size_t i = 0; i < s.size(); ++i) s[i] = std::int16_t(i % 30000) - 15000;
  EXPECT_EQ(value_range(VolumeView{s.data(), d, VoxelType::Int16}), (std::array<double, 2>{-15000, 14999}));
}

// ---- the shared test data ------------------------------------------------------------

TEST(SharedData, Silicium) {
  const std::string path = shared_data("silicium_98x34x34_uint8.raw.gz");
  if (path.empty()) GTEST_SKIP() << "../shared/data/silicium_98x34x34_uint8.raw.gz is not there";
  const Volume v = read_volume(path);
  EXPECT_EQ(v.dims, (Dims{98, 34, 34}));
  EXPECT_EQ(v.type, VoxelType::UInt8);
  ASSERT_EQ(v.bytes.size(), 113288u);
  // Computed with: gunzip -c FILE | python3 -c 'import sys,zlib; d=sys.stdin.buffer.read();
  // print(zlib.crc32(d), sum(d))' (the raw's sha256 matches MANIFEST.md: adbf15c3...).
  EXPECT_EQ(crc32(0, v.bytes.data(), uInt(v.bytes.size())), 952332845u);
  std::uint64_t sum = 0;
  for (unsigned char b : v.bytes) sum += b;
  EXPECT_EQ(sum, 4633837u);
  EXPECT_EQ(v.bytes[std::size_t((17 * 34 + 17) * 98 + 49)], 15);  // x fastest
  EXPECT_EQ(value_range(v.view()), (std::array<double, 2>{0, 255}));
}

}  // namespace
}  // namespace eg::test
