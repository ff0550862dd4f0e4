#include "solvers/excitation_dictionary.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/excitation.h"
#include "core/parameters.h"
#include "solvers/cramer_rao_bound.h"
#include "tests/support/threads_variable.h"

namespace hosmid {
namespace {

// A small problem: 1.5 s at 1 kHz, atoms 0.05 s apart, two burst frequencies.
ExcitationDictionaryOptions SmallOptions() {
  ExcitationDictionaryOptions o;
  o.spacing_s = 0.05;
  o.burst_frequencies_hz = {60.0, 100.0};
  o.fade_s = 0.2;
  o.max_torque_nm = 0.01;
  o.max_angle_rad = 0.01;
  return o;
}

const ExcitationDictionary &Dictionary() {
  static const ExcitationDictionary d({Parameters::Paper()}, UniformTimeGrid(1.5, 1000.0),
                                      UniformTimeGrid(1.5, 2000.0), SmallOptions());
  return d;
}

// Two parameter vectors (a robust design): the prior and one with Jy, Jz 20 %
// high.
const ExcitationDictionary &RobustDictionary() {
  Parameters other = Parameters::Paper();
  other.Jy *= 1.2;
  other.Jz *= 1.2;
  static const ExcitationDictionary d({Parameters::Paper(), other}, UniformTimeGrid(1.5, 1000.0),
                                      UniformTimeGrid(1.5, 2000.0), SmallOptions());
  return d;
}

// The analytic gradient (FFT correlations through the projection and the smooth
// maxima) equals central differences of the objective, for both criteria, with
// one parameter vector and with two.
TEST(ExcitationDictionaryTest, GradientMatchesFiniteDifferences) {
  for (const ExcitationDictionary *dictionary : {&Dictionary(), &RobustDictionary()}) {
    const ExcitationDictionary &d = *dictionary;
    const Eigen::VectorXd c = d.Start(0.4, 0.2, 3);
    const ExcitationDictionary::Smoothing smoothing{8.0, 16.0};
    for (DesignCriterion criterion : {DesignCriterion::kMinimax, DesignCriterion::kDOptimal}) {
      Eigen::VectorXd gradient;
      const double value = d.Objective(c, criterion, smoothing, &gradient);
      ASSERT_TRUE(std::isfinite(value));
      ASSERT_EQ(gradient.size(), d.size());
      // Every 19th coefficient (levels and bursts of both channels).
      int checked = 0;
      for (int i = 0; i < d.size(); i += 19) {
        const double step = 1e-6 * 0.01;
        Eigen::VectorXd plus = c, minus = c;
        plus[i] += step;
        minus[i] -= step;
        const double numeric = (d.Objective(plus, criterion, smoothing, nullptr) -
                                d.Objective(minus, criterion, smoothing, nullptr)) /
                               (2.0 * step);
        EXPECT_NEAR(gradient[i], numeric,
                    1e-5 * gradient.cwiseAbs().maxCoeff() + 1e-6 * std::abs(numeric))
            << "coefficient " << i;
        ++checked;
      }
      EXPECT_GT(checked, 10);
    }
  }
}

// The sequences' FFTs run in two lanes on two threads: objective and gradient are the one-
// thread ones bit for bit (each sequence computed alike, the adjoints summed in order).
TEST(ExcitationDictionaryTest, TwoThreadsAreOneThreadBitForBit) {
  const ExcitationDictionary &d = RobustDictionary();
  const Eigen::VectorXd c = d.Start(0.4, 0.2, 3);
  const ExcitationDictionary::Smoothing smoothing{8.0, 16.0};
  auto run = [&](const char *threads, Eigen::VectorXd *gradient) {
    testing::ThreadsVariable v(threads);
    return d.Objective(c, DesignCriterion::kMinimax, smoothing, gradient);
  };
  Eigen::VectorXd one, two;
  const double a = run("1", &one), b = run("2", &two);
  ASSERT_TRUE(std::isfinite(a));
  EXPECT_EQ(a, b);
  EXPECT_EQ(one, two);
}

// The objective does not change when the torques are scaled (F(sc) = s² F(c)).
TEST(ExcitationDictionaryTest, ObjectiveIsScaleInvariant) {
  const ExcitationDictionary &d = Dictionary();
  const Eigen::VectorXd c = d.Start(0.4, 0.2, 5);
  const ExcitationDictionary::Smoothing smoothing{32.0, 128.0};
  const double a = d.Objective(c, DesignCriterion::kMinimax, smoothing, nullptr);
  const double b = d.Objective(0.37 * c, DesignCriterion::kMinimax, smoothing, nullptr);
  EXPECT_NEAR(a, b, 1e-9 * std::abs(a));
}

// The small-angle bound of the dictionary equals the nonlinear model's bound of
// the same torques (at a small amplitude), and its limit ratios are the
// torques' and angles'.
TEST(ExcitationDictionaryTest, SmallAngleBoundEqualsTheModelsBound) {
  const ExcitationDictionary &d = Dictionary();
  const std::vector<double> grid = UniformTimeGrid(1.5, 1000.0);
  Eigen::VectorXd c = d.Start(0.4, 0.3, 7);
  const ExcitationDictionary::Exact exact = d.Evaluate(c, DesignCriterion::kMinimax);
  ASSERT_TRUE(exact.regular);
  c /= exact.peak_ratio;
  // The torque limit holds on the torque grid (2 kHz); the bound is the design
  // grid's.
  std::vector<double> tau1, tau2;
  d.Torques(c, UniformTimeGrid(1.5, 2000.0), &tau1, &tau2);
  double fine_peak = 0.0;
  for (std::size_t k = 0; k < tau1.size(); ++k)
    fine_peak = std::max({fine_peak, std::abs(tau1[k]), std::abs(tau2[k])});
  EXPECT_LE(fine_peak, 0.01 * (1.0 + 1e-12));
  TorqueProfile u;
  u.t = grid;
  d.Torques(c, grid, &u.tau1, &u.tau2);
  EXPECT_EQ(u.tau1.front(), 0.0);
  EXPECT_EQ(u.tau2.back(), 0.0);
  double peak_torque = 0.0;
  for (std::size_t k = 0; k < u.size(); ++k) {
    peak_torque = std::max({peak_torque, std::abs(u.tau1[k]), std::abs(u.tau2[k])});
  }
  EXPECT_LE(peak_torque, 0.01 * (1.0 + 1e-12));
  const CramerRaoBoundResult b = CramerRaoBound(Parameters::Paper(), u, State4d::Zero(), 1.0);
  ASSERT_TRUE(b.regular);
  EXPECT_NEAR(b.relative_standard_deviations.maxCoeff() / exact.at_limits(), 1.0, 1e-3);
}

}  // namespace
}  // namespace hosmid
