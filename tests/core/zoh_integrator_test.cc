#include "core/zoh_integrator.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>

#include "core/excitation.h"
#include "solvers/simulator.h"

namespace hosmid {
namespace {

// Worst |θ − θ_truth|, |ψ − ψ_truth| over the record, rad.
double WorstAngleError(const std::vector<State4d>& states, const SimulationResult& truth) {
  EXPECT_EQ(states.size(), truth.states.size());
  double worst = 0.0;
  for (std::size_t k = 0; k < std::min(states.size(), truth.states.size()); ++k) {
    worst = std::max({worst, std::abs(states[k][0] - truth.states[k][0]),
                      std::abs(states[k][2] - truth.states[k][2])});
  }
  return worst;
}

struct AccuracyCase {
  const char* name;
  const char* excitation;
  State4d x0;
};

class ZohIntegratorAccuracyTest : public ::testing::TestWithParam<AccuracyCase> {};

// The default 3 RK4 substeps per ZOH interval stay within 1e-9 rad of the CVODE truth
// (rtol 1e-12) over 10 s at 3 kHz, and the error falls with the fourth power of the
// substep count. Measured worst errors (rad) for substeps 1, 2, 3, 4:
//   multisine at rest     5.5e-12  3.4e-13  6.7e-14  2.2e-14
//   multisine in motion   6.9e-08  4.3e-09  8.5e-10  2.7e-10
//   large deflection      3.2e-11  1.9e-12  3.6e-13  2.7e-13
//   pulses                2.0e-08  1.3e-09  2.5e-10  7.8e-11
TEST_P(ZohIntegratorAccuracyTest, MatchesCvodeTruth) {
  const AccuracyCase& c = GetParam();
  const std::vector<double> t = UniformTimeGrid(10.0, 3000.0);
  const Parameters p = Parameters::Paper();
  const TorqueProfile u = MakeExcitation(c.excitation, t, p);
  SimulationOptions so;
  so.initial_state = c.x0;
  const SimulationResult truth = Simulate(p, u, so);
  const double e3 = WorstAngleError(IntegrateHeldTorques(p, u, c.x0, 3), truth);
  EXPECT_LE(e3, 1e-9) << c.name;
  const double e1 = WorstAngleError(IntegrateHeldTorques(p, u, c.x0, 1), truth);
  // Fourth order: 3 substeps are 81× better than 1, unless both sit at CVODE's floor.
  if (e1 > 1e-11) {
    EXPECT_GT(e1 / e3, 30.0) << c.name << " e1 " << e1 << " e3 " << e3;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Excitations, ZohIntegratorAccuracyTest,
    ::testing::Values(AccuracyCase{"multisine-rest", "multisine", State4d::Zero()},
                      AccuracyCase{"multisine-moving", "multisine", State4d(0.01, 0.05, -0.02, -0.05)},
                      AccuracyCase{"large-deflection", "large-deflection", State4d::Zero()},
                      AccuracyCase{"pulses", "pulses", State4d::Zero()}),
    [](const ::testing::TestParamInfo<AccuracyCase>& param_info) {
      std::string n = param_info.param.name;
      std::replace(n.begin(), n.end(), '-', '_');
      return n;
    });

// The torque of sample k acts over [t_k, t_{k+1}) only: a single torque pulse in
// sample 0 leaves x(t_0) untouched and moves x(t_1); shifting the pulse by one sample
// shifts the response by one sample.
TEST(ZohIntegratorTest, TorqueIsHeldFromItsOwnSample) {
  TorqueProfile u;
  u.t = UniformTimeGrid(0.01, 3000.0);
  u.tau1.assign(u.size(), 0.0);
  u.tau2.assign(u.size(), 0.0);
  u.tau1[0] = 1e-3;
  const Parameters p = Parameters::Paper();
  const std::vector<State4d> x = IntegrateHeldTorques(p, u, State4d::Zero(), 3);
  EXPECT_EQ(x[0], State4d::Zero());
  // Over one interval of Δt: θ̇(t_1) ≈ τ1 Δt / Jy.
  const double dt = u.t[1] - u.t[0];
  EXPECT_NEAR(x[1][1] / (1e-3 * dt / p.Jy), 1.0, 0.05);
  TorqueProfile shifted = u;
  shifted.tau1[0] = 0.0;
  shifted.tau1[1] = 1e-3;
  const std::vector<State4d> y = IntegrateHeldTorques(p, shifted, State4d::Zero(), 3);
  EXPECT_EQ(y[1], State4d::Zero());
  for (std::size_t k = 1; k + 1 < u.size(); ++k) {
    EXPECT_NEAR((y[k + 1] - x[k]).cwiseAbs().maxCoeff(), 0.0, 1e-15) << k;
  }
}

TEST(ZohIntegratorTest, AutomaticSubstepsFollowNutationPhasePerSample) {
  const Parameters p = Parameters::Paper();
  EXPECT_EQ(AutomaticSubsteps(p, 1.0 / 3000.0), 3);  // ω_n Δt = 0.185 rad
  EXPECT_EQ(AutomaticSubsteps(p, 1.0 / 1000.0), 9);  // 0.554 rad
  EXPECT_EQ(AutomaticSubsteps(p, 1.0 / 20000.0), 1);
  EXPECT_THROW(AutomaticSubsteps(p, 0.0), std::invalid_argument);
}

// A spring-free gyroscope behind a slow logger (Quanser-like, 50 Hz) with Coulomb
// friction: the torque's slope at rest c/v_s makes the rates decay at 1440 s⁻¹, 29 per
// sample — one RK4 step per sample, which the nutation alone asks for (4 here), would be
// unstable (docs/output_error.md, "Substeps and resolvability").
TEST(ZohIntegratorTest, AutomaticSubstepsKeepTheFrictionsDecayStable) {
  Parameters p{0.116, 4.1e-3, 2.34e-2, 0.0, 1e-3, 0.0, 1e-3, std::nullopt};
  EXPECT_EQ(AutomaticSubsteps(p, 0.02), 4);  // the nutation: ω_n Δt = 0.24 rad
  EXPECT_NEAR(DampingRate(p), 1e-3 / 4.1e-3, 1e-12);
  p.coulomb1 = 5.9e-3;
  p.coulomb2 = 3.1e-3;
  const double rate = (1e-3 + 5.9e-3 / p.friction_velocity) / 4.1e-3;  // the pitch's; yaw: 160 s⁻¹
  EXPECT_NEAR(DampingRate(p), rate, 1e-9 * rate);
  EXPECT_EQ(DampingSubsteps(p, 0.02), static_cast<int>(std::ceil(rate * 0.02 / kMaxDampingPerStep)));  // 15
  EXPECT_EQ(AutomaticSubsteps(p, 0.02), DampingSubsteps(p, 0.02));
  EXPECT_EQ(AutomaticSubsteps(p, 1.0 / 3000.0), 1);  // 0.48 per sample at 3 kHz: stable in one step
  p.coulomb1 = 1.0;  // beyond the cap
  EXPECT_EQ(AutomaticSubsteps(p, 0.02), 64);
}

// Another gyroscope at another sample rate, started in motion: the automatic substep
// count keeps the integrator within 1e-9 rad of the truth (10 s at 1 kHz). The error
// is proportional to the nutation amplitude: initial rates of 0.05 rad/s (a 4e-5 rad
// lightly damped nutation here) give 1.3e-9 rad.
TEST(ZohIntegratorTest, AutomaticSubstepsAreAccurateForAnotherGyroscope) {
  const Parameters p{0.8, 1.2e-3, 1.5e-3, 6e-3, 2e-3, 5e-3, 4e-3, std::nullopt};
  const std::vector<double> t = UniformTimeGrid(10.0, 1000.0);
  const TorqueProfile u = MultisineExcitation(t);
  SimulationOptions so;
  so.initial_state = State4d(0.005, 0.02, -0.01, -0.02);
  const SimulationResult truth = Simulate(p, u, so);
  const int m = AutomaticSubsteps(p, 1e-3);
  EXPECT_LE(WorstAngleError(IntegrateHeldTorques(p, u, so.initial_state, m), truth), 1e-9) << m;
}

TEST(ZohIntegratorTest, RejectsBadArguments) {
  TorqueProfile u = MultisineExcitation(UniformTimeGrid(0.01, 3000.0));
  EXPECT_THROW(IntegrateHeldTorques(Parameters::Paper(), u, State4d::Zero(), 0),
               std::invalid_argument);
  Parameters bad = Parameters::Paper();
  bad.Jy = -1.0;
  EXPECT_THROW(IntegrateHeldTorques(bad, u, State4d::Zero(), 3), std::invalid_argument);
  u.t[3] = u.t[2];
  EXPECT_THROW(IntegrateHeldTorques(Parameters::Paper(), u, State4d::Zero(), 3),
               std::invalid_argument);
}

// A diverging model (RK4 far beyond its stability limit, ω Δt ≫ 2.8) ends the states
// at the first non-finite one instead of returning garbage.
TEST(ZohIntegratorTest, StopsAtDivergence) {
  Parameters fast = Parameters::Paper();
  fast.Jy = 1e-9;
  fast.Jz = 1e-9;
  const TorqueProfile u = MultisineExcitation(UniformTimeGrid(1.0, 3000.0));
  const std::vector<State4d> x = IntegrateHeldTorques(fast, u, State4d(0.0, 1.0, 0.0, 0.0), 1);
  EXPECT_LT(x.size(), u.size());
  for (const State4d& s : x) EXPECT_TRUE(s.allFinite());
}

// ModelAngles (remembered): the angles of the double-precision integration bit for bit,
// the same when asked again, other substeps or another x0 a different answer.
TEST(ZohIntegratorTest, ModelAnglesAreTheIntegrationsAnglesAndRememberedOnesAreToo) {
  const Parameters p = Parameters::Paper();
  const std::vector<double> t = UniformTimeGrid(0.5, 3000.0);
  const TorqueProfile u = MultisineExcitation(t);
  std::vector<Eigen::Vector2d> torque;
  for (std::size_t k = 0; k < t.size(); ++k) torque.push_back({u.tau1[k], u.tau2[k]});
  const State4d x0(1e-3, 0.0, -2e-3, 0.1);
  const std::vector<State4d> states = IntegrateHeldTorques(p, u, x0, 2);
  std::vector<double> expected;
  const ModelParameters<double> m = ToModel(p);
  for (const State4d& x : states) {
    const Eigen::Vector2d y = MeasuredAngles<double>(x, m);
    expected.insert(expected.end(), {y[0], y[1]});
  }
  EXPECT_EQ(ModelAngles(m, x0, t, torque, 2), expected);
  EXPECT_EQ(ModelAngles(m, x0, t, torque, 2), expected);  // remembered
  EXPECT_NE(ModelAngles(m, x0, t, torque, 3), expected);
  EXPECT_NE(ModelAngles(m, State4d(1e-3, 0.0, -2e-3, 0.2), t, torque, 2), expected);
  EXPECT_EQ(ModelAngles(m, x0, t, torque, 2), expected);
}

}  // namespace
}  // namespace hosmid
