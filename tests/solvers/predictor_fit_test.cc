// The prediction-error fit (core/predictor.h, solvers/output_error_fit.h NoiseModel::kProcess;
// docs/output_error.md, "The noise model"): the predictor with K = 0 is the simulation,
// its sensitivities (K's columns included) are the finite differences of its outputs, and
// on a record with an unmeasured torque disturbance it recovers the parameters far better
// than output error, with standard errors that cover its errors.

#include <cmath>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "core/excitation.h"
#include "core/noise.h"
#include "core/parameters.h"
#include "solvers/output_error_fit.h"
#include "solvers/output_sensitivities.h"
#include "solvers/simulator.h"

namespace hosmid {
namespace {

// The paper's gyroscope under the default multisine, `seconds` at `rate_hz`, noise σ, the
// applied torques disturbed by white noise of `disturbance` × each command's RMS.
OutputErrorData Disturbed(double seconds, double rate_hz, double sigma, double disturbance, unsigned seed) {
  const Parameters p = Parameters::Paper();
  const TorqueProfile u = MultisineExcitation(UniformTimeGrid(seconds, rate_hz));
  const TorqueProfile applied = WithWhiteTorqueDisturbance(u, disturbance, seed + 2);
  SimulationOptions options;
  options.noise_sigma_rad = sigma;
  options.seed = seed;
  Recording r = Simulate(p, applied, options).recording;
  r.tau1 = u.tau1;
  r.tau2 = u.tau2;
  return OutputErrorDataOf(r);
}

std::vector<double> Interleaved(const OutputErrorData& d) {
  std::vector<double> y;
  for (std::size_t k = 0; k < d.size(); ++k) y.insert(y.end(), {d.theta_measured[k], d.psi_measured[k]});
  return y;
}

TEST(PredictorTest, ZeroGainIsTheSimulationAndItsSensitivitiesAreTheFiniteDifferences) {
  const OutputErrorData d = Disturbed(0.5, 3000.0, 1e-6, 0.02, 3);
  const Parameters p = Parameters::Paper();
  const ModelParameters<double> model = ToModel(p);
  const std::vector<double> measured = Interleaved(d);
  std::vector<Eigen::Vector2d> u = d.torque;
  PredictorInput zero;
  zero.measured = measured.data();
  const OutputTrajectory sim = ComputeOutputTrajectory(model, State4d::Zero(), d.t, u, 3, SensitivityLayout{}, false);
  const OutputTrajectory pred =
      ComputeOutputTrajectory(model, State4d::Zero(), d.t, u, 3, SensitivityLayout{}, false, &zero);
  EXPECT_EQ((sim.outputs - pred.outputs).cwiseAbs().maxCoeff(), 0.0);

  // A gain that corrects: the sensitivities to q1, q2 (through the Riccati solution)
  // are the central differences of the predictions.
  PredictorInput gain = zero;
  gain.sample_time_s = d.t[1] - d.t[0];
  gain.disturbance = 1e-2 * DefaultDisturbanceStart(model, gain.sample_time_s);
  SensitivityLayout layout;
  layout.with_disturbance = true;
  const OutputTrajectory jet = ComputeOutputTrajectory(model, State4d::Zero(), d.t, u, 3, layout, true, &gain);
  ASSERT_TRUE(jet.finite);
  ASSERT_EQ(jet.jacobian.cols(), layout.size());
  auto outputs = [&](const PredictorInput& in, const ModelParameters<double>& m) {
    return ComputeOutputTrajectory(m, State4d::Zero(), d.t, u, 3, SensitivityLayout{}, false, &in).outputs;
  };
  EXPECT_GT((outputs(gain, model) - sim.outputs).cwiseAbs().maxCoeff(), 1e-8);
  for (int i = 0; i < kDisturbanceSize; ++i) {
    const double step = 1e-5 * gain.disturbance[i];
    PredictorInput plus = gain, minus = gain;
    plus.disturbance[i] += step;
    minus.disturbance[i] -= step;
    const Eigen::VectorXd fd = (outputs(plus, model) - outputs(minus, model)) / (2.0 * step);
    const Eigen::VectorXd column = jet.jacobian.col(layout.predictor_offset() + i);
    EXPECT_LE((fd - column).cwiseAbs().maxCoeff(), 1e-5 * column.cwiseAbs().maxCoeff()) << kDisturbanceNames[i];
  }
  ModelParameters<double> plus = model, minus = model;
  const double step = 1e-7 * model.Jz;
  plus.Jz += step;
  minus.Jz -= step;
  const Eigen::VectorXd fd = (outputs(gain, plus) - outputs(gain, minus)) / (2.0 * step);
  EXPECT_LE((fd - jet.jacobian.col(2)).cwiseAbs().maxCoeff(), 1e-5 * jet.jacobian.col(2).cwiseAbs().maxCoeff());
}

// The fits of d from the truth with each noise model: {output, process}.
std::pair<OutputErrorFitResult, OutputErrorFitResult> BothNoiseModels(const OutputErrorData& d, const Parameters& truth) {
  OutputErrorFitOptions options;
  OutputErrorFitResult output = FitOutputError(d, truth, State4d::Zero(), options);
  options.noise_model = NoiseModel::kProcess;
  return {std::move(output), FitOutputError(d, truth, State4d::Zero(), options)};
}

double RelativeError(double estimate, double truth) { return std::abs(estimate - truth) / std::abs(truth); }

// The intensity the record was made with: (fraction × command RMS / σ)², per channel.
Eigen::Vector2d TrueDisturbance(const OutputErrorData& d, double fraction, double sigma) {
  Eigen::Vector2d squares = Eigen::Vector2d::Zero();
  for (const Eigen::Vector2d& u : d.torque) squares += u.cwiseProduct(u);
  return (fraction * fraction / (sigma * sigma)) * squares / static_cast<double>(d.size());
}

TEST(PredictorFitTest, ADisturbedRecordIsFittedByItsPredictorNotItsSimulation) {
  const OutputErrorData d = Disturbed(10.0, 3000.0, 1e-6, 0.02, 7);
  const Parameters truth = Parameters::Paper();
  const auto [output, process] = BothNoiseModels(d, truth);
  ASSERT_TRUE(output.status.succeeded()) << output.status.message;
  ASSERT_TRUE(process.status.succeeded()) << process.status.message;
  EXPECT_EQ(process.noise_model, NoiseModel::kProcess);
  ASSERT_TRUE(process.disturbance.has_value());
  ASSERT_TRUE(process.standard_errors.has_value()) << process.covariance_message;
  // The innovations are the angle noise (1e-6 rad); the simulation's residual is 3× it.
  EXPECT_LT(process.noise_sigma_rad, 1.1e-6);
  EXPECT_GT(output.noise_sigma_rad, 2.0 * process.noise_sigma_rad);
  // The disturbance the record was made with, within 15 %.
  const Eigen::Vector2d q = TrueDisturbance(d, 0.02, 1e-6);
  for (int i = 0; i < 2; ++i) EXPECT_NEAR((*process.disturbance)[i], q[i], 0.15 * q[i]);
  const ParameterVector t = ToVector(truth), e = ToVector(process.parameters), o = ToVector(output.parameters);
  for (int i = 0; i < 7; ++i) {
    EXPECT_LE(std::abs(e[i] - t[i]), 4.0 * (*process.standard_errors)[i]) << kParameterNames[i];
  }
  // Output error's inertias are 3e-2 and 5e-2 off (its residuals are the integrated
  // disturbance, not noise); the predictor's within 1e-2.
  for (int i : {1, 2}) {
    EXPECT_LT(RelativeError(e[i], t[i]), 1e-2) << kParameterNames[i];
    EXPECT_GT(RelativeError(o[i], t[i]), 2.0 * RelativeError(e[i], t[i])) << kParameterNames[i];
  }
}

TEST(PredictorFitTest, OnAWhiteNoiseRecordThePredictorIsTheSimulation) {
  const OutputErrorData d = Disturbed(4.0, 3000.0, 1e-6, 0.0, 11);
  const Parameters truth = Parameters::Paper();
  const auto [output, process] = BothNoiseModels(d, truth);
  ASSERT_TRUE(output.status.usable() && process.status.usable()) << process.status.message;
  ASSERT_TRUE(output.crlb_standard_deviations && process.standard_errors) << process.covariance_message;
  // No disturbance: q far below the start's, the estimates within 0.1 CRLB of output error's.
  const Eigen::Vector2d start = DefaultDisturbanceStart(ToModel(truth), d.t[1] - d.t[0]);
  for (int i = 0; i < 2; ++i) EXPECT_LT((*process.disturbance)[i], 1e-3 * start[i]);
  const ParameterVector e = ToVector(process.parameters), o = ToVector(output.parameters);
  for (int i = 0; i < 7; ++i) {
    EXPECT_LE(std::abs(e[i] - o[i]), 0.1 * (*output.crlb_standard_deviations)[i]) << kParameterNames[i];
  }
}

}  // namespace
}  // namespace hosmid
