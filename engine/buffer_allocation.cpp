// The allocation behind eg::Buffer (include/edgegroups/edgegroups.h). Reading a 1 GiB
// volume into a fresh buffer on this project's VMs was mostly page faults: with 2 MiB
// pages a 1 GiB read took half the time.
#include <sys/mman.h>

#include <cstdlib>
#include <new>

#include "edgegroups/edgegroups.h"

namespace eg::detail {

namespace {
constexpr std::size_t kHugePage = std::size_t(2) << 20;
}

void* allocate_buffer(std::size_t bytes) {
  if (bytes < kHugeBlockBytes) return ::operator new(bytes);
  const std::size_t rounded = (bytes + kHugePage - 1) / kHugePage * kHugePage;
  void* p = std::aligned_alloc(kHugePage, rounded);
  if (!p) throw std::bad_alloc();
#ifdef MADV_HUGEPAGE
  ::madvise(p, rounded, MADV_HUGEPAGE);  // a hint: failure only means small pages
#endif
  return p;
}

void deallocate_buffer(void* p, std::size_t bytes) noexcept {
  if (bytes < kHugeBlockBytes)
    ::operator delete(p);
  else
    std::free(p);
}

}  // namespace eg::detail
