#include "solvers/excitation_design.h"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "core/excitation.h"
#include "solvers/cramer_rao_bound.h"
#include "solvers/output_error_fit.h"
#include "solvers/simulator.h"

namespace hosmid {
namespace {

// Short records and a small budget so the suite stays fast: 2.5 s at 2 kHz, the search
// at 1 kHz on 8 frequencies per channel, limits the default multisine's own.
ExcitationDesignOptions ShortDesign(const Parameters& truth) {
  ExcitationDesignOptions o;
  o.duration_s = 2.5;
  o.rate_hz = 2000.0;
  o.design_rate_hz = 1000.0;
  o.frequencies = 8;
  o.max_frequency_hz = 130.0;
  o.max_evaluations = 80;
  const std::vector<double> t = UniformTimeGrid(o.duration_s, o.rate_hz);
  const TorqueProfile u = MultisineExcitation(t);
  const SimulationResult sim = Simulate(truth, u, SimulationOptions{});
  o.max_torque_nm = 0.0;
  o.max_angle_rad = 0.0;
  for (std::size_t k = 0; k < u.size(); ++k) {
    o.max_torque_nm = std::max({o.max_torque_nm, std::abs(u.tau1[k]), std::abs(u.tau2[k])});
    o.max_angle_rad =
        std::max({o.max_angle_rad, std::abs(sim.states[k][0]), std::abs(sim.states[k][2])});
  }
  return o;
}

// Peak |τ| and peak |θ|, |ψ| of `u` on the CVODE truth.
void Peaks(const Parameters& p, const TorqueProfile& u, double* torque, double* angle) {
  *torque = 0.0;
  *angle = 0.0;
  for (std::size_t k = 0; k < u.size(); ++k) {
    *torque = std::max({*torque, std::abs(u.tau1[k]), std::abs(u.tau2[k])});
  }
  const SimulationResult sim = Simulate(p, u, SimulationOptions{});
  for (const State4d& x : sim.states) *angle = std::max({*angle, std::abs(x[0]), std::abs(x[2])});
}

// One design shared by the tests below (≈ 80 criterion evaluations).
const ExcitationDesignResult& Design() {
  static const ExcitationDesignResult r = DesignExcitation(Parameters::Paper(), ShortDesign(Parameters::Paper()));
  return r;
}

// The limits hold on the simulated nonlinear response, the torques fade in and out, and
// the design beats the default multisine scaled to the same limits.
TEST(ExcitationDesignTest, HoldsTheLimitsOnTheNonlinearResponseAndBeatsTheMultisine) {
  const Parameters truth = Parameters::Paper();
  const ExcitationDesignOptions o = ShortDesign(truth);
  const ExcitationDesignResult& r = Design();
  ASSERT_NE(r.status.code, StatusCode::kFailure) << r.status.message;
  ASSERT_EQ(r.torques.size(), 5001u);
  double torque = 0.0, angle = 0.0;
  Peaks(truth, r.torques, &torque, &angle);
  EXPECT_LE(torque, o.max_torque_nm * (1.0 + 1e-12));
  EXPECT_LE(angle, o.max_angle_rad);
  EXPECT_GT(angle, 0.9 * o.max_angle_rad) << "the scale should use the angle it is allowed";
  EXPECT_EQ(r.torques.tau1.front(), 0.0);
  EXPECT_NEAR(r.torques.tau1.back(), 0.0, 1e-15);
  EXPECT_NEAR(r.torques.tau2.back(), 0.0, 1e-15);
  // The scaled default multisine at the same limits, and the reported peaks.
  double reference_torque = 0.0, reference_angle = 0.0;
  Peaks(truth, r.reference, &reference_torque, &reference_angle);
  EXPECT_LE(reference_torque, o.max_torque_nm * (1.0 + 1e-12));
  EXPECT_LE(reference_angle, o.max_angle_rad);
  EXPECT_NEAR(std::max(r.design.peak_angle_rad[0], r.design.peak_angle_rad[1]), angle, 1e-15);
  ASSERT_TRUE(r.design.regular);
  ASSERT_TRUE(r.reference_assessment.regular);
  const double gain = r.reference_assessment.worst_relative_crlb / r.design.worst_relative_crlb;
  RecordProperty("gain", fmt::format("{:.3g}", gain));
  // Measured 4.36 with this small budget (the 10 s default design reaches 6,
  // docs/excitation_design.md).
  EXPECT_GT(gain, 3.0) << "design worst " << r.design.worst_relative_crlb << ", multisine "
                       << r.reference_assessment.worst_relative_crlb;
  // The reported bound is the bound of the written torques.
  const CramerRaoBoundResult b = CramerRaoBound(truth, r.torques, State4d::Zero(), 1.0);
  for (int i = 0; i < 7; ++i) {
    EXPECT_NEAR(b.relative_standard_deviations[i] / r.design.relative_crlb[i], 1.0, 1e-9);
  }
}

// The predicted bound is the spread of the output-error fit: 12 noisy records of the
// design at σ = 1e-6 rad, fitted from the truth; RMS error / CRLB of each parameter
// within the 99.9 % range of √(χ²₁₂ / 12), [0.47, 1.70].
TEST(ExcitationDesignTest, PredictedBoundIsTheMonteCarloSpreadOfTheFit) {
  const Parameters truth = Parameters::Paper();
  const ExcitationDesignResult& r = Design();
  ASSERT_TRUE(r.design.regular);
  const double sigma = 1e-6;
  constexpr int kSeeds = 12;
  ParameterVector squared = ParameterVector::Zero();
  for (int seed = 1; seed <= kSeeds; ++seed) {
    SimulationOptions so;
    so.noise_sigma_rad = sigma;
    so.seed = static_cast<std::uint64_t>(seed);
    const SimulationResult sim = Simulate(truth, r.torques, so);
    OutputErrorData d;
    d.t = sim.recording.t;
    d.theta_measured = sim.recording.theta;
    d.psi_measured = sim.recording.psi;
    for (std::size_t k = 0; k < d.t.size(); ++k) d.torque.push_back({r.torques.tau1[k], r.torques.tau2[k]});
    OutputErrorFitOptions fo;
    fo.compute_uncertainty = false;
    const OutputErrorFitResult fit = FitOutputError(d, truth, State4d::Zero(), fo);
    ASSERT_NE(fit.status.code, StatusCode::kFailure) << fit.status.message;
    const ParameterVector error =
        (ToVector(fit.parameters) - ToVector(truth)).cwiseQuotient(ToVector(truth));
    squared += error.cwiseAbs2();
  }
  double pooled = 0.0;
  for (int i = 0; i < 7; ++i) {
    const double ratio = std::sqrt(squared[i] / kSeeds) / (sigma * r.design.relative_crlb[i]);
    RecordProperty(std::string("ratio_") + std::string(kParameterNames[i]), fmt::format("{:.3g}", ratio));
    EXPECT_GT(ratio, 0.47) << kParameterNames[i];
    EXPECT_LT(ratio, 1.70) << kParameterNames[i];
    pooled += ratio * ratio / 7.0;
  }
  EXPECT_NEAR(std::sqrt(pooled), 1.0, 0.3);
}

// A design made for a wrong prior (Jy, Jz 10 % high, robust over ±10 %) still beats the
// scaled default multisine by far when both are evaluated at the truth, keeps most of the
// right-prior design's gain, and keeps the limits on the truth's response within 5 %.
TEST(ExcitationDesignTest, DesignForAWrongPriorStillBeatsTheMultisineAtTheTruth) {
  const Parameters truth = Parameters::Paper();
  Parameters prior = truth;
  prior.Jy *= 1.1;
  prior.Jz *= 1.1;
  ExcitationDesignOptions o = ShortDesign(truth);
  o.prior_spread = 0.1;
  o.robust_vectors = 1;
  o.max_evaluations = 80;
  const ExcitationDesignResult r = DesignExcitation(prior, o);
  ASSERT_NE(r.status.code, StatusCode::kFailure) << r.status.message;
  const ExcitationAssessment at_truth = AssessExcitation(truth, r.torques);
  const TorqueProfile reference =
      ScaledDefaultMultisine(truth, r.torques.t, o.max_torque_nm, o.max_angle_rad);
  const ExcitationAssessment reference_at_truth = AssessExcitation(truth, reference);
  ASSERT_TRUE(at_truth.regular);
  const double gain = reference_at_truth.worst_relative_crlb / at_truth.worst_relative_crlb;
  const double loss = at_truth.worst_relative_crlb / Design().design.worst_relative_crlb;
  RecordProperty("gain_at_truth", fmt::format("{:.3g}", gain));
  RecordProperty("loss_against_the_right_prior", fmt::format("{:.3g}", loss));
  std::cout << fmt::format("wrong prior at the truth: worst {:.4g}, right prior {:.4g}, multisine {:.4g}\n",
                           at_truth.worst_relative_crlb, Design().design.worst_relative_crlb,
                           reference_at_truth.worst_relative_crlb);
  // Measured: gain 3.05 at the truth, loss 1.43 against the right-prior design.
  EXPECT_GT(gain, 2.5);
  EXPECT_LT(loss, 1.6);
  EXPECT_LE(std::max(at_truth.peak_angle_rad[0], at_truth.peak_angle_rad[1]),
            1.05 * o.max_angle_rad);
  EXPECT_LE(std::max(at_truth.peak_torque_nm[0], at_truth.peak_torque_nm[1]),
            o.max_torque_nm * (1.0 + 1e-12));
}

TEST(ExcitationDesignTest, RejectsBadOptions) {
  std::string why;
  ExcitationDesignOptions o;
  EXPECT_TRUE(o.IsValid(&why)) << why;
  o.max_torque_nm = -1.0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("max torque"), std::string::npos) << why;
  o = {};
  o.max_angle_rad = 0.0;
  EXPECT_FALSE(o.IsValid(&why));
  o = {};
  o.duration_s = 0.8;  // < 2 × 0.5 s of fades
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("fade"), std::string::npos) << why;
  o = {};
  o.max_frequency_hz = 400.0;  // > design rate / 4
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THROW(DesignExcitation(Parameters::Paper(), o), std::invalid_argument);
  EXPECT_THROW(ParseDesignCriterion("e-optimal"), std::invalid_argument);
  EXPECT_EQ(ParseDesignCriterion("d-optimal"), DesignCriterion::kDOptimal);
}

}  // namespace
}  // namespace hosmid
