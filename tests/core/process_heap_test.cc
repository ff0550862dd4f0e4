// The process heap (core/process_heap.h; docs/architecture.md, "The process heap"): once
// prepared, an array freed and allocated again is served from memory the process keeps,
// without the kernel's page faults a fresh mapping costs.

#include "core/process_heap.h"

#include <sys/resource.h>

#include <cstdlib>
#include <cstring>

#include <gtest/gtest.h>

// The sanitizers replace malloc (GCC says so with __SANITIZE_*__, clang with __has_feature).
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define HOSMID_SANITIZER_ALLOCATOR 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
#define HOSMID_SANITIZER_ALLOCATOR 1
#endif
#endif

namespace hosmid {
namespace {

[[maybe_unused]] long MinorFaults() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_minflt;
}

// Page faults of allocating, writing and freeing `bytes`.
[[maybe_unused]] long FaultsOfOneArray(std::size_t bytes) {
  const long before = MinorFaults();
  auto* p = static_cast<unsigned char*>(std::malloc(bytes));
  EXPECT_NE(p, nullptr);
  std::memset(p, 1, bytes);
  const volatile unsigned char last = p[bytes - 1];
  EXPECT_EQ(last, 1);
  std::free(p);
  return MinorFaults() - before;
}

TEST(ProcessHeapTest, FreedArraysAreServedAgainWithoutPageFaults) {
#if defined(HOSMID_SANITIZER_ALLOCATOR)
  GTEST_SKIP() << "the sanitizers' allocator is not glibc's";
#elif !defined(__GLIBC__)
  GTEST_SKIP() << "not glibc";
#else
  if (const char* v = std::getenv("HOSMID_PROCESS_HEAP"); v != nullptr && std::strcmp(v, "off") == 0) {
    GTEST_SKIP() << "HOSMID_PROCESS_HEAP=off";
  }
  const ProcessHeap heap = PrepareProcessHeap();
  ASSERT_TRUE(heap.configured);
  const ProcessHeap again = PrepareProcessHeap();
  EXPECT_EQ(again.configured, heap.configured);
  EXPECT_EQ(again.huge_pages, heap.huge_pages);
  EXPECT_EQ(again.reserved_bytes, heap.reserved_bytes);
  // 16 MB in 4 kB pages is 4096 faults when each allocation is a fresh mapping (glibc's
  // default at this size); kept by the heap, the second round faults almost never.
  constexpr std::size_t kBytes = std::size_t{16} << 20;
  FaultsOfOneArray(kBytes);  // the heap's pages become resident
  EXPECT_LT(FaultsOfOneArray(kBytes), 64);
#endif
}

}  // namespace
}  // namespace hosmid
