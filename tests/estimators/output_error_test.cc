#include "estimators/output_error.h"
#include "estimators/output_error_details.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "core/differentiate_recording.h"
#include "core/differentiated_dataset.h"
#include "estimators/estimator_options.h"
#include "estimators/registry.h"
#include "core/excitation.h"
#include "solvers/cramer_rao_bound.h"
#include "solvers/simulator.h"

namespace hosmid {
namespace {

// The output-error details of a Summary (every output-error Summary has them).
const OutputErrorDetails& Details(const Summary& s) {
  const OutputErrorDetails* d = s.Details<OutputErrorDetails>();
  if (d == nullptr) {
    ADD_FAILURE() << "no output-error details";
    static const OutputErrorDetails kNone;
    return kNone;
  }
  return *d;
}

struct Problem {
  Parameters truth = Parameters::Paper();
  TorqueProfile excitation;
  State4d x0 = State4d::Zero();
  DifferentiatedDataset data;
};

// Simulated multisine record (docs/conventions.md §4) of `duration_s` at 3 kHz; the dataset's
// derivatives are the true states (output-error uses only x̂(t_0) of them).
Problem MakeProblem(double duration_s, double noise_sigma_rad, std::uint64_t seed,
                    const State4d& x0 = State4d::Zero()) {
  Problem p;
  p.x0 = x0;
  p.excitation = MultisineExcitation(UniformTimeGrid(duration_s, 3000.0));
  SimulationOptions so;
  so.noise_sigma_rad = noise_sigma_rad;
  so.seed = seed;
  so.initial_state = x0;
  const SimulationResult sim = Simulate(p.truth, p.excitation, so);
  p.data = DatasetFromStates(sim.recording, sim.states, sim.accelerations);
  return p;
}

Estimate Perturbed(const Parameters& truth, double fraction) {
  ParameterVector v = ToVector(truth);
  for (int i = 0; i < 7; ++i) v[i] *= 1.0 + (i % 2 == 0 ? fraction : -fraction);
  Estimate e;
  e.parameters = FromVector(v);
  return e;
}

double WorstRelativeError(const Parameters& estimate, const Parameters& truth) {
  const ParameterVector e = ToVector(estimate);
  const ParameterVector t = ToVector(truth);
  return ((e - t).array() / t.array()).abs().maxCoeff();
}

// Noiseless, 10 s multisine, start ±20% off: the fit reaches the truth to ≤ 1e-6
// (target; measured ≈ 4e-11).
TEST(OutputErrorEstimatorTest, NoiselessFromPerturbedStartRecoversTruth) {
  const Problem p = MakeProblem(10.0, 0.0, 1);
  const Estimate start = Perturbed(p.truth, 0.2);
  const Summary s = OutputErrorEstimator().Estimate(p.data, &start);
  ASSERT_TRUE(s.IsUsable()) << s.BriefReport();
  EXPECT_EQ(s.status, StatusCode::kSuccess) << s.message;
  EXPECT_LE(WorstRelativeError(s.estimate.parameters, p.truth), 1e-6) << s.BriefReport();
  EXPECT_EQ(Details(s).used_global_search, false);
  EXPECT_LT(s.residual_rms_rad, 1e-10);
  EXPECT_GT(s.iterations, 0);
  ASSERT_TRUE(s.estimate.initial_state.has_value());
  EXPECT_LT(s.estimate.initial_state->cwiseAbs().maxCoeff(), 1e-9);
  ASSERT_EQ(s.stages.size(), 2u);
  EXPECT_EQ(s.stages.front().first, "start");
  EXPECT_EQ(s.stages.back().first, "output-error");
  EXPECT_GT(Details(s).cost_initial, 1e6 * Details(s).cost_final);
}

// The paper's Table 2 (1e-6 rad noise), 10 s: every parameter within 3 Cramér–Rao
// standard deviations of the truth, and the reported standard errors within 1.5× of
// the bound at the true parameters.
TEST(OutputErrorEstimatorTest, PaperNoiseIsEfficient) {
  const double sigma = 1e-6;
  const Problem p = MakeProblem(10.0, sigma, 7);
  const Estimate start = Perturbed(p.truth, 0.2);
  const Summary s = OutputErrorEstimator().Estimate(p.data, &start);
  ASSERT_EQ(s.status, StatusCode::kSuccess) << s.BriefReport();
  const CramerRaoBoundResult bound = CramerRaoBound(p.truth, p.excitation, p.x0, sigma);
  ASSERT_TRUE(bound.regular);
  ASSERT_TRUE(s.estimate.standard_errors.has_value());
  ASSERT_TRUE(s.estimate.crlb_standard_deviations.has_value());
  const ParameterVector estimate = ToVector(s.estimate.parameters);
  const ParameterVector truth = ToVector(p.truth);
  for (int i = 0; i < 7; ++i) {
    const double crlb = bound.standard_deviations[i];
    const double se = (*s.estimate.standard_errors)[i];
    EXPECT_LE(std::abs(estimate[i] - truth[i]), 3.0 * crlb)
        << kParameterNames[i] << ": estimate " << estimate[i] << " truth " << truth[i]
        << " CRLB σ " << crlb;
    EXPECT_LE(se, 1.5 * crlb) << kParameterNames[i];
    EXPECT_GE(se, crlb / 1.5) << kParameterNames[i];
    // The bound at the estimate with σ̂ agrees with the one at the truth.
    EXPECT_NEAR((*s.estimate.crlb_standard_deviations)[i] / crlb, 1.0, 0.1) << kParameterNames[i];
  }
  EXPECT_NEAR(s.noise_sigma_rad / sigma, 1.0, 0.02);
  EXPECT_NEAR(s.residual_rms_rad / sigma, 1.0, 0.02);
}

// Monte Carlo over 10 noise seeds (1e-6 rad) on a 2 s record: the spread of the
// estimates agrees with the reported standard errors. (At 1e-5 rad on this short record
// the Jy, Jz spreads exceed the linearized standard errors by ~20%: the fit is no
// longer in its linear regime; 40 seeds at 1e-6 rad give spread/SE 0.92–1.16.) Pooled over the 7 parameters and 10 seeds the
// normalized errors (p̂ − p)/SE have RMS ≈ 1 (95% range of a χ² with 70 degrees of
// freedom: 0.83–1.16; the band below allows for the correlation between parameters);
// per parameter the sample standard deviation over the mean SE lies in the χ²₉ range.
TEST(OutputErrorEstimatorTest, StandardErrorsMatchMonteCarloSpread) {
  constexpr int kSeeds = 10;
  const double sigma = 1e-6;
  std::vector<ParameterVector> estimates;
  std::vector<ParameterVector> standard_errors;
  Parameters truth;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    const Problem p = MakeProblem(2.0, sigma, static_cast<std::uint64_t>(100 + seed));
    truth = p.truth;
    const Estimate start = Perturbed(p.truth, 0.05);
    const Summary s = OutputErrorEstimator().Estimate(p.data, &start);
    ASSERT_EQ(s.status, StatusCode::kSuccess) << s.BriefReport();
    ASSERT_TRUE(s.estimate.standard_errors.has_value());
    estimates.push_back(ToVector(s.estimate.parameters));
    standard_errors.push_back(*s.estimate.standard_errors);
  }
  const ParameterVector t = ToVector(truth);
  double pooled = 0.0;
  for (int i = 0; i < 7; ++i) {
    double mean = 0.0, mean_se = 0.0;
    for (int r = 0; r < kSeeds; ++r) {
      mean += estimates[r][i] / kSeeds;
      mean_se += standard_errors[r][i] / kSeeds;
      const double z = (estimates[r][i] - t[i]) / standard_errors[r][i];
      pooled += z * z;
    }
    double variance = 0.0;
    for (int r = 0; r < kSeeds; ++r) variance += std::pow(estimates[r][i] - mean, 2) / (kSeeds - 1);
    const double ratio = std::sqrt(variance) / mean_se;
    std::printf("%s: spread/SE = %.2f, bias/SE = %.2f\n", std::string(kParameterNames[i]).c_str(),
                ratio, (mean - t[i]) / mean_se);
    EXPECT_GT(ratio, 0.45) << kParameterNames[i];
    EXPECT_LT(ratio, 1.6) << kParameterNames[i];
    // No bias beyond what 10 draws allow (|mean − truth| ≤ 3 SE/√10 ≈ 0.95 SE).
    EXPECT_LT(std::abs(mean - t[i]), 0.95 * mean_se) << kParameterNames[i];
  }
  const double rms = std::sqrt(pooled / (7 * kSeeds));
  std::printf("pooled RMS of (estimate - truth)/SE = %.3f\n", rms);
  EXPECT_GT(rms, 0.7);
  EXPECT_LT(rms, 1.35);
}

// No start at all, 2 s record: the NLopt global search on log-parameters, then the
// Ceres polish, recovers the parameters (noiseless: to ≤ 1e-6).
TEST(OutputErrorEstimatorTest, GlobalSearchRecoversFromNoStart) {
  const Problem p = MakeProblem(2.0, 0.0, 1);
  const Summary s = OutputErrorEstimator().Estimate(p.data, nullptr);
  ASSERT_TRUE(s.IsUsable()) << s.BriefReport();
  EXPECT_EQ(Details(s).used_global_search, true);
  EXPECT_GT(Details(s).global_search_evaluations.value_or(0.0), 0.0);
  EXPECT_LE(WorstRelativeError(s.estimate.parameters, p.truth), 1e-6) << s.BriefReport();
  ASSERT_GE(s.stages.size(), 2u);
  EXPECT_EQ(s.stages[s.stages.size() - 2].first, "global-search");
  EXPECT_NE(s.message.find("no start"), std::string::npos) << s.message;
}

// Unusable starts trigger the global search: non-finite parameters, and a start whose
// simulated response is worse than no motion at all (h 100× too small).
TEST(OutputErrorEstimatorTest, UnusableStartsFallBackToGlobalSearch) {
  const Problem p = MakeProblem(1.0, 1e-7, 2);
  Estimate nan_start = Perturbed(p.truth, 0.1);
  nan_start.parameters.Jy = std::numeric_limits<double>::quiet_NaN();
  Estimate absurd = Perturbed(p.truth, 0.0);
  absurd.parameters.h *= 1e-2;
  OutputErrorEstimator::Options o;
  o.global_search_duration_s = 0.3;  // keeps the test quick; the polish grows the horizon
  for (const Estimate* start : {&nan_start, &absurd}) {
    const Summary s = OutputErrorEstimator(o).Estimate(p.data, start);
    ASSERT_TRUE(s.IsUsable()) << s.BriefReport();
    EXPECT_EQ(Details(s).used_global_search, true) << s.BriefReport();
    EXPECT_LE(WorstRelativeError(s.estimate.parameters, p.truth), 1e-2) << s.BriefReport();
  }
}

TEST(OutputErrorEstimatorTest, ForcedGlobalSearchIsReported) {
  const Problem p = MakeProblem(1.0, 0.0, 1);
  OutputErrorEstimator::Options o;
  o.force_global_search = true;
  o.global_search_duration_s = 0.3;
  const Estimate start = Perturbed(p.truth, 0.01);
  const Summary s = OutputErrorEstimator(o).Estimate(p.data, &start);
  ASSERT_TRUE(s.IsUsable()) << s.BriefReport();
  EXPECT_EQ(Details(s).used_global_search, true);
  EXPECT_NE(s.message.find("forced"), std::string::npos) << s.message;
}

// A record that starts in motion (the nutation is strongly excited): x(t_0) is fitted.
TEST(OutputErrorEstimatorTest, RecordStartingInMotion) {
  const State4d x0(0.01, 0.05, -0.02, -0.05);
  const Problem p = MakeProblem(3.0, 0.0, 1, x0);
  Estimate start = Perturbed(p.truth, 0.05);
  start.initial_state = State4d(x0[0], 0.0, x0[2], 0.0);  // rates unknown
  const Summary s = OutputErrorEstimator().Estimate(p.data, &start);
  ASSERT_TRUE(s.IsUsable()) << s.BriefReport();
  EXPECT_LE(WorstRelativeError(s.estimate.parameters, p.truth), 1e-6) << s.BriefReport();
  const State4d error = *s.estimate.initial_state - x0;
  EXPECT_LT(std::max(std::abs(error[0]), std::abs(error[2])), 1e-9) << error.transpose();
  EXPECT_LT(std::max(std::abs(error[1]), std::abs(error[3])), 1e-6) << error.transpose();
}

// D fitted on the large-deflection manoeuvre (pitch +20°, yaw −20°), where the
// large-angle terms carry it.
TEST(OutputErrorEstimatorTest, EstimatesInertiaDifferenceAtLargeDeflection) {
  Parameters truth = Parameters::Paper();
  truth.D = 5.5e-4;
  const TorqueProfile u = LargeDeflectionExcitation(UniformTimeGrid(3.0, 3000.0), truth);
  const SimulationResult sim = Simulate(truth, u);
  const DifferentiatedDataset data = DatasetFromStates(sim.recording, sim.states, sim.accelerations);
  OutputErrorEstimator::Options o;
  o.fit.estimate_inertia_difference = true;
  Estimate start = Perturbed(truth, 0.05);
  start.parameters.D = 7e-4;
  const Summary s = OutputErrorEstimator(o).Estimate(data, &start);
  ASSERT_TRUE(s.IsUsable()) << s.BriefReport();
  ASSERT_TRUE(s.estimate.parameters.D.has_value());
  EXPECT_NEAR(*s.estimate.parameters.D / 5.5e-4, 1.0, 1e-6);
  EXPECT_LE(WorstRelativeError(s.estimate.parameters, truth), 1e-6) << s.BriefReport();
}

// No excitation: a failure status, never garbage numbers or an exception.
TEST(OutputErrorEstimatorTest, UnexcitedDataIsAStatusNotAnException) {
  Problem p = MakeProblem(1.0, 1e-6, 4);
  for (Eigen::Vector2d& u : p.data.torque) u.setZero();
  const Estimate start = Perturbed(p.truth, 0.1);
  const Summary s = OutputErrorEstimator().Estimate(p.data, &start);
  EXPECT_EQ(s.status, StatusCode::kInsufficientExcitation) << s.BriefReport();
  EXPECT_FALSE(s.IsUsable());

  // Torque on the record but a constant (noiseless, motionless) response.
  Problem q = MakeProblem(1.0, 0.0, 4);
  std::fill(q.data.theta_measured.begin(), q.data.theta_measured.end(), 0.0);
  std::fill(q.data.psi_measured.begin(), q.data.psi_measured.end(), 0.0);
  const Summary r = OutputErrorEstimator().Estimate(q.data, &start);
  EXPECT_EQ(r.status, StatusCode::kInsufficientExcitation) << r.BriefReport();
  EXPECT_FALSE(r.IsUsable());
}

// A very weak, single-sine torque on one channel over a short record under heavy noise:
// some parameters are not determined, which is reported, not returned as numbers.
TEST(OutputErrorEstimatorTest, WeaklyExcitedDataIsReported) {
  const std::vector<double> t = UniformTimeGrid(0.3, 3000.0);
  TorqueProfile u;
  u.t = t;
  for (double ti : t) {
    u.tau1.push_back(1e-6 * std::sin(2.0 * M_PI * 0.5 * ti));
    u.tau2.push_back(0.0);
  }
  SimulationOptions so;
  so.noise_sigma_rad = 1e-5;
  const SimulationResult sim = Simulate(Parameters::Paper(), u, so);
  const DifferentiatedDataset data = DatasetFromStates(sim.recording, sim.states, sim.accelerations);
  const Estimate start = Perturbed(Parameters::Paper(), 0.1);
  const Summary s = OutputErrorEstimator().Estimate(data, &start);
  EXPECT_FALSE(s.IsUsable()) << s.BriefReport();
  EXPECT_NE(s.status, StatusCode::kSuccess);
}

TEST(OutputErrorEstimatorTest, NonFiniteDataIsInvalid) {
  Problem p = MakeProblem(0.5, 0.0, 1);
  p.data.theta_measured[100] = std::numeric_limits<double>::quiet_NaN();
  const Estimate start = Perturbed(p.truth, 0.1);
  const Summary s = OutputErrorEstimator().Estimate(p.data, &start);
  EXPECT_EQ(s.status, StatusCode::kInvalidData);
}

// The registry's pipeline: no start given, so `separated` runs first on the same
// dataset; its stages come first in the Summary; the result is CRLB-efficient.
TEST(OutputErrorEstimatorTest, RegistryPipelineStartsFromSeparated) {
  const double sigma = 1e-6;
  Problem p = MakeProblem(10.0, sigma, 11);
  p.data.valid_begin = FirstIndexAfter(p.data.t, 2.5);  // docs/conventions.md §4: skip 2.5 s in regressions
  const std::unique_ptr<Estimator> estimator = MakeEstimator("output-error");
  const Summary s = estimator->Estimate(p.data);
  ASSERT_EQ(s.status, StatusCode::kSuccess) << s.BriefReport();
  EXPECT_EQ(Details(s).used_global_search, false) << s.message;
  ASSERT_GE(s.stages.size(), 2u);
  EXPECT_EQ(s.stages[s.stages.size() - 2].first, "separated");
  EXPECT_EQ(s.stages.back().first, "output-error");
  const CramerRaoBoundResult bound = CramerRaoBound(p.truth, p.excitation, p.x0, sigma);
  const ParameterVector e = ToVector(s.estimate.parameters);
  const ParameterVector t = ToVector(p.truth);
  for (int i = 0; i < 7; ++i) {
    EXPECT_LE(std::abs(e[i] - t[i]), 3.0 * bound.standard_deviations[i]) << kParameterNames[i];
  }
}

// The whole default pipeline on a recording: the default HOSM differentiator, then
// the registry's output-error (separated start). 1e-6 rad noise, 10 s at 3 kHz, also
// for a record that starts in motion: every parameter within 3 CRLB σ, standard errors
// within 1.5× the bound. In motion, separated's Jy, Jz come out 4–6× too small (the
// differentiator's start transient), the direct fit does not converge in its budget,
// and the inertia restarts find the basin.
TEST(OutputErrorEstimatorTest, DefaultPipelineFromARecording) {
  const double sigma = 1e-6;
  const Parameters truth = Parameters::Paper();
  const TorqueProfile u = MultisineExcitation(UniformTimeGrid(10.0, 3000.0));
  for (const State4d& x0 : {State4d(State4d::Zero()), State4d(0.005, 0.01, -0.004, -0.01)}) {
    SimulationOptions so;
    so.noise_sigma_rad = sigma;
    so.seed = 21;
    so.initial_state = x0;
    const SimulationResult sim = Simulate(truth, u, so);
    DifferentiatorOptions d;
    d.skip_s = 2.5;
    const DifferentiatedDataset data = DifferentiateRecording(sim.recording, d);
    const Summary s = MakeEstimator("output-error")->Estimate(data);
    ASSERT_EQ(s.status, StatusCode::kSuccess) << s.BriefReport();
    EXPECT_EQ(Details(s).used_global_search, false) << s.message;
    const CramerRaoBoundResult bound = CramerRaoBound(truth, u, x0, sigma);
    ASSERT_TRUE(s.estimate.standard_errors.has_value());
    const ParameterVector e = ToVector(s.estimate.parameters);
    const ParameterVector t = ToVector(truth);
    for (int i = 0; i < 7; ++i) {
      EXPECT_LE(std::abs(e[i] - t[i]), 3.0 * bound.standard_deviations[i])
          << kParameterNames[i] << " x0 " << x0.transpose();
      EXPECT_LE((*s.estimate.standard_errors)[i], 1.5 * bound.standard_deviations[i]);
      EXPECT_GE((*s.estimate.standard_errors)[i], bound.standard_deviations[i] / 1.5);
    }
  }
}

TEST(OutputErrorEstimatorTest, NoStartEstimatorGoesToGlobalSearch) {
  const Problem p = MakeProblem(1.0, 0.0, 1);
  EstimatorOptions options;
  options.output_error.start_estimator = "";
  options.output_error.global_search_duration_s = 0.3;
  const Summary s = MakeEstimator("output-error", options)->Estimate(p.data);
  ASSERT_TRUE(s.IsUsable()) << s.BriefReport();
  EXPECT_EQ(Details(s).used_global_search, true);
  options.output_error.start_estimator = "output-error";
  EXPECT_THROW(MakeEstimator("output-error", options), std::invalid_argument);
  options.output_error.start_estimator = "no-such-estimator";
  EXPECT_THROW(MakeEstimator("output-error", options), std::invalid_argument);
}

// A causal differentiator's x̂(t_0) is its initial guess: wild rates there must not
// make a good start look absurd.
TEST(OutputErrorEstimatorTest, WildFirstSampleRatesAreIgnored) {
  Problem p = MakeProblem(2.0, 1e-6, 5);
  p.data.x[0][1] = 3.0;
  p.data.x[0][3] = -3.0;
  const Estimate start = Perturbed(p.truth, 0.05);
  const Summary s = OutputErrorEstimator().Estimate(p.data, &start);
  ASSERT_EQ(s.status, StatusCode::kSuccess) << s.BriefReport();
  EXPECT_EQ(Details(s).used_global_search, false);
}

TEST(OutputErrorEstimatorTest, OptionsAreValidated) {
  std::string why;
  EXPECT_TRUE(OutputErrorEstimator::Options{}.IsValid(&why)) << why;
  OutputErrorEstimator::Options o;
  o.fit.substeps = -1;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("substeps"), std::string::npos) << why;
  EXPECT_THROW(OutputErrorEstimator{o}, std::invalid_argument);
  o = {};
  o.global_lower.h = 20.0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("h"), std::string::npos) << why;
  o = {};
  o.max_start_residual_ratio = 0.0;
  EXPECT_FALSE(o.IsValid(&why));
  o = {};
  o.max_residual_to_noise_ratio = 1.0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("max_residual_to_noise_ratio"), std::string::npos) << why;
  EXPECT_EQ(OutputErrorEstimator().name(), "output-error");
}

