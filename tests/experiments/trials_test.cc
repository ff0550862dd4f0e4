// Tests of experiments/support/trials.h on one process: results pass through their JSON
// text bit for bit, whatever the thread count; --resume recomputes only the trials whose
// files are missing, unreadable or of another configuration; without --resume the trial
// files of an earlier run are removed. (Several ranks: tests/experiments/trial_runs_test.py.)

#include <atomic>
#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "experiments/support/experiment.h"
#include "experiments/support/pipelines.h"
#include "experiments/support/trials.h"
#include "tests/support/command_line.h"

namespace hosmid::experiments {
namespace {

using ::testing::HasSubstr;

std::uint64_t Bits(double x) { return std::bit_cast<std::uint64_t>(x); }

CommonOptions Options(const std::filesystem::path& out, int threads, bool resume) {
  CommonOptions common;
  common.name = "trials_test";
  common.out = out;
  common.threads = threads;
  common.resume = resume;
  common.git_revision = "test";
  common.configuration = "seeds=3\n";
  return common;
}

// Trial i: doubles that are hard to print, from the RNG seeded with 100 + i.
std::vector<double> HardDoubles(std::size_t i) {
  std::mt19937_64 rng(100 + i);
  std::vector<double> v{1.0 / 3.0, -0.0, 5e-324, std::numeric_limits<double>::max(),
                        std::numeric_limits<double>::min(), 0.1 + 0.2,
                        std::numeric_limits<double>::quiet_NaN(),
                        std::numeric_limits<double>::infinity(),
                        -std::numeric_limits<double>::infinity()};
  while (v.size() < 40) {
    const double x = std::bit_cast<double>(rng());  // any bit pattern, NaNs left out
    if (!std::isnan(x)) v.push_back(x);
  }
  return v;
}

std::vector<std::vector<double>> RunHard(const CommonOptions& common, std::size_t count,
                                     std::atomic<int>* calls) {
  return RunTrials<std::vector<double>>(
      common, "hard", "hard doubles", count,
      [calls](std::size_t i) {
        ++*calls;
        return HardDoubles(i);
      },
      [](const std::vector<double>& v) { return nlohmann::json(v); }, TrialDoubles);
}

void ExpectBitIdentical(const std::vector<std::vector<double>>& results) {
  for (std::size_t i = 0; i < results.size(); ++i) {
    const std::vector<double> expected = HardDoubles(i);
    ASSERT_EQ(results[i].size(), expected.size());
    for (std::size_t k = 0; k < expected.size(); ++k) {
      if (std::isnan(expected[k])) {
        EXPECT_TRUE(std::isnan(results[i][k])) << "trial " << i << " value " << k;
      } else {
        EXPECT_EQ(Bits(results[i][k]), Bits(expected[k])) << "trial " << i << " value " << k;
      }
    }
  }
}

std::size_t TrialFiles(const std::filesystem::path& out) {
  std::size_t n = 0;
  if (!std::filesystem::exists(out / "trials")) return 0;
  for (const auto& entry : std::filesystem::directory_iterator(out / "trials")) {
    n += entry.path().extension() == ".json" ? 1 : 0;
  }
  return n;
}

TEST(TrialsTest, ResultsReadBackBitForBitWhateverTheThreads) {
  const std::filesystem::path out = testing::ScratchDirectory("trials_bits");
  for (int threads : {1, 3}) {
    std::atomic<int> calls{0};
    const auto results = RunHard(Options(out / std::to_string(threads), threads, false), 25, &calls);
    EXPECT_EQ(calls.load(), 25);
    ASSERT_EQ(results.size(), 25u);
    ExpectBitIdentical(results);
    EXPECT_EQ(TrialFiles(out / std::to_string(threads)), 25u);
  }
}

TEST(TrialsTest, ResumeComputesOnlyTheMissingTrials) {
  const std::filesystem::path out = testing::ScratchDirectory("trials_resume");
  std::atomic<int> calls{0};
  const CommonOptions first = Options(out, 2, false);
  RunHard(first, 12, &calls);
  ASSERT_EQ(calls.load(), 12);
  const std::string hash = StageHash(first, "hard", 12);

  // Interrupted: trials 3 and 7 never written, trial 5's file damaged.
  std::filesystem::remove(TrialFilePath(first, "hard", hash, 3));
  std::filesystem::remove(TrialFilePath(first, "hard", hash, 7));
  std::ofstream(TrialFilePath(first, "hard", hash, 5)) << "{\"stage\": \"hard\", \"tri";

  calls = 0;
  const CommonOptions resumed = Options(out, 2, true);
  const auto results = RunHard(resumed, 12, &calls);
  EXPECT_EQ(calls.load(), 3);
  EXPECT_EQ(resumed.trials_computed, 3u);
  EXPECT_EQ(resumed.trials_resumed, 9u);
  ExpectBitIdentical(results);

  // Everything there now: nothing to compute.
  calls = 0;
  ExpectBitIdentical(RunHard(Options(out, 1, true), 12, &calls));
  EXPECT_EQ(calls.load(), 0);
}

TEST(TrialsTest, ResumeIgnoresTheFilesOfAnotherConfiguration) {
  const std::filesystem::path out = testing::ScratchDirectory("trials_config");
  std::atomic<int> calls{0};
  RunHard(Options(out, 2, false), 6, &calls);
  CommonOptions other = Options(out, 2, true);
  other.configuration = "seeds=4\n";
  EXPECT_NE(StageHash(other, "hard", 6), StageHash(Options(out, 2, true), "hard", 6));
  EXPECT_NE(StageHash(Options(out, 2, true), "hard", 7), StageHash(Options(out, 2, true), "hard", 6));
  calls = 0;
  RunHard(other, 6, &calls);
  EXPECT_EQ(calls.load(), 6);
  // A trial file of another stage or index under the right name is not reused either.
  const CommonOptions same = Options(out, 2, true);
  const std::string hash = StageHash(same, "hard", 6);
  std::filesystem::copy_file(TrialFilePath(same, "hard", hash, 1), TrialFilePath(same, "hard", hash, 2),
                             std::filesystem::copy_options::overwrite_existing);
  calls = 0;
  ExpectBitIdentical(RunHard(same, 6, &calls));
  EXPECT_EQ(calls.load(), 1);
}

TEST(TrialsTest, WithoutResumeEarlierTrialFilesAreRemoved) {
  const std::filesystem::path out = testing::ScratchDirectory("trials_clear");
  std::atomic<int> calls{0};
  RunHard(Options(out, 2, false), 5, &calls);
  ASSERT_EQ(TrialFiles(out), 5u);
  CommonOptions again = Options(out, 2, false);
  again.seeds = 1;
  FinishCommonOptions(&again);
  EXPECT_EQ(TrialFiles(out), 0u);
  // --resume keeps them.
  RunHard(Options(out, 2, false), 5, &calls);
  CommonOptions resume = Options(out, 2, true);
  FinishCommonOptions(&resume);
  EXPECT_EQ(TrialFiles(out), 5u);
}

TEST(TrialsTest, AFailingTrialThrowsItsError) {
  const std::filesystem::path out = testing::ScratchDirectory("trials_error");
  EXPECT_THROW(
      RunTrials<double>(
          Options(out, 2, false), "fail", "failing", 8,
          [](std::size_t i) -> double {
            if (i == 5) throw std::runtime_error("trial 5 failed");
            return 1.0;
          },
          [](const double& x) { return nlohmann::json(x); }, TrialDouble),
      std::runtime_error);
}

TEST(TrialsTest, PipelineRunsAndParametersRoundTrip) {
  PipelineRun run;
  run.key = "output-error";
  run.summary.estimator = "output-error";
  run.summary.status = StatusCode::kNotConverged;
  run.summary.message = "stopped \"early\"\nsecond line";
  run.summary.estimate.parameters = Parameters::Paper();
  run.summary.estimate.parameters.D = 6.9e-4;
  run.summary.estimate.parameters.coulomb2 = 1.0 / 7.0;
  run.summary.estimate.parameters.friction_velocity = 2e-3;
  run.usable = true;
  run.relative_error << 1e-3, std::nan(""), 0.0, -0.0, 1.0 / 3.0, 5e-324, 2.5;
  run.wall_time_s = 0.125;
  const std::vector<PipelineRun> back = PipelineRunsFromJson(
      nlohmann::json::parse(EncodeTrialJson(PipelineRunsToJson({run, PipelineRun{}}))));
  ASSERT_EQ(back.size(), 2u);
  const PipelineRun& r = back[0];
  EXPECT_EQ(r.key, run.key);
  EXPECT_EQ(r.summary.estimator, run.summary.estimator);
  EXPECT_EQ(r.summary.status, run.summary.status);
  EXPECT_EQ(r.summary.message, run.summary.message);
  EXPECT_EQ(r.usable, run.usable);
  EXPECT_EQ(Bits(r.wall_time_s), Bits(run.wall_time_s));
  for (std::string_view name : kAllParameterNames) {
    const auto a = FindParameter(r.summary.estimate.parameters, name);
    const auto b = FindParameter(run.summary.estimate.parameters, name);
    ASSERT_EQ(a.has_value(), b.has_value()) << name;
    if (a) {
      EXPECT_EQ(Bits(*a), Bits(*b)) << name;
    }
  }
  EXPECT_EQ(r.summary.estimate.parameters.friction_velocity, 2e-3);
  for (int k = 0; k < 7; ++k) {
    if (k == 1) {
      EXPECT_TRUE(std::isnan(r.relative_error[k]));
    } else {
      EXPECT_EQ(Bits(r.relative_error[k]), Bits(run.relative_error[k])) << k;
    }
  }
  EXPECT_EQ(back[1].summary.status, StatusCode::kFailure);
  EXPECT_THROW(TrialDouble(nlohmann::json("1.5")), std::invalid_argument);
}

TEST(TrialsTest, ProgressLineEstimatesTheTimeLeftFromTheTrialsTimedHere) {
  // 4 resumed, 6 computed in 30 s: 5 s each, 10 left → about 50 s.
  EXPECT_EQ(Progress::Line("exp", "records", 10, 20, 4, 30.0, false),
            "exp: records 10/20 (4 resumed), 30 s elapsed, about 50 s left");
  EXPECT_EQ(Progress::Line("exp", "records", 4, 20, 4, 1.0, false),
            "exp: records 4/20 (4 resumed), 1 s elapsed");
  EXPECT_THAT(Progress::Line("exp", "records", 20, 20, 0, 12.34, true), HasSubstr("20/20 in 12.3 s"));
}

}  // namespace
}  // namespace hosmid::experiments
