#ifndef HOSMID_CORE_CHECK_H_
#define HOSMID_CORE_CHECK_H_

// Always-on invariant checks (docs/conventions.md §7, error kind 1): a broken invariant is a bug and
// aborts with file and line, in Release too.

namespace hosmid::internal {
[[noreturn]] void CheckFailed(const char* condition, const char* file, int line);
}  // namespace hosmid::internal

#define HOSMID_CHECK(condition)                                                      \
  do {                                                                               \
    if (!(condition)) ::hosmid::internal::CheckFailed(#condition, __FILE__, __LINE__); \
  } while (false)

#endif  // HOSMID_CORE_CHECK_H_
