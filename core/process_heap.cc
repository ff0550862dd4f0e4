#include "core/process_heap.h"

#include <cstdint>
#include <cstdlib>
#include <cstring>

#if defined(__GLIBC__)
#include <malloc.h>
#include <sys/mman.h>
#include <unistd.h>
#endif

namespace hosmid {
namespace {

#if defined(__GLIBC__)
// Address space the main heap is grown by once (virtual: pages become resident only when
// written, so the peak memory is what the process uses, rounded up to huge pages).
constexpr std::size_t kReserveBytes = std::size_t{1} << 30;
// Arrays up to this size come from the (huge-page) heap, larger ones from mmap (glibc's
// largest allowed threshold on 64-bit systems).
constexpr int kMmapThresholdBytes = 32 << 20;
// glibc's default M_TOP_PAD, restored once the reserve is made.
constexpr int kDefaultTopPadBytes = 128 << 10;
constexpr std::uintptr_t kHugePageBytes = std::uintptr_t{1} << 21;

ProcessHeap Prepare() {
  ProcessHeap heap;
  if (const char* v = std::getenv("HOSMID_PROCESS_HEAP"); v != nullptr && std::strcmp(v, "off") == 0) return heap;
  // One arena for every thread (ParallelFor's and Ceres' workers allocate from the heap
  // below too), freed memory kept (never trimmed back to the kernel), arrays below the
  // threshold from the heap rather than a fresh mmap each (M_TRIM_THRESHOLD −1: never
  // trim, mallopt(3)).
  if (mallopt(M_ARENA_MAX, 1) == 0 || mallopt(M_MMAP_THRESHOLD, kMmapThresholdBytes) == 0 ||
      mallopt(M_TRIM_THRESHOLD, -1) == 0) {
    return heap;
  }
  heap.configured = true;
  // Grow the heap once by the reserve (an allocation the top of the heap cannot serve,
  // padded), advise the grown range to use huge pages, and free the allocation: the range
  // stays with the heap for every later array. Under a sanitizer (its own allocator) or
  // when the kernel refuses the growth, the heap does not move and nothing is advised.
  mallopt(M_TOP_PAD, static_cast<int>(kReserveBytes));
  const auto before = reinterpret_cast<std::uintptr_t>(sbrk(0));
  void* block = std::malloc(std::size_t{1} << 20);
  const auto after = reinterpret_cast<std::uintptr_t>(sbrk(0));
  mallopt(M_TOP_PAD, kDefaultTopPadBytes);
  const auto at = reinterpret_cast<std::uintptr_t>(block);
  if (block != nullptr && after > before && at < after) {  // the block starts in the old top
    const std::uintptr_t begin = (before + kHugePageBytes - 1) & ~(kHugePageBytes - 1);
    const std::uintptr_t end = after & ~(kHugePageBytes - 1);
    heap.reserved_bytes = static_cast<double>(after - before);
    heap.huge_pages = end > begin && madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE) == 0;
  }
  std::free(block);
  return heap;
}
#else
ProcessHeap Prepare() { return {}; }
#endif

}  // namespace

ProcessHeap PrepareProcessHeap() {
  static const ProcessHeap heap = Prepare();
  return heap;
}

}  // namespace hosmid
