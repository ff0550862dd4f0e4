// Eq. 28: h from the law of the gyroscope.

#include "estimators/law_of_gyroscope.h"

#include <cmath>

#include <gtest/gtest.h>

#include "tests/support/estimator_reference_problems.h"

namespace hosmid {
namespace {

// A window in which the law of the gyroscope holds exactly: h ψ̇ = τ1, −h θ̇ = τ2.
EquationErrorData ExactGyroscopeLaw(double h, int n) {
  EquationErrorData w;
  for (Eigen::VectorXd* v : {&w.theta, &w.theta_d, &w.psi, &w.psi_d, &w.theta_dd, &w.psi_dd,
                             &w.tau1, &w.tau2}) {
    v->setZero(n);
  }
  for (int k = 0; k < n; ++k) {
    const double t = 1e-3 * k;
    w.psi_d[k] = 0.01 * std::sin(2 * M_PI * 1.3 * t) + 0.004 * std::sin(2 * M_PI * 3.1 * t + 1);
    w.theta_d[k] = 0.008 * std::cos(2 * M_PI * 0.7 * t + 0.2);
    w.tau1[k] = h * w.psi_d[k];
    w.tau2[k] = -h * w.theta_d[k];
  }
  return w;
}

TEST(LawOfGyroscopeTest, PerSampleAverageIsExactWhenTheLawHolds) {
  const EquationErrorData w = ExactGyroscopeLaw(0.44, 2000);
  for (auto channels : {LawOfGyroscope::Channels::kBoth, LawOfGyroscope::Channels::kPitch,
                        LawOfGyroscope::Channels::kYaw}) {
    LawOfGyroscope::Options options;
    options.channels = channels;
    const LawOfGyroscope::Result r = LawOfGyroscope(options).Run(w);
    ASSERT_TRUE(r.status.succeeded()) << r.status.message;
    EXPECT_NEAR(r.h, 0.44, 1e-14);
    EXPECT_GT(r.samples_used, 100);
    EXPECT_NEAR(r.ratio_spread, 0.0, 1e-14);
  }
}

TEST(LawOfGyroscopeTest, LeastSquaresFormIsExactWhenTheLawHolds) {
  LawOfGyroscope::Options options;
  options.form = LawOfGyroscope::Form::kLeastSquares;
  const LawOfGyroscope::Result r = LawOfGyroscope(options).Run(ExactGyroscopeLaw(0.3, 1500));
  ASSERT_TRUE(r.status.succeeded()) << r.status.message;
  EXPECT_NEAR(r.h, 0.3, 1e-14);
}

TEST(LawOfGyroscopeTest, GuardExcludesNearZeroRates) {
  EquationErrorData w = ExactGyroscopeLaw(0.44, 2000);
  // A sample at a zero crossing of ψ̇ where the neglected terms dominate the torque:
  // its ratio τ1/ψ̇ is 1e9 N·m·s.
  w.psi_d[10] = 1e-12;
  w.tau1[10] = 1e-3;
  LawOfGyroscope::Options guarded;
  const LawOfGyroscope::Result r = LawOfGyroscope(guarded).Run(w);
  ASSERT_TRUE(r.status.succeeded()) << r.status.message;
  EXPECT_NEAR(r.h, 0.44, 1e-14);
  // Without the rate guard the one sample ruins the average: the guard matters.
  LawOfGyroscope::Options unguarded;
  unguarded.min_rate_fraction = 1e-300;
  unguarded.min_torque_fraction = 0.0;
  const LawOfGyroscope::Result bad = LawOfGyroscope(unguarded).Run(w);
  EXPECT_GT(std::abs(bad.h - 0.44), 1e3);
}

TEST(LawOfGyroscopeTest, NoRateIsInsufficientExcitation) {
  EquationErrorData w = ExactGyroscopeLaw(0.44, 100);
  w.psi_d.setZero();
  w.theta_d.setZero();
  for (auto form : {LawOfGyroscope::Form::kPerSampleAverage, LawOfGyroscope::Form::kLeastSquares}) {
    LawOfGyroscope::Options options;
    options.form = form;
    const LawOfGyroscope::Result r = LawOfGyroscope(options).Run(w);
    EXPECT_EQ(r.status.code, StatusCode::kInsufficientExcitation);
    EXPECT_FALSE(r.status.message.empty());
    EXPECT_TRUE(std::isnan(r.h));
  }
}

TEST(LawOfGyroscopeTest, ApproximatesHOnTheSimulatedGyroscope) {
  // The neglected inertia, spring and friction torques bias Eq. 28 by ~1e-3 relative.
  const testing::ReferenceProblem& problem = testing::PaperMultisine();
  const EquationErrorData w = ExtractValidWindow(problem.data);
  for (auto form : {LawOfGyroscope::Form::kPerSampleAverage, LawOfGyroscope::Form::kLeastSquares}) {
    LawOfGyroscope::Options options;
    options.form = form;
    const LawOfGyroscope::Result r = LawOfGyroscope(options).Run(w);
    ASSERT_TRUE(r.status.succeeded()) << r.status.message;
    EXPECT_NEAR(r.h / problem.truth.h, 1.0, 3e-3);
  }
}

TEST(LawOfGyroscopeTest, OptionsRejectOutOfRangeFractions) {
  LawOfGyroscope::Options options;
  options.min_rate_fraction = 0.0;
  std::string why;
  EXPECT_FALSE(options.IsValid(&why));
  EXPECT_NE(why.find("min_rate_fraction"), std::string::npos) << why;
  options = {};
  options.min_torque_fraction = 1.5;
  EXPECT_FALSE(options.IsValid(&why));
}

}  // namespace
}  // namespace hosmid
