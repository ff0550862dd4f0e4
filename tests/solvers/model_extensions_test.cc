// The model extensions (offsets, bias, Coulomb friction, actuator lag; docs/model.md)
// carried consistently by the CVODE truth, the RK4 integrator of the fit and the Jet
// sensitivities: each against an independent RK4–Richardson reference that integrates
// the lag as two more ODE states (tests/support/reference_integrator.h).

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/dynamics.h"
#include "core/excitation.h"
#include "core/model_structure.h"
#include "core/parameters.h"
#include "core/zoh_integrator.h"
#include "solvers/output_sensitivities.h"
#include "solvers/simulator.h"
#include "tests/support/extended_gyroscope.h"
#include "tests/support/reference_integrator.h"

namespace hosmid {
namespace {

using testing::ReferenceGyroscope;
using testing::ReferenceSolution;
using testing::ReferenceState;

// The paper's gyroscope with every extension at the size of the real-records study.

ReferenceGyroscope Reference(const Parameters& p) {
  ReferenceGyroscope g{p.h, p.Jy, p.Jz, p.k1, p.k2, p.k3, p.k4, p.inertia_difference()};
  g.tau1_bias = p.tau1_bias.value_or(0.0);
  g.tau2_bias = p.tau2_bias.value_or(0.0);
  g.coulomb1 = p.coulomb1.value_or(0.0);
  g.coulomb2 = p.coulomb2.value_or(0.0);
  g.friction_velocity = p.friction_velocity;
  g.actuator_lag = p.actuator_lag.value_or(0.0);
  return g;
}

class ModelExtensionsTest : public ::testing::TestWithParam<std::string> {};

TEST_P(ModelExtensionsTest, TruthAndFitIntegratorMatchTheIndependentReference) {
  const ModelStructure structure = ModelStructure::Parse(GetParam());
  const Parameters p = testing::ExtendedPaperGyroscope(GetParam());
  ASSERT_TRUE(StructureOf(p) == structure);
  const TorqueProfile u = MultisineExcitation(UniformTimeGrid(2.0, 3000.0));
  SimulationOptions options;
  options.initial_state << 1e-3, 0.02, -5e-4, -0.01;  // in motion: friction reverses
  const SimulationResult truth = Simulate(p, u, options);
  double gap = 0.0;
  const std::vector<ReferenceState> ref =
      ReferenceSolution(Reference(p), u.t, u.tau1, u.tau2,
                        {options.initial_state[0], options.initial_state[1],
                         options.initial_state[2], options.initial_state[3]},
                        48, &gap);
  ASSERT_LT(gap, 1e-11);
  const double theta_offset = p.theta_offset.value_or(0.0);
  const double psi_offset = p.psi_offset.value_or(0.0);
  double truth_error = 0.0;
  for (std::size_t k = 0; k < ref.size(); ++k) {
    truth_error = std::max({truth_error, std::abs(truth.recording.theta[k] - theta_offset - ref[k][0]),
                            std::abs(truth.recording.psi[k] - psi_offset - ref[k][2])});
  }
  EXPECT_LT(truth_error, 1e-10) << GetParam();

  // The fit's outputs (RK4, 3 substeps, offsets added) within 1e-9 rad of the truth.
  std::vector<Eigen::Vector2d> torque(u.size());
  for (std::size_t k = 0; k < u.size(); ++k) torque[k] = Eigen::Vector2d(u.tau1[k], u.tau2[k]);
  const OutputTrajectory fit = ComputeOutputTrajectory(ToModel(p), options.initial_state, u.t, torque,
                                                       AutomaticSubsteps(p, u.t[1] - u.t[0]),
                                                       SensitivityLayout{}, false);
  ASSERT_TRUE(fit.finite);
  double fit_error = 0.0;
  for (std::size_t k = 0; k < u.size(); ++k) {
    fit_error = std::max({fit_error, std::abs(fit.outputs[2 * k] - truth.recording.theta[k]),
                          std::abs(fit.outputs[2 * k + 1] - truth.recording.psi[k])});
  }
  EXPECT_LT(fit_error, 1e-9) << GetParam();
}

INSTANTIATE_TEST_SUITE_P(EachGroupAndAll, ModelExtensionsTest,
                         ::testing::Values("offsets", "bias", "friction", "lag",
                                           "offsets,bias,friction,lag"),
                         [](const ::testing::TestParamInfo<std::string>& param_info) {
                           std::string name = param_info.param;
                           std::replace(name.begin(), name.end(), ',', '_');
                           return name;
                         });

TEST(ModelExtensionsTest, ExtensionsChangeTheResponse) {
  // A test that could not fail would pass with the extensions ignored: each one moves
  // the angles by far more than the tolerances above.
  const TorqueProfile u = MultisineExcitation(UniformTimeGrid(2.0, 3000.0));
  const SimulationResult nominal = Simulate(Parameters::Paper(), u);
  for (ModelExtension e : kAllModelExtensions) {
    ModelStructure s;
    s.Set(e);
    const SimulationResult r = Simulate(testing::ExtendedPaperGyroscope(ToString(e)), u);
    double change = 0.0;
    for (std::size_t k = 0; k < u.size(); ++k) {
      change = std::max({change, std::abs(r.recording.theta[k] - nominal.recording.theta[k]),
                         std::abs(r.recording.psi[k] - nominal.recording.psi[k])});
    }
    EXPECT_GT(change, 1e-7) << ToString(e);
  }
}

TEST(ModelExtensionsTest, SensitivitiesOfTheExtensionParametersMatchFiniteDifferences) {
  const ModelStructure all = ModelStructure::Parse("offsets,bias,friction,lag");
  const Parameters p = testing::ExtendedPaperGyroscope("offsets,bias,friction,lag");
  const std::vector<double> t = UniformTimeGrid(0.5, 3000.0);
  const TorqueProfile u = MultisineExcitation(t);
  std::vector<Eigen::Vector2d> torque(u.size());
  for (std::size_t k = 0; k < u.size(); ++k) torque[k] = Eigen::Vector2d(u.tau1[k], u.tau2[k]);
  const State4d x0(1e-3, 0.02, -5e-4, -0.01);
  SensitivityLayout layout;
  layout.extensions = all;
  ASSERT_EQ(layout.size(), 7 + 7 + 4);
  const std::vector<std::string> names = layout.ColumnNames();
  const OutputTrajectory jet = ComputeOutputTrajectory(ToModel(p), x0, t, torque, 3, layout, true);
  ASSERT_TRUE(jet.finite);
  for (int c = layout.extension_offset(); c < layout.initial_state_offset(); ++c) {
    const double value = *FindParameter(p, names[c]);
    const double step = 1e-4 * std::abs(value);
    Parameters plus = p, minus = p;
    SetParameter(&plus, names[c], value + step);
    SetParameter(&minus, names[c], value - step);
    const OutputTrajectory a = ComputeOutputTrajectory(ToModel(plus), x0, t, torque, 3, layout, false);
    const OutputTrajectory b = ComputeOutputTrajectory(ToModel(minus), x0, t, torque, 3, layout, false);
    const Eigen::VectorXd difference = (a.outputs - b.outputs) / (2.0 * step);
    const double scale = jet.jacobian.col(c).cwiseAbs().maxCoeff();
    ASSERT_GT(scale, 0.0) << names[c];
    EXPECT_LT((difference - jet.jacobian.col(c)).cwiseAbs().maxCoeff(), 1e-5 * scale) << names[c];
  }
}

}  // namespace
}  // namespace hosmid
