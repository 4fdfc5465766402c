// Box-reading sources (io/volume_sources.h, io/volume_source.cpp) and the slab reader
// (io/volume_slabs.h): raw, NRRD and MetaImage files read in place (big-endian too)
// and caller memory give the same boxes as the in-memory volume; every format streams
// slice by slice to the same bytes read_volume reads; bad files fail with one line.
#include <gtest/gtest.h>

#include <algorithm>

#include "io/volume_slabs.h"
#include "support/test_support.h"
#include "support/volume_files.h"
#include "support/volume_samples.h"

namespace eg::test {
namespace {

std::string nrrd_header(const Dims& d, VoxelType t, const std::string& encoding, bool big) {
  return std::string("NRRD0004\ntype: ") + nrrd_type(t) + "\ndimension: 3\nsizes: " + std::to_string(d[0]) + " " +
         std::to_string(d[1]) + " " + std::to_string(d[2]) + "\nencoding: " + encoding + "\nendian: " +
         (big ? "big" : "little") + "\n";
}

const Dims kDims{23, 17, 19};

TEST(VolumeSource, ViewSourceReadsBoxesOfCallerMemory) {
  for (VoxelType t : kEveryType) {
    const std::string bytes = random_volume(kDims, t);
    const auto source = view_source(VolumeView{bytes.data(), kDims, t, {1, 2, 3}, {4, 5, 6}});
    EXPECT_EQ(source->info().spacing, (Vec3{1, 2, 3}));
    expect_boxes_match(*source, bytes, 20);
  }
}

TEST(VolumeSource, RawFilesAreReadInPlace) {
  TempDir dir;
  for (VoxelType t : kEveryType) {
    SCOPED_TRACE(voxel_type_name(t));
    const std::string bytes = random_volume(kDims, t);
    const std::string path = dir.file(std::string("v_23x17x19_") + voxel_type_name(t) + ".raw");
    write_file(path, bytes);
    const auto source = open_volume_source(path);
    EXPECT_EQ(source->info().dims, kDims);
    EXPECT_EQ(source->info().type, t);
    EXPECT_FALSE(source->stored_ranges(64).has_value());
    expect_boxes_match(*source, bytes, 20);
  }
  // Dims and type from options.
  const std::string bytes = random_volume(kDims, VoxelType::Int16);
  write_file(dir.file("plain.raw"), bytes);
  expect_boxes_match(*open_volume_source(dir.file("plain.raw"), {kDims, VoxelType::Int16, {}, {}}), bytes, 10);
}

TEST(VolumeSource, BigEndianNrrdAndMetaImageAreSwapped) {
  TempDir dir;
  for (VoxelType t : {VoxelType::UInt16, VoxelType::Int32, VoxelType::Float32, VoxelType::Float64}) {
    SCOPED_TRACE(voxel_type_name(t));
    const std::string bytes = random_volume(kDims, t);
    const std::string big = byte_swapped(bytes, voxel_size(t));
    write_file(dir.file("a.nrrd"), nrrd_header(kDims, t, "raw", true) + "\n" + big);
    expect_boxes_match(*open_volume_source(dir.file("a.nrrd")), bytes, 15);
    write_file(dir.file("d.raw"), "skip" + big);
    write_file(dir.file("d.nhdr"), nrrd_header(kDims, t, "raw", true) + "byte skip: 4\ndata file: d.raw\n");
    expect_boxes_match(*open_volume_source(dir.file("d.nhdr")), bytes, 15);
    const std::string met = t == VoxelType::UInt16 ? "MET_USHORT" : t == VoxelType::Int32 ? "MET_INT"
                            : t == VoxelType::Float32 ? "MET_FLOAT" : "MET_DOUBLE";
    write_file(dir.file("m.mha"), "NDims = 3\nDimSize = 23 17 19\nElementType = " + met +
                                      "\nBinaryDataByteOrderMSB = True\nElementDataFile = LOCAL\n" + big);
    expect_boxes_match(*open_volume_source(dir.file("m.mha")), bytes, 15);
  }
}

TEST(VolumeSource, CompressedAndTruncatedFilesAreRefused) {
  TempDir dir;
  const std::string bytes = random_volume(kDims, VoxelType::UInt8);
  write_file(dir.file("v_23x17x19_uint8.raw.gz"), gzip_bytes(bytes));
  write_file(dir.file("g.nrrd"), nrrd_header(kDims, VoxelType::UInt8, "gzip", false) + "\n" + gzip_bytes(bytes));
  for (const char* name : {"v_23x17x19_uint8.raw.gz", "g.nrrd"}) {
    try {
      open_volume_source(dir.file(name));
      ADD_FAILURE() << name;
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::Unsupported);
      EXPECT_EQ(std::string(e.what()), dir.file(name) + std::string(": gzip-compressed volumes cannot be read box by box; convert with `edgegroups brick`"));
    }
  }
  write_file(dir.file("t_23x17x19_uint8.raw"), bytes.substr(0, bytes.size() - 1));
  write_file(dir.file("t.nrrd"), nrrd_header(kDims, VoxelType::UInt8, "raw", false) + "\n" + bytes.substr(0, 100));
  for (const char* name : {"t_23x17x19_uint8.raw", "t.nrrd"}) {
    try {
      open_volume_source(dir.file(name));
      ADD_FAILURE() << name;
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::InvalidInput);
      EXPECT_NE(std::string(e.what()).find(dir.file(name) + std::string(": file is truncated")), std::string::npos) << e.what();
    }
  }
  const auto source = view_source(VolumeView{bytes.data(), kDims, VoxelType::UInt8});
  Buffer<unsigned char> out;
  EXPECT_THROW(source->read_box({0, 0, 0}, {23, 0, 0}, out), Error);
  EXPECT_THROW(source->read_box({2, 0, 0}, {1, 0, 0}, out), Error);
}

