// Pieces for writing test volume files by hand: byte swapping, gzip streams, NRRD type
// names. Shared by the volume reader and volume source tests.
#pragma once

#include <gtest/gtest.h>
#include <zlib.h>

#include <algorithm>
#include <string>

#include "edgegroups/edgegroups.h"
#include "support/test_support.h"

namespace eg::test {

// Each element of `element` bytes reversed: little- <-> big-endian.
inline std::string byte_swapped(std::string s, std::size_t element) {
  for (std::size_t i = 0; i + element <= s.size(); i += element)
    std::reverse(s.begin() + long(i), s.begin() + long(i + element));
  return s;
}

inline void write_gzip(const std::string& path, const std::string& bytes, const char* mode = "wb6") {
  gzFile f = gzopen(path.c_str(), mode);
  ASSERT_NE(f, nullptr);
  ASSERT_EQ(gzwrite(f, bytes.data(), unsigned(bytes.size())), int(bytes.size()));
  ASSERT_EQ(gzclose(f), Z_OK);
}

// The bytes of a gzip file holding `bytes`.
inline std::string gzip_bytes(const std::string& bytes) {
  TempDir tmp;
  write_gzip(tmp.file("x.gz"), bytes);
  return read_file(tmp.file("x.gz"));
}

inline const char* nrrd_type(VoxelType t) {
  switch (t) {
    case VoxelType::UInt8: return "uchar";
    case VoxelType::Int8: return "signed char";
    case VoxelType::UInt16: return "ushort";
    case VoxelType::Int16: return "short";
    case VoxelType::UInt32: return "uint";
    case VoxelType::Int32: return "int";
    case VoxelType::Float32: return "float";
    case VoxelType::Float64: return "double";
  }
  return "?";
}

}  // namespace eg::test
