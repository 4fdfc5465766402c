// Headerless raw volumes, plain and gzip: the first five bytes choose the encoding and
// the layout (dims 1..16 each, a voxel type), the rest is the file. Read whole, in place
// box by box, and slab by slab (the brick converter's reader).
#include "io/volume_slabs.h"
#include "tests/fuzz/fuzz_support.h"

using namespace eg;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 5) return 0;
  const bool gz = data[0] & 1;
  ReadOptions options;
  options.dims = Dims{data[1] % 16 + 1, data[2] % 16 + 1, data[3] % 16 + 1};
  options.type = VoxelType(data[4] % 8);
  const std::string path =
      fuzz::write_scratch(gz ? "v.raw.gz" : "v.raw", std::string_view(reinterpret_cast<const char*>(data) + 5, size - 5));
  fuzz::expect_only_errors([&] { (void)read_volume(path, options); });
  if (!gz) fuzz::expect_only_errors([&] { fuzz::read_all_boxes(*open_volume_source(path, options)); });
  fuzz::expect_only_errors([&] {
    const auto slabs = io::SlabReader::open(path, options);
    Buffer<unsigned char> out;
    while (slabs->next_slice() < slabs->info().dims[2]) slabs->read_slices(5, out);
  });
  return 0;
}
