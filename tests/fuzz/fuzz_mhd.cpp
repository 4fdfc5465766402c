// MetaImage: an input with "\n@@DATA@@\n" is a detached header (.mhd) and the bytes of
// its data file (written as data.raw and data.zraw); any other input is a .mha file.
#include "io/volume_slabs.h"
#include "tests/fuzz/fuzz_support.h"

using namespace eg;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view in(reinterpret_cast<const char*>(data), size);
  const auto [header, payload] = fuzz::split_at(in, "\n@@DATA@@\n");
  std::string path;
  if (header.size() < in.size()) {
    fuzz::write_scratch("data.raw", payload);
    fuzz::write_scratch("data.zraw", payload);
    path = fuzz::write_scratch("v.mhd", header);
  } else {
    path = fuzz::write_scratch("v.mha", in);
  }
  fuzz::expect_only_errors([&] { (void)read_volume(path); });
  fuzz::expect_only_errors([&] { fuzz::read_all_boxes(*open_volume_source(path)); });
  fuzz::expect_only_errors([&] {
    const auto slabs = io::SlabReader::open(path);
    Buffer<unsigned char> out;
    while (slabs->next_slice() < slabs->info().dims[2]) slabs->read_slices(4, out);
  });
  return 0;
}
