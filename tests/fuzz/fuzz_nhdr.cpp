// NRRD detached headers (.nhdr): the input is the header, then "\n@@DATA@@\n" and the
// bytes of its data file, written as both data.raw and data.gz (the names the seeds'
// "data file" fields use). Paths leaving the header's directory must be refused.
#include "io/volume_slabs.h"
#include "tests/fuzz/fuzz_support.h"

using namespace eg;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto [header, payload] = fuzz::split_at(std::string_view(reinterpret_cast<const char*>(data), size), "\n@@DATA@@\n");
  fuzz::write_scratch("data.raw", payload);
  fuzz::write_scratch("data.gz", payload);
  const std::string path = fuzz::write_scratch("v.nhdr", header);
  fuzz::expect_only_errors([&] { (void)read_volume(path); });
  fuzz::expect_only_errors([&] { fuzz::read_all_boxes(*open_volume_source(path)); });
  fuzz::expect_only_errors([&] {
    const auto slabs = io::SlabReader::open(path);
    Buffer<unsigned char> out;
    while (slabs->next_slice() < slabs->info().dims[2]) slabs->read_slices(4, out);
  });
  return 0;
}
