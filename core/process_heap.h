#ifndef HOSMID_CORE_PROCESS_HEAP_H_
#define HOSMID_CORE_PROCESS_HEAP_H_

// The heap of a process that runs hosmid's fits (docs/architecture.md, "The process
// heap"). A fit allocates and frees arrays of megabytes many times (Ceres' Jacobian, the
// trajectories, the differentiators' outputs). glibc's defaults give each large array
// fresh pages from the kernel and return them on free, so every pass pays for its page
// faults again: on the machines of bench/README about a quarter of identify's wall time on
// a 10 s record. PrepareProcessHeap makes the allocator keep what it frees and puts the
// heap on transparent huge pages where the kernel allows them (THP "madvise" or
// "always"). Results are unchanged; only when and how memory is obtained from the kernel
// changes.

namespace hosmid {

/// What PrepareProcessHeap did (for the tests and a --verbose line).
struct ProcessHeap {
  bool configured = false;   // glibc's allocator was told to keep freed memory
  bool huge_pages = false;   // the reserved heap was advised to use huge pages
  double reserved_bytes = 0.0;  // virtual address space the heap was grown by (not resident)
};

/// Call once, first thing in main() of a binary (the hosmid CLI, the experiments, the
/// benchmarks), before any thread is started; later calls do nothing and return the first
/// call's result. A library never calls it for its host. With HOSMID_PROCESS_HEAP=off in
/// the environment, or without glibc, it does nothing. Safe under the sanitizers (their
/// allocator is left alone).
ProcessHeap PrepareProcessHeap();

}  // namespace hosmid

#endif  // HOSMID_CORE_PROCESS_HEAP_H_
