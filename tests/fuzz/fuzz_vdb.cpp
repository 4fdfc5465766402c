// OpenVDB files: the input is the .vdb. Two targets share this harness with different
// seed corpora: fuzz_vdb_tiled (files from `edgegroups brick`: the tiled source, one
// grid read whole per tile) and fuzz_vdb_plain (files other tools write: level sets, fog
// volumes, half floats, several grids; the plain source with OpenVDB's delayed loading).
// Every sample of a small volume is read, box by box, through a small tile cache.
#include "tests/fuzz/fuzz_support.h"

using namespace eg;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = fuzz::write_scratch("v.vdb", std::string_view(reinterpret_cast<const char*>(data), size));
  ReadOptions options;
  options.cache_bytes = std::size_t(1) << 20;
  fuzz::expect_only_errors([&] { fuzz::read_all_boxes(*open_volume_source(path, options)); });
  return 0;
}