// The options nest the fit's and the global search's own structs, in JSON as in C++;
// IsValid names a bad nested field by its path.
TEST(OutputErrorEstimatorTest, OptionsNestTheSolversOptions) {
  const EstimatorOptions o = EstimatorOptionsFromJson(R"({"output_error": {
      "fit": {"substeps": 3, "max_iterations": 40, "estimate_D": true},
      "global": {"starts": 4, "seed": 9}, "inertia_restarts": false}})");
  EXPECT_EQ(o.output_error.fit.substeps, 3);
  EXPECT_EQ(o.output_error.fit.max_iterations, 40);
  EXPECT_TRUE(o.output_error.fit.estimate_inertia_difference);
  EXPECT_EQ(o.output_error.global.starts, 4);
  EXPECT_EQ(o.output_error.global.seed, 9);
  EXPECT_FALSE(o.output_error.inertia_restarts);
  // The log-RMS objective's score for a diverging model, unless set.
  EXPECT_EQ(o.output_error.global.non_finite_value, OutputErrorEstimator::kDivergedLogResidual);
  EXPECT_THROW(EstimatorOptionsFromJson(R"({"output_error": {"substeps": 3}})"), std::invalid_argument);
  OutputErrorEstimator::Options bad;
  bad.global.starts = 0;
  std::string why;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_NE(why.find("global.starts"), std::string::npos) << why;
}

