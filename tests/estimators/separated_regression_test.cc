// Eq. 34 specifics: regressor forms, the source of h, Jy, Jz, the reported stages.

#include "estimators/equation_error_details.h"
#include "estimators/separated_regression.h"

#include <algorithm>

#include <gtest/gtest.h>

#include "tests/support/estimator_reference_problems.h"

namespace hosmid {
namespace {

std::vector<std::string> StageNames(const Summary& s) {
  std::vector<std::string> names;
  for (const auto& stage : s.stages) names.push_back(stage.first);
  return names;
}

TEST(SeparatedRegressionTest, ReportsThePaperStagesAndNewtonIterations) {
  const Summary s = SeparatedRegression().Estimate(testing::PaperMultisine().data);
  ASSERT_TRUE(s.IsUsable()) << s.BriefReport();
  EXPECT_EQ(StageNames(s), (std::vector<std::string>{"law-of-gyroscope", "newton-raphson",
                                                      "joint", "separated"}));
  const EquationErrorDetails* d = s.Details<EquationErrorDetails>();
  ASSERT_NE(d, nullptr);
  ASSERT_TRUE(d->newton_iterations_Jy && d->newton_iterations_Jz && d->condition_number_joint);
  EXPECT_GE(*d->newton_iterations_Jy, 1);
  EXPECT_LE(*d->newton_iterations_Jy, 20);
  EXPECT_EQ(s.iterations, *d->newton_iterations_Jy + *d->newton_iterations_Jz);
  EXPECT_GT(*d->condition_number_joint, 1.0);
  // The law-of-gyroscope stage knows only h.
  EXPECT_TRUE(std::isnan(s.stages.front().second.parameters.Jy));
  EXPECT_NEAR(s.stages.front().second.parameters.h / 0.44, 1.0, 3e-3);
}

TEST(SeparatedRegressionTest, ExactRegressorsBeatThePapersLinearForm) {
  // docs/conventions.md §4: dropping cos θ costs 0.2 % in θ̈ even below 1°, amplified into the k's.
  const testing::ReferenceProblem& problem = testing::PaperMultisine();
  SeparatedRegression::Options linear;
  linear.regressors = SeparatedRegression::Regressors::kLinear;
  const Summary exact_summary = SeparatedRegression().Estimate(problem.data);
  const Summary linear_summary = SeparatedRegression(linear).Estimate(problem.data);
  ASSERT_TRUE(exact_summary.IsUsable() && linear_summary.IsUsable());
  const double exact = testing::WorstRelativeError(exact_summary.estimate.parameters, problem.truth);
  const double paper = testing::WorstRelativeError(linear_summary.estimate.parameters, problem.truth);
  EXPECT_LT(exact, 1e-9);
  EXPECT_GT(paper, 1e3 * exact);
}

TEST(SeparatedRegressionTest, PaperLargeParametersComeFromEqs28And31) {
  const testing::ReferenceProblem& problem = testing::PaperMultisine();
  SeparatedRegression::Options options;
  options.large_parameters = LargeParameterSource::kPaper;
  const Summary s = SeparatedRegression(options).Estimate(problem.data);
  ASSERT_TRUE(s.IsUsable()) << s.BriefReport();
  EXPECT_EQ(StageNames(s),
            (std::vector<std::string>{"law-of-gyroscope", "newton-raphson", "separated"}));
  // h, Jy, Jz are those of the stages.
  EXPECT_EQ(s.estimate.parameters.h, s.stages[0].second.parameters.h);
  EXPECT_EQ(s.estimate.parameters.Jy, s.stages[1].second.parameters.Jy);
  EXPECT_EQ(s.estimate.parameters.Jz, s.stages[1].second.parameters.Jz);
}

TEST(SeparatedRegressionTest, PaperRouteIsPhysicalOrAFailureStatus) {
  // Eq. 31 is very sensitive to the bias of Eq. 28 on this record (h is off by ~30 %):
  // whatever comes out must be physical parameters or a failure status with a reason.
  const testing::ReferenceProblem& problem = testing::OtherGyroscopePulses();
  SeparatedRegression::Options options;
  options.large_parameters = LargeParameterSource::kPaper;
  const Summary s = SeparatedRegression(options).Estimate(problem.data);
  if (s.IsUsable()) {
    EXPECT_TRUE(s.estimate.parameters.IsValid(nullptr));
  } else {
    EXPECT_FALSE(s.message.empty());
  }
}

TEST(SeparatedRegressionTest, DerivativeNoiseDegradesGracefully) {
  // White noise on the derivatives (1e-4 rad/s, 5e-3 rad/s²), a fixed seed.
  const testing::ReferenceProblem& problem = testing::PaperMultisine();
  const DifferentiatedDataset noisy = testing::WithDerivativeNoise(problem.data, 1e-6, 1e-4, 5e-3, 42);
  const Summary s = SeparatedRegression().Estimate(noisy);
  ASSERT_TRUE(s.IsUsable()) << s.BriefReport();
  EXPECT_LT(testing::WorstRelativeError(s.estimate.parameters, problem.truth), 0.05)
      << testing::RelativeErrors(s.estimate.parameters, problem.truth);
}

TEST(SeparatedRegressionTest, OptionsRejectEstimatingD) {
  SeparatedRegression::Options options;
  options.joint.estimate_D = true;
  std::string why;
  EXPECT_FALSE(options.IsValid(&why));
  EXPECT_THROW(SeparatedRegression{options}, std::invalid_argument);
}

}  // namespace
}  // namespace hosmid
