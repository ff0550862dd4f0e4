#ifndef HOSMID_TESTS_SUPPORT_THREADS_VARIABLE_H_
#define HOSMID_TESTS_SUPPORT_THREADS_VARIABLE_H_

// HOSMID_THREADS (core/parallel.h) set for one scope, then restored: tests that compare
// one thread with two.

#include <cstdlib>
#include <string>

namespace hosmid::testing {

class ThreadsVariable {
 public:
  explicit ThreadsVariable(const char* value) {
    const char* old = std::getenv("HOSMID_THREADS");
    had_ = old != nullptr;
    if (had_) saved_ = old;
    setenv("HOSMID_THREADS", value, 1);
  }
  ~ThreadsVariable() {
    if (had_) {
      setenv("HOSMID_THREADS", saved_.c_str(), 1);
    } else {
      unsetenv("HOSMID_THREADS");
    }
  }
  ThreadsVariable(const ThreadsVariable&) = delete;
  ThreadsVariable& operator=(const ThreadsVariable&) = delete;

 private:
  bool had_ = false;
  std::string saved_;
};

}  // namespace hosmid::testing

#endif  // HOSMID_TESTS_SUPPORT_THREADS_VARIABLE_H_