// The residual of a fit that reached the maximum-likelihood basin is the noise of the
// angles (ratio ≈ 1, diagnostic); data the model cannot follow — here a 150 Hz, 1e-5 rad
// vibration on θ that no parameter produces — leave a residual well above it, and that
// is a status (kNotConverged, message saying why), never a "success".
TEST(OutputErrorEstimatorTest, ResidualAboveTheNoiseIsNotASuccess) {
  Problem p = MakeProblem(2.0, 1e-6, 11);
  const Estimate start = Perturbed(p.truth, 0.05);
  const Summary clean = OutputErrorEstimator().Estimate(p.data, &start);
  ASSERT_EQ(clean.status, StatusCode::kSuccess) << clean.BriefReport();
  EXPECT_NEAR(*Details(clean).residual_to_noise_ratio, 1.0, 0.05);
  EXPECT_NEAR(*Details(clean).angle_noise_sigma_rad, 1e-6, 0.1e-6);
  for (std::size_t k = 0; k < p.data.size(); ++k) {
    p.data.theta_measured[k] += 1e-5 * std::sin(2.0 * M_PI * 150.0 * p.data.t[k]);
  }
  const Summary vibrating = OutputErrorEstimator().Estimate(p.data, &start);
  EXPECT_EQ(vibrating.status, StatusCode::kNotConverged) << vibrating.BriefReport();
  EXPECT_GT(*Details(vibrating).residual_to_noise_ratio, 1.5);
  EXPECT_NE(vibrating.message.find("does not fit"), std::string::npos) << vibrating.message;
  // A given structure says what its residuals point to: a vibration uncorrelated with the
  // torques leaves residuals that are not white.
  OutputErrorEstimator::Options given;
  given.model = "nominal";
  const Summary nominal = OutputErrorEstimator(given).Estimate(p.data, &start);
  EXPECT_EQ(nominal.status, StatusCode::kNotConverged) << nominal.BriefReport();
  EXPECT_NE(nominal.message.find("the residuals point to the residuals are not white"), std::string::npos)
      << nominal.message;
}

}  // namespace
}  // namespace hosmid
