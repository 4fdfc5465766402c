// NRRD files with attached data (.nrrd, raw or gzip encoding): the input is the file.
// Read whole, in place box by box, and slab by slab.
#include "io/volume_slabs.h"
#include "tests/fuzz/fuzz_support.h"

using namespace eg;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = fuzz::write_scratch("v.nrrd", std::string_view(reinterpret_cast<const char*>(data), size));
  fuzz::expect_only_errors([&] { (void)read_volume(path); });
  fuzz::expect_only_errors([&] { fuzz::read_all_boxes(*open_volume_source(path)); });
  fuzz::expect_only_errors([&] {
    const auto slabs = io::SlabReader::open(path);
    Buffer<unsigned char> out;
    while (slabs->next_slice() < slabs->info().dims[2]) slabs->read_slices(3, out);
  });
  return 0;
}
