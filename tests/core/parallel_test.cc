// Independent tasks on the machine's cores (core/parallel.h) and remembered answers
// (core/memo.h): every index once, a task's exception reaches the caller, HOSMID_THREADS
// is obeyed; a hash that tells records apart and a bounded, exact-key memo.

#include <atomic>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/memo.h"
#include "core/parallel.h"
#include "tests/support/threads_variable.h"

namespace hosmid {
namespace {

using testing::ThreadsVariable;

TEST(ParallelForTest, RunsEveryIndexExactlyOnceOnEveryThreadCount) {
  for (const char* threads : {"1", "2", "3"}) {
    ThreadsVariable v(threads);
    EXPECT_EQ(WorkerThreads(), std::stoi(threads));
    std::vector<std::atomic<int>> calls(101);
    ParallelFor(calls.size(), [&](std::size_t i) { ++calls[i]; });
    for (const auto& c : calls) EXPECT_EQ(c.load(), 1) << threads << " threads";
  }
  ParallelFor(0, [](std::size_t) { FAIL() << "no task for n = 0"; });
}

TEST(ParallelForTest, NestedCallsRunOnTheTaskThread) {
  ThreadsVariable v("2");
  std::vector<int> inner_threads(4, 0);
  std::vector<std::vector<int>> inner(4, std::vector<int>(3, 0));
  ParallelFor(4, [&](std::size_t i) {
    inner_threads[i] = WorkerThreads();
    ParallelFor(3, [&](std::size_t j) { inner[i][j] += 1; });
  });
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(inner_threads[i], 1);
    EXPECT_EQ(inner[i], std::vector<int>(3, 1));
  }
  EXPECT_EQ(WorkerThreads(), 2);  // back at the outer level
}

TEST(ParallelForTest, ATaskExceptionReachesTheCallerAfterTheOthersRan) {
  ThreadsVariable v("2");
  std::atomic<int> ran{0};
  EXPECT_THROW(ParallelFor(10,
                           [&](std::size_t i) {
                             ++ran;
                             if (i == 3) throw std::runtime_error("task 3");
                           }),
               std::runtime_error);
  EXPECT_EQ(ran.load(), 10);
}

TEST(ParallelForTest, AnUnusableVariableFallsBackToTheHardware) {
  ThreadsVariable v("zero");
  EXPECT_GE(WorkerThreads(), 1);
  ThreadsVariable w("0");
  EXPECT_GE(WorkerThreads(), 1);
}

TEST(MemoTest, HashTellsOneChangedValueAndTheLengthApart) {
  std::vector<double> a(1000, 0.5);
  const std::uint64_t h = HashBytes(a.data(), a.size() * sizeof(double));
  EXPECT_EQ(h, HashBytes(a.data(), a.size() * sizeof(double)));
  a[517] = std::nextafter(0.5, 1.0);
  EXPECT_NE(h, HashBytes(a.data(), a.size() * sizeof(double)));
  a[517] = 0.5;
  EXPECT_NE(h, HashBytes(a.data(), (a.size() - 1) * sizeof(double)));
  EXPECT_NE(HashBytes(a.data(), 3), HashBytes(a.data(), 5));  // tails of odd lengths
  EXPECT_NE(h, HashBytes(a.data(), a.size() * sizeof(double), 17));
  // An empty array (whose data() may be null) hashes as nothing at all.
  const std::vector<unsigned char> none;
  EXPECT_EQ(HashBytes(none.data(), 0), HashBytes(nullptr, 0));
  EXPECT_NE(HashBytes(nullptr, 0), HashBytes(a.data(), 1));
}

TEST(MemoTest, FindsOnlyTheExactKeyAndForgetsTheOldest) {
  RecentResults<int> memo(2);
  memo.Remember({1.0, 2.0}, 12);
  memo.Remember({1.0, 3.0}, 13);
  ASSERT_TRUE(memo.Find({1.0, 2.0}).has_value());
  EXPECT_EQ(*memo.Find({1.0, 2.0}), 12);
  EXPECT_FALSE(memo.Find({1.0}).has_value());
  EXPECT_FALSE(memo.Find({1.0, std::nextafter(2.0, 3.0)}).has_value());
  memo.Remember({4.0}, 4);  // the first entry leaves
  EXPECT_FALSE(memo.Find({1.0, 2.0}).has_value());
  EXPECT_EQ(*memo.Find({1.0, 3.0}), 13);
  EXPECT_EQ(*memo.Find({4.0}), 4);
}

}  // namespace
}  // namespace hosmid
