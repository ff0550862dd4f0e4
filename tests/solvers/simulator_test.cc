#include "solvers/simulator.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

#include <Eigen/Dense>
#include <unsupported/Eigen/MatrixFunctions>
#include <gtest/gtest.h>

#include "core/dynamics.h"
#include "core/excitation.h"
#include "core/parameters.h"
#include "tests/support/reference_integrator.h"

namespace hosmid {
namespace {

using testing::ReferenceGyroscope;
using testing::ReferenceSolution;
using testing::ReferenceState;

constexpr double kDegree = std::numbers::pi / 180.0;

ReferenceGyroscope Reference(const Parameters& p) {
  return {p.h, p.Jy, p.Jz, p.k1, p.k2, p.k3, p.k4, p.inertia_difference()};
}

// max_k max(|θ_k − θ_ref,k|, |ψ_k − ψ_ref,k|) of the true states.
double MaxAngleError(const SimulationResult& r, const std::vector<ReferenceState>& ref) {
  double error = 0.0;
  for (std::size_t k = 0; k < ref.size(); ++k) {
    error = std::max({error, std::abs(r.states[k][0] - ref[k][0]),
                      std::abs(r.states[k][2] - ref[k][2])});
  }
  return error;
}

std::vector<ReferenceState> ReferenceFor(const Parameters& p, const TorqueProfile& u,
                                         const Eigen::Vector4d& x0, int substeps,
                                         double* gap = nullptr) {
  return ReferenceSolution(Reference(p), u.t, u.tau1, u.tau2, {x0[0], x0[1], x0[2], x0[3]},
                           substeps, gap);
}

// The CVODE truth agrees with the independent RK4–Richardson reference to ≤ 1e-10 rad,
// for both the default (Taylor deviation) and the plain formulation.
class SimulatorAccuracyTest : public ::testing::TestWithParam<const char*> {};

TEST_P(SimulatorAccuracyTest, MatchesIndependentFineStepReference) {
  const Parameters p = Parameters::Paper();
  const TorqueProfile u = MakeExcitation(GetParam(), UniformTimeGrid(2.0, 3000.0), p);
  double gap = 0.0;
  const std::vector<ReferenceState> ref = ReferenceFor(p, u, Eigen::Vector4d::Zero(), 48, &gap);
  // The reference itself: RK4 with 96 substeps is within 1e-12 rad of RK4 with 48, and
  // the extrapolation removes most of that.
  ASSERT_LT(gap, 1e-12);
  for (int order : {8, 0}) {
    SimulationOptions options;
    options.taylor_order = order;
    const SimulationResult r = Simulate(p, u, options);
    const double error = MaxAngleError(r, ref);
    EXPECT_LE(error, 1e-10) << GetParam() << ", taylor_order " << order;
    RecordProperty(std::string(GetParam()) + "_order" + std::to_string(order) + "_error_rad",
                   std::to_string(error));
  }
}

INSTANTIATE_TEST_SUITE_P(Excitations, SimulatorAccuracyTest,
                         ::testing::Values("multisine", "pulses", "large-deflection"));

TEST(SimulatorTest, DefaultCoversMostIntervalsInOneCvodeStep) {
  const Parameters p = Parameters::Paper();
  const TorqueProfile u = MultisineExcitation(UniformTimeGrid(1.0, 3000.0));
  const SimulationResult r = Simulate(p, u);
  const auto intervals = static_cast<std::int64_t>(u.size() - 1);
  EXPECT_GE(r.cvode_steps, intervals);
  EXPECT_LT(r.cvode_steps, 2 * intervals);
  EXPECT_GT(r.rhs_evaluations, r.cvode_steps);
}

TEST(SimulatorTest, StartsInMotionAtAnyStartTime) {
  Parameters p = Parameters::Paper();
  p.D = 5e-4;
  const TorqueProfile u = PulseExcitation(UniformTimeGrid(1.0, 2000.0, 12.345));
  SimulationOptions options;
  options.initial_state = Eigen::Vector4d(0.1, -0.5, -0.05, 0.8);
  const SimulationResult r = Simulate(p, u, options);
  EXPECT_EQ(r.states.front(), options.initial_state);
  EXPECT_EQ(r.recording.t, u.t);
  EXPECT_LE(MaxAngleError(r, ReferenceFor(p, u, options.initial_state, 48)), 1e-10);
}

// With no springs, friction or torque, ½Jy θ̇² + ½(Jz − D sin²θ) ψ̇² is conserved.
TEST(SimulatorTest, ConservesEnergyWithoutSpringsFrictionOrTorque) {
  for (const double D : {7e-4, 4e-4}) {
    Parameters p = Parameters::Paper();
    p.k1 = p.k2 = p.k3 = p.k4 = 0.0;
    p.D = D;
    const std::vector<double> t = UniformTimeGrid(2.0, 3000.0);
    const TorqueProfile u{t, std::vector<double>(t.size()), std::vector<double>(t.size())};
    SimulationOptions options;
    options.initial_state = Eigen::Vector4d(0.3, 2.0, 0.0, 5.0);  // rad, rad/s
    const SimulationResult r = Simulate(p, u, options);
    const double e0 = KineticEnergy(r.states.front(), p);
    double drift = 0.0, theta_span = 0.0;
    for (const State4d& x : r.states) {
      drift = std::max(drift, std::abs(KineticEnergy(x, p) - e0) / e0);
      theta_span = std::max(theta_span, std::abs(x[0] - 0.3));
    }
    EXPECT_LT(drift, 1e-12) << "D = " << D;
    EXPECT_GT(theta_span, 0.01) << "the motion must be non-trivial";
  }
}

// Exact ZOH solution of the linear model (Eq. 7): x_{k+1} = Φ x_k + Γ u_k from the
// matrix exponential of [[A, B], [0, 0]] Δt.
std::vector<State4d> LinearZohSimulation(const Parameters& p, const TorqueProfile& u) {
  const LinearModel m = Linearize(p);
  const double dt = u.t[1] - u.t[0];
  Eigen::Matrix<double, 6, 6> augmented = Eigen::Matrix<double, 6, 6>::Zero();
  augmented.topLeftCorner<4, 4>() = m.A * dt;
  augmented.topRightCorner<4, 2>() = m.B * dt;
  const Eigen::Matrix<double, 6, 6> exponential = augmented.exp();
  const Eigen::Matrix4d phi = exponential.topLeftCorner<4, 4>();
  const Eigen::Matrix<double, 4, 2> gamma = exponential.topRightCorner<4, 2>();
  std::vector<State4d> x(u.size(), State4d::Zero());
  for (std::size_t k = 0; k + 1 < u.size(); ++k) {
    x[k + 1] = phi * x[k] + gamma * Eigen::Vector2d(u.tau1[k], u.tau2[k]);
  }
  return x;
}

// max |nonlinear − linear| over θ, ψ relative to max |θ, ψ|.
double RelativeLinearizationError(const Parameters& p, const TorqueProfile& u) {
  const SimulationResult r = Simulate(p, u);
  const std::vector<State4d> linear = LinearZohSimulation(p, u);
  double difference = 0.0, size = 0.0;
  for (std::size_t k = 0; k < u.size(); ++k) {
    difference = std::max({difference, std::abs(r.states[k][0] - linear[k][0]),
                           std::abs(r.states[k][2] - linear[k][2])});
    size = std::max({size, std::abs(r.states[k][0]), std::abs(r.states[k][2])});
  }
  return difference / size;
}

TEST(SimulatorTest, NonlinearAndLinearAgreeAtSmallAnglesAndDivergeAsAmplitudeSquared) {
  const Parameters p = Parameters::Paper();
  const TorqueProfile base = MultisineExcitation(UniformTimeGrid(3.0, 3000.0));
  auto scaled = [&base](double factor) {
    TorqueProfile u = base;
    for (double& v : u.tau1) v *= factor;
    for (double& v : u.tau2) v *= factor;
    return u;
  };
  // Below 1°: the linearization is good to ~1e-4 relative (terms of order θ²).
  const double small = RelativeLinearizationError(p, base);
  EXPECT_LT(small, 1e-3);
  EXPECT_GT(small, 1e-7) << "the nonlinear terms must be visible";
  // Ten times the amplitude: the relative error grows by about 10² (cubic terms).
  const double large = RelativeLinearizationError(p, scaled(10.0));
  EXPECT_GT(large / small, 30.0);
  EXPECT_LT(large / small, 300.0);
}

TEST(SimulatorTest, LargeDeflectionReachesTwentyDegreesAndLinearModelMissesIt) {
  const Parameters p = Parameters::Paper();
  const TorqueProfile u = LargeDeflectionExcitation(UniformTimeGrid(2.5, 3000.0), p);
  const SimulationResult r = Simulate(p, u);
  const std::size_t at_1_5_s = 4500;
  EXPECT_NEAR(r.states[at_1_5_s][0], 20.0 * kDegree, 0.5 * kDegree);
  EXPECT_NEAR(r.states[at_1_5_s][2], -20.0 * kDegree, 0.5 * kDegree);
  EXPECT_NEAR(r.states.back()[0], 20.0 * kDegree, 0.5 * kDegree);
  EXPECT_NEAR(r.states.back()[2], -20.0 * kDegree, 0.5 * kDegree);
  // The linear model under the same torques leaves the path during the manoeuvre (it
  // meets it again at rest, where only the springs act): by about 2% of the 20° at full
  // size, while for the same torques scaled by 1/10 (about 2°) it is ~100 times closer.
  const double full = RelativeLinearizationError(p, u);
  TorqueProfile small = u;
  for (double& v : small.tau1) v *= 0.1;
  for (double& v : small.tau2) v *= 0.1;
  const double tenth = RelativeLinearizationError(p, small);
  RecordProperty("linear_model_relative_miss_20deg", std::to_string(full));
  RecordProperty("linear_model_relative_miss_2deg", std::to_string(tenth));
  EXPECT_GT(full, 0.01);
  EXPECT_GT(full / tenth, 30.0);
}

// A torque step in the middle of the record: the simulator holds τ_k over
// [t_k, t_{k+1}) exactly, and a half-sample shift of the step would be detected.
TEST(SimulatorTest, ZeroOrderHoldIsExactAndHalfSampleShiftIsDetected) {
  const Parameters p = Parameters::Paper();
  const std::vector<double> t = UniformTimeGrid(0.2, 1000.0);
  const std::size_t step_index = 50;
  TorqueProfile u{t, std::vector<double>(t.size()), std::vector<double>(t.size())};
  for (std::size_t k = step_index; k < t.size(); ++k) {
    u.tau1[k] = 5e-3;
    u.tau2[k] = -2e-3;
  }
  const SimulationResult r = Simulate(p, u);
  // From rest under zero torque nothing moves up to and including t_50; the step acts
  // from t_50 on.
  for (std::size_t k = 0; k <= step_index; ++k) ASSERT_EQ(r.states[k], State4d::Zero()) << k;
  EXPECT_NE(r.states[step_index + 1][1], 0.0);
  const std::vector<ReferenceState> ref = ReferenceFor(p, u, Eigen::Vector4d::Zero(), 64);
  EXPECT_LE(MaxAngleError(r, ref), 1e-12);

  // The same step half a sample earlier: a 500-substep reference that switches in the
  // middle of interval 49 (resolved on a grid ten times finer).
  const std::vector<double> fine_t = UniformTimeGrid(0.2, 10000.0);
  TorqueProfile shifted{fine_t, std::vector<double>(fine_t.size()),
                        std::vector<double>(fine_t.size())};
  for (std::size_t k = 10 * step_index - 5; k < fine_t.size(); ++k) {
    shifted.tau1[k] = 5e-3;
    shifted.tau2[k] = -2e-3;
  }
  const std::vector<ReferenceState> shifted_ref =
      ReferenceFor(p, shifted, Eigen::Vector4d::Zero(), 16);
  double shift_effect = 0.0;
  for (std::size_t k = 0; k < t.size(); ++k) {
    shift_effect = std::max({shift_effect, std::abs(r.states[k][0] - shifted_ref[10 * k][0]),
                             std::abs(r.states[k][2] - shifted_ref[10 * k][2])});
  }
  EXPECT_GT(shift_effect, 1e4 * 1e-10) << "a half-sample shift is far above the tolerance";
}

TEST(SimulatorTest, AccelerationsAreTheRightLimitsAndRatesMatchTheAngles) {
  const Parameters p = Parameters::Paper();
  const TorqueProfile u = MultisineExcitation(UniformTimeGrid(1.0, 3000.0));
  const SimulationResult r = Simulate(p, u);
  const ModelParameters<double> m = ToModel(p);
  const double dt = u.t[1] - u.t[0];
  for (std::size_t k = 1; k + 1 < u.size(); ++k) {
    const Eigen::Vector2d a = Accelerations<double>(r.states[k], u.tau1[k], u.tau2[k], m);
    ASSERT_EQ(r.accelerations[k], a);
    ASSERT_EQ(r.recording.theta[k], r.states[k][0]);
    ASSERT_EQ(r.recording.psi[k], r.states[k][2]);
    // Central difference of θ: O(dt²) close to θ̇.
    const double rate = (r.states[k + 1][0] - r.states[k - 1][0]) / (2.0 * dt);
    ASSERT_NEAR(rate, r.states[k][1], 1e-3 * (std::abs(r.states[k][1]) + 1e-3)) << k;
  }
}

TEST(SimulatorTest, NoiseIsReproducibleBySeedAndHasTheRequestedSigma) {
  const Parameters p = Parameters::Paper();
  const TorqueProfile u = MultisineExcitation(UniformTimeGrid(5.0, 3000.0));
  SimulationOptions options;
  options.noise_sigma_rad = 1e-6;
  options.seed = 42;
  const SimulationResult a = Simulate(p, u, options);
  const SimulationResult b = Simulate(p, u, options);
  options.seed = 43;
  const SimulationResult c = Simulate(p, u, options);
  EXPECT_EQ(a.recording.theta, b.recording.theta);
  EXPECT_EQ(a.recording.psi, b.recording.psi);
  EXPECT_NE(a.recording.theta, c.recording.theta);
  EXPECT_EQ(a.states, c.states) << "noise must not touch the true states";
  for (int channel : {0, 2}) {
    double sum = 0.0, sum2 = 0.0;
    const std::vector<double>& measured = channel == 0 ? a.recording.theta : a.recording.psi;
    for (std::size_t k = 0; k < u.size(); ++k) {
      const double noise = measured[k] - a.states[k][channel];
      sum += noise;
      sum2 += noise * noise;
    }
    const double n = static_cast<double>(u.size());
    const double mean = sum / n;
    const double sigma = std::sqrt(sum2 / n - mean * mean);
    EXPECT_NEAR(sigma, 1e-6, 0.03e-6) << "channel " << channel;  // 15001 samples: ±0.6%
    EXPECT_NEAR(mean, 0.0, 4.0 * 1e-6 / std::sqrt(n));
  }
}

TEST(SimulatorTest, QuantizationRoundsToTheStep) {
  const Parameters p = Parameters::Paper();
  const TorqueProfile u = MultisineExcitation(UniformTimeGrid(1.0, 3000.0));
  SimulationOptions options;
  options.quantization_step_rad = 1e-4;
  const SimulationResult r = Simulate(p, u, options);
  std::size_t distinct = 0;
  for (std::size_t k = 0; k < u.size(); ++k) {
    const double q = r.recording.theta[k] / 1e-4;
    ASSERT_NEAR(q, std::round(q), 1e-6);
    ASSERT_LE(std::abs(r.recording.theta[k] - r.states[k][0]), 0.5e-4 * (1 + 1e-9));
    if (k > 0 && r.recording.theta[k] != r.recording.theta[k - 1]) ++distinct;
  }
  EXPECT_GT(distinct, 5u);
}

TEST(SimulatorTest, RejectsBadOptionsAndProfiles) {
  const Parameters p = Parameters::Paper();
  const TorqueProfile u = MultisineExcitation(UniformTimeGrid(0.01, 3000.0));
  auto with = [](auto change) {
    SimulationOptions o;
    change(o);
    return o;
  };
  EXPECT_THROW(Simulate(p, u, with([](SimulationOptions& o) { o.relative_tolerance = 0; })),
               std::invalid_argument);
  EXPECT_THROW(Simulate(p, u, with([](SimulationOptions& o) { o.taylor_order = 99; })),
               std::invalid_argument);
  EXPECT_THROW(Simulate(p, u, with([](SimulationOptions& o) { o.noise_sigma_rad = -1; })),
               std::invalid_argument);
  EXPECT_THROW(Simulate(p, u, with([](SimulationOptions& o) {
                          o.initial_state[1] = std::numeric_limits<double>::quiet_NaN();
                        })),
               std::invalid_argument);
  TorqueProfile one{{0.0}, {0.0}, {0.0}};
  EXPECT_THROW(Simulate(p, one), std::invalid_argument);
  TorqueProfile backwards = u;
  backwards.t[3] = backwards.t[2];
  EXPECT_THROW(Simulate(p, backwards), std::invalid_argument);
  TorqueProfile infinite = u;
  infinite.tau2[4] = std::numeric_limits<double>::infinity();
  EXPECT_THROW(Simulate(p, infinite), std::invalid_argument);
  Parameters bad = p;
  bad.Jy = 0.0;
  EXPECT_THROW(Simulate(bad, u), std::invalid_argument);
}

}  // namespace
}  // namespace hosmid
