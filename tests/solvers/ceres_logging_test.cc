// solvers/internal/ceres_logging.h and solvers/solver_logging.h on a small Ceres problem whose
// cost turns non-finite away from the solution, so that Ceres logs its "Error in
// evaluating the ResidualBlock" warning through glog: quiet by default (nothing on
// stderr), verbose on request (Ceres' iteration table, its full report and its glog
// warnings on stderr), the same solution either way.

#include <cmath>
#include <limits>
#include <string>

#include <ceres/ceres.h>
#include <glog/logging.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "solvers/internal/ceres_logging.h"
#include "solvers/solver_logging.h"

namespace hosmid {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

// r(x) = x² − 9, but NaN for x > 10: the first Gauss–Newton step from x = 0.1 lands at
// x ≈ 45, where Ceres rejects it with its warning, then converges to x = 3.
class NanBeyondTen final : public ceres::SizedCostFunction<1, 1> {
 public:
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const double x = parameters[0][0];
    residuals[0] = x > 10.0 ? std::numeric_limits<double>::quiet_NaN() : x * x - 9.0;
    if (jacobians != nullptr && jacobians[0] != nullptr) jacobians[0][0] = 2.0 * x;
    return true;
  }
};

struct Solved {
  double x = 0.1;
  ceres::Solver::Summary summary;
  std::string err;  // what went to stderr during the solve and the report
};

Solved SolveAndReport() {
  Solved out;
  ceres::Problem problem;
  problem.AddResidualBlock(new NanBeyondTen, nullptr, &out.x);
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.initial_trust_region_radius = 1e6;  // the first step overshoots into the NaNs
  ApplySolverLogging(&options);
  ::testing::internal::CaptureStderr();
  ceres::Solve(options, &problem, &out.summary);
  ReportSolve(out.summary, "the test problem");
  out.err = ::testing::internal::GetCapturedStderr();
  return out;
}

class CeresLoggingTest : public ::testing::Test {
 protected:
  void TearDown() override { SetSolverVerbose(false); }
};

TEST_F(CeresLoggingTest, QuietByDefault) {
  EXPECT_FALSE(SolverVerbose());
  const Solved s = SolveAndReport();
  EXPECT_TRUE(s.summary.IsSolutionUsable()) << s.summary.BriefReport();
  EXPECT_NEAR(s.x, 3.0, 1e-6);
  // The overshoot was rejected (Ceres warned, through glog, to nowhere).
  EXPECT_GT(s.summary.num_unsuccessful_steps, 0);
  EXPECT_EQ(s.err, "");
}

TEST_F(CeresLoggingTest, VerboseShowsProgressWarningsAndTheFullReport) {
  SetSolverVerbose(true);
  EXPECT_TRUE(SolverVerbose());
  const Solved s = SolveAndReport();
  EXPECT_THAT(s.err, HasSubstr("iter      cost      cost_change"));
  EXPECT_THAT(s.err, HasSubstr("Error in evaluating the ResidualBlock"));
  EXPECT_THAT(s.err, HasSubstr("ceres: the test problem"));
  EXPECT_THAT(s.err, HasSubstr("Solver Summary"));
  EXPECT_THAT(s.err, HasSubstr("Termination:"));
  EXPECT_THAT(s.err, Not(HasSubstr("Logging before InitGoogleLogging")));
}

TEST_F(CeresLoggingTest, VerbosityChangesNothingOfTheSolution) {
  const Solved quiet = SolveAndReport();
  SetSolverVerbose(true);
  const Solved verbose = SolveAndReport();
  EXPECT_EQ(verbose.x, quiet.x);
  EXPECT_EQ(verbose.summary.final_cost, quiet.summary.final_cost);
  EXPECT_EQ(verbose.summary.num_successful_steps, quiet.summary.num_successful_steps);
  EXPECT_EQ(verbose.summary.num_unsuccessful_steps, quiet.summary.num_unsuccessful_steps);
}

TEST_F(CeresLoggingTest, ApplyingTwiceAddsOneProgressCallback) {
  SetSolverVerbose(true);
  ceres::Solver::Options options;
  ApplySolverLogging(&options);
  ApplySolverLogging(&options);
  EXPECT_EQ(options.callbacks.size(), 1u);
  EXPECT_EQ(options.logging_type, ceres::SILENT);
  EXPECT_FALSE(options.minimizer_progress_to_stdout);
  SetSolverVerbose(false);
  ApplySolverLogging(&options);
  EXPECT_TRUE(options.callbacks.empty());
}

TEST_F(CeresLoggingTest, GlogIsSetUpOnceToStderrOnly) {
  ConfigureSolverLogging();
  ConfigureSolverLogging();  // idempotent: InitGoogleLogging twice would abort
  EXPECT_TRUE(google::IsGoogleLoggingInitialized());
  EXPECT_TRUE(FLAGS_logtostderr);  // never a log file
  EXPECT_EQ(FLAGS_minloglevel, google::GLOG_FATAL);
  SetSolverVerbose(true);
  EXPECT_EQ(FLAGS_minloglevel, google::GLOG_INFO);
}

}  // namespace
}  // namespace hosmid