// Slices read a few at a time equal the whole volume as read_volume reads it.
void expect_slabs_match(const std::string& path, const std::string& bytes, std::int64_t step) {
  const auto reader = io::SlabReader::open(path);
  EXPECT_EQ(reader->info().dims, kDims);
  std::string all;
  Buffer<unsigned char> out;
  while (reader->next_slice() < kDims[2]) {
    reader->read_slices(step, out);
    all += as_string(out);
  }
  EXPECT_TRUE(all == bytes) << path;
  EXPECT_TRUE(all == as_string(read_volume(path).bytes)) << path;
}

TEST(SlabReader, EveryFormatStreamsTheSameBytes) {
  TempDir dir;
  const VoxelType t = VoxelType::Int16;
  const std::string bytes = random_volume(kDims, t);
  const std::string big = byte_swapped(bytes, 2);
  write_file(dir.file("v_23x17x19_int16.raw"), bytes);
  write_file(dir.file("v_23x17x19_int16.raw.gz"), gzip_bytes(bytes));
  write_file(dir.file("a.nrrd"), nrrd_header(kDims, t, "gzip", true) + "\n" + gzip_bytes(big));
  write_file(dir.file("b.nrrd"), nrrd_header(kDims, t, "raw", true) + "\n" + big);
  uLongf n = compressBound(uLong(bytes.size()));
  std::string z(n, '\0');
  compress2(reinterpret_cast<Bytef*>(&z[0]), &n, reinterpret_cast<const Bytef*>(bytes.data()), uLong(bytes.size()), 1);
  z.resize(n);
  write_file(dir.file("m.mha"),
             "NDims = 3\nDimSize = 23 17 19\nElementType = MET_SHORT\nCompressedData = True\nElementDataFile = LOCAL\n" + z);
  for (const char* name : {"v_23x17x19_int16.raw", "v_23x17x19_int16.raw.gz", "a.nrrd", "b.nrrd", "m.mha"})
    for (std::int64_t step : {1, 4, 100}) expect_slabs_match(dir.file(name), bytes, step);
}

TEST(SlabReader, TruncatedCompressedDataNamesTheFile) {
  TempDir dir;
  const std::string bytes = random_volume(kDims, VoxelType::UInt8);
  const std::string gz = gzip_bytes(bytes);
  write_file(dir.file("v_23x17x19_uint8.raw.gz"), gz.substr(0, gz.size() / 2));
  const auto reader = io::SlabReader::open(dir.file("v_23x17x19_uint8.raw.gz"));
  Buffer<unsigned char> out;
  try {
    while (reader->next_slice() < kDims[2]) reader->read_slices(3, out);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::InvalidInput);
    EXPECT_EQ(std::string(e.what()).rfind(dir.file("v_23x17x19_uint8.raw.gz") + ": ", 0), 0u) << e.what();
  }
  write_file(dir.file("s_23x17x19_uint8.raw"), bytes.substr(1));
  EXPECT_THROW(io::SlabReader::open(dir.file("s_23x17x19_uint8.raw")), Error);
}

}  // namespace
}  // namespace eg::test
