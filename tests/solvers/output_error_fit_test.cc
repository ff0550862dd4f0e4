#include "solvers/output_error_fit.h"

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/LU>
#include <Eigen/QR>
#include <gtest/gtest.h>

#include "core/excitation.h"
#include "core/zoh_integrator.h"
#include "solvers/output_sensitivities.h"
#include "solvers/simulator.h"

namespace hosmid {
namespace {

OutputErrorData FromSimulation(const SimulationResult& sim) {
  OutputErrorData d;
  d.t = sim.recording.t;
  d.theta_measured = sim.recording.theta;
  d.psi_measured = sim.recording.psi;
  for (std::size_t k = 0; k < d.t.size(); ++k) {
    d.torque.push_back({sim.recording.tau1[k], sim.recording.tau2[k]});
  }
  return d;
}

// The paper's gyroscope, 3 s of the multisine at 3 kHz, 1e-6 rad of noise from `seed`.
OutputErrorData NoisyMultisine(unsigned seed) {
  SimulationOptions so;
  so.noise_sigma_rad = 1e-6;
  so.seed = seed;
  return FromSimulation(
      Simulate(Parameters::Paper(), MultisineExcitation(UniformTimeGrid(3.0, 3000.0)), so));
}

Parameters Scaled(const Parameters& p, const double (&f)[7]) {
  ParameterVector v = ToVector(p);
  for (int i = 0; i < 7; ++i) v[i] *= f[i];
  return FromVector(v);
}

// 10 s noiseless multisine from ±20%: Levenberg–Marquardt reaches the truth to
// rounding (measured worst ≈ 4e-11 in 6 iterations, ~30 ms per Jacobian pass).
TEST(OutputErrorFitTest, NoiselessConvergesToTruth) {
  const Parameters truth = Parameters::Paper();
  const SimulationResult sim = Simulate(truth, MultisineExcitation(UniformTimeGrid(10.0, 3000.0)));
  const OutputErrorData data = FromSimulation(sim);
  const OutputErrorFitResult r =
      FitOutputError(data, Scaled(truth, {1.2, 0.8, 1.2, 0.8, 1.2, 0.8, 1.2}), State4d::Zero());
  ASSERT_TRUE(r.status.usable()) << r.status.message;
  EXPECT_TRUE(r.status.succeeded()) << r.termination << " " << r.status.message;
  const ParameterVector e = ToVector(r.parameters);
  const ParameterVector t = ToVector(truth);
  EXPECT_LT(((e - t).array() / t.array()).abs().maxCoeff(), 1e-8);
  EXPECT_LT(r.iterations, 20);
  EXPECT_LT(r.residual_rms_rad, 1e-11);
  EXPECT_GT(r.initial_cost, 1e10 * r.final_cost);
  EXPECT_EQ(r.horizon_stages, 1);
}

// The continuation (growing horizon) reaches the same optimum.
TEST(OutputErrorFitTest, HorizonContinuationReachesTheSameOptimum) {
  const Parameters truth = Parameters::Paper();
  SimulationOptions so;
  so.noise_sigma_rad = 1e-6;
  so.initial_state = State4d(0.0, 0.02, 0.0, -0.02);
  const SimulationResult sim = Simulate(truth, MultisineExcitation(UniformTimeGrid(2.0, 3000.0)), so);
  const OutputErrorData data = FromSimulation(sim);
  const Parameters start = Scaled(truth, {1.1, 0.9, 1.1, 0.9, 1.1, 0.9, 1.1});
  OutputErrorFitOptions grow;
  grow.initial_horizon_s = 0.1;
  const OutputErrorFitResult a = FitOutputError(data, start, State4d::Zero());
  const OutputErrorFitResult b = FitOutputError(data, start, State4d::Zero(), grow);
  ASSERT_TRUE(a.status.usable() && b.status.usable()) << a.status.message << " / " << b.status.message;
  EXPECT_EQ(b.horizon_stages, 4);  // 0.1 s, 0.4 s, 1.6 s, 2 s
  ASSERT_TRUE(a.standard_errors.has_value());
  for (int i = 0; i < 7; ++i) {
    EXPECT_NEAR(ToVector(a.parameters)[i], ToVector(b.parameters)[i], 1e-3 * (*a.standard_errors)[i]);
  }
  EXPECT_NEAR(a.noise_sigma_rad / 1e-6, 1.0, 0.05);
}

// The standard errors (ceres::Covariance on the square-root-information form) and the
// CRLB at the estimate are σ̂ √diag((SᵀS)⁻¹) of the whole stored sensitivity matrix S at
// the estimate (initial state included as nuisance), computed here independently by a
// QR of S itself.
TEST(OutputErrorFitTest, StandardErrorsAreTheGaussNewtonCovarianceOfTheWholeRecord) {
  const Parameters truth = Parameters::Paper();
  const OutputErrorData data = NoisyMultisine(3);
  const OutputErrorFitResult r = FitOutputError(data, truth, State4d::Zero());
  ASSERT_TRUE(r.status.usable() && r.standard_errors && r.crlb_standard_deviations) << r.status.message;
  SensitivityLayout layout;  // 7 parameters + x(t_0), D = Jy
  const OutputTrajectory y = ComputeOutputTrajectory(ToModel(r.parameters), r.initial_state, data.t,
                                                     data.torque, r.substeps, layout, true);
  ASSERT_TRUE(y.finite);
  const Eigen::MatrixXd s = y.jacobian;
  Eigen::VectorXd norms = s.colwise().norm().transpose();
  const Eigen::MatrixXd scaled = s * norms.cwiseInverse().asDiagonal();
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(scaled);
  const Eigen::MatrixXd rr = qr.matrixQR().topRows(s.cols()).triangularView<Eigen::Upper>();
  const Eigen::MatrixXd r_inverse = rr.inverse();
  const ParameterVector se = *r.standard_errors;
  const ParameterVector crlb = *r.crlb_standard_deviations;
  for (int i = 0; i < 7; ++i) {
    const double expected = r.noise_sigma_rad * r_inverse.row(i).norm() / norms[i];
    EXPECT_NEAR(se[i], expected, 1e-6 * expected) << kParameterNames[i];
    EXPECT_NEAR(crlb[i], expected, 1e-6 * expected) << kParameterNames[i];
  }
}

// The Jacobian passes take fewer substeps (they only steer Levenberg–Marquardt): the
// optimum is the fit's with exact Jacobians, to a negligible fraction of a standard error;
// the standard errors, from the last of these passes, agree to 1e-4 of themselves (~3e-6
// here; their own sampling error is √(2/N) ≈ 1e-2).
TEST(OutputErrorFitTest, CheaperJacobianPassesLeaveTheOptimum) {
  const Parameters truth = Parameters::Paper();
  const OutputErrorData data = NoisyMultisine(5);
  const Parameters start = Scaled(truth, {1.01, 0.9, 1.1, 0.9, 1.1, 0.9, 1.1});
  OutputErrorFitOptions exact;
  exact.jacobian_substeps = 64;  // capped at substeps: exact Jacobians
  const OutputErrorFitResult a = FitOutputError(data, start, State4d::Zero(), exact);
  const OutputErrorFitResult b = FitOutputError(data, start, State4d::Zero());
  ASSERT_TRUE(a.status.usable() && b.status.usable() && a.standard_errors && b.standard_errors)
      << a.status.message << b.status.message;
  ASSERT_GE(a.substeps, 3);  // so that the automatic Jacobian passes take fewer
  for (int i = 0; i < 7; ++i) {
    const double se = (*a.standard_errors)[i];
    EXPECT_LE(std::abs(ToVector(a.parameters)[i] - ToVector(b.parameters)[i]), 1e-3 * se) << kParameterNames[i];
    EXPECT_NEAR((*b.standard_errors)[i], se, 1e-4 * se) << kParameterNames[i];
  }
}

// Substeps are chosen for the start (inertias 2× too large: a nutation half as fast,
// 2 substeps); the estimate's nutation needs 3, so the whole record is refitted with 3.
TEST(OutputErrorFitTest, RefitsWithTheSubstepsTheEstimateNeeds) {
  const Parameters truth = Parameters::Paper();
  const SimulationResult sim = Simulate(truth, MultisineExcitation(UniformTimeGrid(2.0, 3000.0)));
  Parameters start = Scaled(truth, {1.0, 2.0, 2.0, 1.0, 1.0, 1.0, 1.0});
  ASSERT_EQ(AutomaticSubsteps(start, 1.0 / 3000.0), 2);
  ASSERT_EQ(AutomaticSubsteps(truth, 1.0 / 3000.0), 3);
  const OutputErrorFitResult r = FitOutputError(FromSimulation(sim), start, State4d::Zero());
  ASSERT_TRUE(r.status.usable()) << r.status.message;
  EXPECT_EQ(r.substeps, 3);
  EXPECT_EQ(r.horizon_stages, 2);
  EXPECT_NEAR(r.nutation_phase_per_sample_rad, NutationFrequency(truth) / 3000.0, 1e-6);
  EXPECT_NEAR(r.parameters.Jy / truth.Jy, 1.0, 1e-6);
}

// A model whose nutation turns more than kMaxResolvedNutationPhaseRad per sample is not
// resolved by the record (an aliased fit to noise): reported unusable, with the reason.
TEST(OutputErrorFitTest, UnresolvedNutationIsNotAnEstimate) {
  const Parameters truth = Parameters::Paper();
  SimulationOptions so;
  so.noise_sigma_rad = 1e-4;
  const SimulationResult sim = Simulate(truth, MultisineExcitation(UniformTimeGrid(1.0, 3000.0)), so);
  Parameters start = truth;
  // ω_n τ ≈ 37 rad per sample (RK4 with the 64 / 32 substeps of the fit stays stable).
  start.Jy = start.Jz = 4e-6;
  OutputErrorFitOptions options;
  options.max_iterations = 1;
  const OutputErrorFitResult r = FitOutputError(FromSimulation(sim), start, State4d::Zero(), options);
  EXPECT_GT(r.nutation_phase_per_sample_rad, kMaxResolvedNutationPhaseRad);
  EXPECT_FALSE(r.status.usable());
  EXPECT_EQ(r.termination, "UNRESOLVED_NUTATION");
  EXPECT_NE(r.status.message.find("cannot resolve"), std::string::npos) << r.status.message;
}

// Positivity: the start's non-positive spring constant is lifted, the fit stays ≥ 0.
TEST(OutputErrorFitTest, NonPositiveStartSpringIsLifted) {
  const Parameters truth = Parameters::Paper();
  const SimulationResult sim = Simulate(truth, MultisineExcitation(UniformTimeGrid(2.0, 3000.0)));
  Parameters start = truth;
  start.k3 = -2e-3;
  const OutputErrorFitResult r = FitOutputError(FromSimulation(sim), start, State4d::Zero());
  ASSERT_TRUE(r.status.usable()) << r.status.message;
  EXPECT_NEAR(r.parameters.k3 / truth.k3, 1.0, 1e-6);
}

// A limit above every command: hard clipping has no derivative there, so the limit's
// column vanishes — held in the others' uncertainty and listed, not a rank-deficient fit
// without standard errors.
TEST(OutputErrorFitTest, ALimitAboveEveryCommandIsHeldAndListed) {
  Parameters truth = Parameters::Paper();
  truth.tau1_limit = 0.05;   // the multisine's τ1 stays below 1e-2 N·m
  truth.tau2_limit = 0.006;  // clips τ2's peaks
  SimulationOptions so;
  so.noise_sigma_rad = 1e-6;
  so.seed = 4;
  const OutputErrorData data =
      FromSimulation(Simulate(truth, MultisineExcitation(UniformTimeGrid(3.0, 3000.0)), so));
  OutputErrorFitOptions o;
  o.extensions.Set(ModelExtension::kSaturation);
  const OutputErrorFitResult fit = FitOutputError(data, truth, State4d::Zero(), o);
  ASSERT_TRUE(fit.status.usable()) << fit.status.message;
  ASSERT_TRUE(fit.standard_errors.has_value()) << fit.covariance_message;
  EXPECT_EQ(fit.unidentified, std::vector<std::string>{"tau1_limit"});
  EXPECT_EQ(fit.standard_errors_by_name.count("tau1_limit"), 0u);
  ASSERT_EQ(fit.standard_errors_by_name.count("tau2_limit"), 1u);
  EXPECT_LT(std::abs(*fit.parameters.tau2_limit - 0.006), 4.0 * fit.standard_errors_by_name.at("tau2_limit"));
  EXPECT_LT(std::abs(fit.parameters.Jy - truth.Jy), 4.0 * (*fit.standard_errors)[1]);
}

TEST(OutputErrorFitTest, RejectsBadInput) {
  const SimulationResult sim = Simulate(Parameters::Paper(), MultisineExcitation(UniformTimeGrid(0.1, 3000.0)));
  OutputErrorData data = FromSimulation(sim);
  OutputErrorFitOptions o;
  o.substeps = -1;
  EXPECT_THROW(FitOutputError(data, Parameters::Paper(), State4d::Zero(), o), std::invalid_argument);
  Parameters bad = Parameters::Paper();
  bad.Jz = 0.0;
  EXPECT_THROW(FitOutputError(data, bad, State4d::Zero()), std::invalid_argument);
  data.psi_measured.pop_back();
  EXPECT_THROW(FitOutputError(data, Parameters::Paper(), State4d::Zero()), std::invalid_argument);
}

TEST(OutputErrorFitTest, ResidualRmsOfDivergingModelIsInfinite) {
  const SimulationResult sim = Simulate(Parameters::Paper(), MultisineExcitation(UniformTimeGrid(0.5, 3000.0)));
  Parameters fast = Parameters::Paper();
  fast.Jy = fast.Jz = 1e-9;
  EXPECT_TRUE(std::isinf(OutputErrorResidualRms(FromSimulation(sim), fast, State4d(0, 1, 0, 0), 1)));
  EXPECT_LT(OutputErrorResidualRms(FromSimulation(sim), Parameters::Paper(), State4d::Zero(), 3), 1e-12);
}

}  // namespace
}  // namespace hosmid
