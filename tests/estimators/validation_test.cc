// Validation of an identified model on a record (estimators/validation.h,
// docs/validation.md): the residual tests' false-alarm rate on white noise, the verdict
// on records of the true model, the failures it must catch (a wrong k, lagged torques,
// friction and lag a nominal model lacks), held-out validation of an identified model,
// and the JSON document. Records are short (2–4 s) to keep the suite fast.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/excitation.h"
#include "core/parameters.h"
#include "core/recording.h"
#include "core/residual_tests.h"
#include "estimators/identify.h"
#include "estimators/validation.h"
#include "solvers/simulator.h"
#include "tests/support/extended_gyroscope.h"

namespace hosmid {
namespace {

constexpr double kTwoPi = 6.283185307179586;

// The docs/conventions.md §4 multisine's frequencies and amplitudes with the phases drawn
// from `seed` (uniform in [0, 2π)), faded in over 0.5 s: another record of the same kind
// as the default excitation, not the same trajectory.
TorqueProfile MultisineWithPhases(const std::vector<double>& t, std::uint64_t seed) {
  static constexpr double kAmplitude[3] = {5e-3, 3e-3, 2e-3};
  static constexpr double kFrequency1[3] = {0.31, 1.13, 2.71};
  static constexpr double kFrequency2[3] = {0.23, 1.57, 2.93};
  std::mt19937_64 generator(seed);
  std::uniform_real_distribution<double> phase(0.0, kTwoPi);
  double phases[6];
  for (double& p : phases) p = phase(generator);
  TorqueProfile u;
  u.t = t;
  u.tau1.resize(t.size());
  u.tau2.resize(t.size());
  for (std::size_t k = 0; k < t.size(); ++k) {
    const double s = t[k] - t.front();
    const double fade = s >= 0.5 ? 1.0 : 0.5 * (1.0 - std::cos(kTwoPi * s));  // raised cosine over 0.5 s
    double a = 0.0, b = 0.0;
    for (int i = 0; i < 3; ++i) {
      a += kAmplitude[i] * std::sin(kTwoPi * kFrequency1[i] * s + phases[i]);
      b += kAmplitude[i] * std::sin(kTwoPi * kFrequency2[i] * s + phases[3 + i]);
    }
    u.tau1[k] = fade * a;
    u.tau2[k] = fade * b;
  }
  return u;
}

Recording Record(const Parameters& p, const TorqueProfile& u, double sigma, std::uint64_t seed,
                 const State4d& x0 = State4d::Zero()) {
  SimulationOptions o;
  o.noise_sigma_rad = sigma;
  o.seed = seed;
  o.initial_state = x0;
  return Simulate(p, u, o).recording;
}

// The identify pipeline (estimators/identify.h) on one record; `model` as --model.
Identification IdentifyRecord(const Recording& r, const std::string& model = "auto") {
  IdentifyRequest options;
  options.estimator_options.output_error.model = model;
  const std::vector<Recording> records{r};
  const std::vector<std::string> names{"fit"};
  return Identify(records, names, options);
}

// ---------------------------------------------------------------------------------------
// The residual tests of core/residual_tests.h on pure white noise: the rejection rate is
// the stated significance. 1200 records of N = 3000: the count of rejections at 1 % is
// Binomial(1200, 0.01), mean 12, sd 3.4; a correct test falls outside the bounds [3, 24]
// (0.25 %…2 %) with probability ≈ 1.5e-3 (P(X ≤ 2) ≈ 5e-4, P(X ≥ 25) ≈ 1e-3), and the
// seeds are fixed. The per-lag 99 % band without Bonferroni would reject ~22 % (whiteness,
// 25 lags) and ~40 % (input correlation, 51 lags); a test that never rejects gives 0.

class ResidualTestFalseAlarmTest : public ::testing::Test {
 protected:
  static constexpr int kRecords = 1200;
  static constexpr std::size_t kSamples = 3000;
  static constexpr int kLow = 3, kHigh = 24;

  static std::vector<double> WhiteNoise(std::mt19937_64* generator) {
    std::normal_distribution<double> normal(0.0, 1.0);
    std::vector<double> e(kSamples);
    for (double& x : e) x = 1e-6 * normal(*generator);
    return e;
  }
};

TEST_F(ResidualTestFalseAlarmTest, WhitenessRejectsWhiteNoiseAtTheStatedRate) {
  std::mt19937_64 generator(12);
  int rejected = 0;
  for (int i = 0; i < kRecords; ++i) rejected += WhitenessTest(WhiteNoise(&generator)).passed ? 0 : 1;
  std::cout << "whiteness: " << rejected << " of " << kRecords << " white records rejected\n";
  EXPECT_GE(rejected, kLow) << "over-conservative: " << rejected << " of " << kRecords;
  EXPECT_LE(rejected, kHigh) << "too many false alarms: " << rejected << " of " << kRecords;
}

TEST_F(ResidualTestFalseAlarmTest, InputCorrelationRejectsIndependentNoiseAtTheStatedRate) {
  std::mt19937_64 generator(13);
  int rejected = 0;
  for (int i = 0; i < kRecords; ++i) {
    const std::vector<double> e = WhiteNoise(&generator);
    const std::vector<double> u = WhiteNoise(&generator);
    rejected += InputCorrelationTest(e, u).passed ? 0 : 1;
  }
  std::cout << "input correlation: " << rejected << " of " << kRecords << " independent records rejected\n";
  EXPECT_GE(rejected, kLow) << "over-conservative: " << rejected << " of " << kRecords;
  EXPECT_LE(rejected, kHigh) << "too many false alarms: " << rejected << " of " << kRecords;
}

TEST_F(ResidualTestFalseAlarmTest, InputCorrelationWithASmoothTorqueIsConservative) {
  // Against the multisine the lags are strongly dependent, so Bonferroni over 51 lags is
  // conservative: at most the stated rate (Binomial(400, 0.01): ≤ 12 at 3.9 sd).
  const TorqueProfile u = MultisineExcitation(UniformTimeGrid(1.0, kSamples - 1));
  std::mt19937_64 generator(14);
  int rejected = 0;
  for (int i = 0; i < 400; ++i) rejected += InputCorrelationTest(WhiteNoise(&generator), u.tau1).passed ? 0 : 1;
  std::cout << "input correlation with the multisine: " << rejected << " of 400 rejected\n";
  EXPECT_LE(rejected, 12) << rejected << " of 400";
  // A residual that contains the torque is caught.
  std::vector<double> e = WhiteNoise(&generator);
  for (std::size_t k = 0; k < e.size(); ++k) e[k] += 1e-4 * u.tau1[k];  // RMS ≈ 0.3 σ
  const CorrelationTest caught = InputCorrelationTest(e, u.tau1);
  EXPECT_FALSE(caught.passed) << caught.statistic << " vs " << caught.threshold;
}

// ---------------------------------------------------------------------------------------
// ValidateModel on records of the true model: "consistent" at the overall 1 % level.

TEST(ValidateModelTest, TrueModelIsConsistentOnRecordsOfItself) {
  // 30 records, 2 s at 1–3 kHz, σ = 1e-6 rad, from rest or moving (x(t_0) fitted).
  // At an overall 1 %, P(≥ 3 mismatches of 30) = 0.3 %.
  constexpr int kRecords = 30;
  int mismatches = 0;
  std::mt19937_64 generator(31);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int i = 0; i < kRecords; ++i) {
    const double rate_hz = 1000.0 * (1 + i % 3);
    State4d x0 = State4d::Zero();
    if (i % 2 == 1) x0 << 2e-3 * unit(generator), 5e-3 * unit(generator), 2e-3 * unit(generator), 5e-3 * unit(generator);
    const Recording r = Record(Parameters::Paper(), MultisineWithPhases(UniformTimeGrid(2.0, rate_hz), 100 + i), 1e-6,
                               200 + static_cast<std::uint64_t>(i), x0);
    const Validation v = ValidateModel(Parameters::Paper(), std::nullopt, r);
    ASSERT_EQ(v.status.code, StatusCode::kSuccess) << v.message;
    mismatches += v.consistent ? 0 : 1;
    if (!v.consistent) std::cout << "record " << i << ": " << v.message << "\n";
    // The fit % of the true model: 1 − σ/std(y); the residual is the noise.
    EXPECT_GE(v.theta.fit_percent, 99.9) << i;
    EXPECT_GE(v.psi.fit_percent, 99.9) << i;
    EXPECT_NEAR(v.theta.residual_rms_rad, 1e-6, 0.08e-6) << i;
    EXPECT_NEAR(v.psi.residual_rms_rad, 1e-6, 0.08e-6) << i;
    EXPECT_NEAR(v.theta.noise_sigma_rad, 1e-6, 0.1e-6) << i;
    EXPECT_NEAR(v.psi.noise_sigma_rad, 1e-6, 0.1e-6) << i;
    EXPECT_NEAR(v.initial_state[0], x0[0], 1e-6) << i;
    EXPECT_NEAR(v.initial_state[2], x0[2], 1e-6) << i;
  }
  std::cout << mismatches << " of " << kRecords << " records of the true model called mismatch\n";
  EXPECT_LE(mismatches, 2) << "of " << kRecords;
}

// Quantized records (docs/validation.md, "Quantized records"): the true model of a
// 16-bit-encoder record (q = 2π/65536 rad; 1e-6 rad of noise below it, then rounded),
// simulated from its true x(t_0), is consistent at the tests' nominal rate. (Without the
// quantization-aware tests the rounding's staircase fails whiteness on every such
// record; with x(t_0) fitted by validate, 12 of these 20 still fail at lag 1: the limit
// docs/validation.md states.)
TEST(ValidateModelTest, TrueModelIsConsistentOnQuantizedRecords) {
  constexpr int kRecords = 20;
  int mismatches = 0;
  for (int i = 0; i < kRecords; ++i) {
    SimulationOptions o;
    o.noise_sigma_rad = 1e-6;
    o.quantization_step_rad = 2.0 * std::numbers::pi / 65536.0;
    o.seed = 700 + static_cast<std::uint64_t>(i);
    const Recording r =
        Simulate(Parameters::Paper(), MultisineWithPhases(UniformTimeGrid(2.0, 3000.0), 300 + i), o).recording;
    ValidationOptions at_truth;
    at_truth.fit_initial_state = false;
    const Validation v = ValidateModel(Parameters::Paper(), State4d::Zero(), r, at_truth);
    ASSERT_EQ(v.status.code, StatusCode::kSuccess) << v.message;
    mismatches += v.consistent ? 0 : 1;
    if (!v.consistent) std::cout << "quantized record " << i << ": " << v.message << "\n";
  }
  // At an overall 1 %, P(≥ 3 mismatches of 20) ≈ 0.1 %.
  EXPECT_LE(mismatches, 2) << "of " << kRecords;
}

// ---------------------------------------------------------------------------------------
// What validation must catch.

TEST(ValidateModelTest, WrongViscousConstantFitsWellButFailsWhiteness) {
  const Recording r = Record(Parameters::Paper(), MultisineWithPhases(UniformTimeGrid(3.0, 3000.0), 5), 1e-6, 5);
  for (const char* which : {"k2", "k4"}) {
    Parameters wrong = Parameters::Paper();
    (std::string(which) == "k2" ? wrong.k2 : wrong.k4) *= 1.03;
    const Validation v = ValidateModel(wrong, std::nullopt, r);
    ASSERT_EQ(v.status.code, StatusCode::kSuccess) << v.message;
    EXPECT_GE(v.theta.fit_percent, 99.0) << which;
    EXPECT_GE(v.psi.fit_percent, 99.0) << which;
    EXPECT_FALSE(v.consistent) << which << ": " << v.message;
    EXPECT_EQ(v.verdict(), "mismatch");
    EXPECT_FALSE(v.tests.theta.whiteness.passed && v.tests.psi.whiteness.passed) << which;
    EXPECT_NE(v.message.find("whiteness"), std::string::npos) << v.message;
    // The residual RMS stays within 1.5× the noise: neither fit % nor the RMS alone would
    // reject this model; the whiteness test does.
    EXPECT_LT(std::max(v.theta.residual_rms_rad, v.psi.residual_rms_rad), 1.5e-6) << which;
  }
  // The same record with the true model passes: the failure is the wrong k.
  EXPECT_TRUE(ValidateModel(Parameters::Paper(), std::nullopt, r).consistent);
}

TEST(ValidateModelTest, LaggedTorquesFailInputCorrelation) {
  // The record's torques act through a 0.5 ms actuator lag; the nominal model assumes
  // none: the residual is the response to −T_a dτ/dt, driven by the torques.
  const Parameters lagged = testing::ExtendedPaperGyroscope("lag");
  const Recording r = Record(lagged, MultisineWithPhases(UniformTimeGrid(3.0, 3000.0), 6), 1e-6, 6);
  const Validation v = ValidateModel(Parameters::Paper(), std::nullopt, r);
  ASSERT_EQ(v.status.code, StatusCode::kSuccess) << v.message;
  EXPECT_FALSE(v.consistent);
  EXPECT_FALSE(v.tests.theta.input_correlation.passed && v.tests.psi.input_correlation.passed) << v.message;
  EXPECT_NE(v.message.find("input correlation"), std::string::npos) << v.message;
  // With the lag in the model the same record is consistent.
  const Validation with_lag = ValidateModel(lagged, std::nullopt, r);
  EXPECT_TRUE(with_lag.consistent) << with_lag.message;
}

// ---------------------------------------------------------------------------------------
// Held-out validation of an identified model (the done criterion): identified on
// one record, validated on an independent record of the same gyroscope — another noise
// seed, other multisine phases, another sample rate, not from rest.

TEST(HeldOutValidationTest, IdentifiedModelIsConsistentOnAnIndependentRecord) {
  const Recording fit = Record(Parameters::Paper(), MultisineExcitation(UniformTimeGrid(4.0, 3000.0)), 1e-6, 41);
  const Identification id = IdentifyRecord(fit);
  ASSERT_TRUE(id.usable()) << id.FailureMessage();
  EXPECT_TRUE(id.summary.model_extensions.empty());
  State4d x0;
  x0 << 1e-3, -4e-3, -1e-3, 3e-3;
  for (double rate_hz : {3000.0, 2000.0}) {
    const Recording held_out = Record(Parameters::Paper(), MultisineWithPhases(UniformTimeGrid(3.0, rate_hz), 42),
                                      1e-6, 43, x0);
    const Validation v = ValidateModel(id.summary.estimate.parameters, std::nullopt, held_out);
    ASSERT_EQ(v.status.code, StatusCode::kSuccess) << v.message;
    EXPECT_GE(v.theta.fit_percent, 99.9) << rate_hz;
    EXPECT_GE(v.psi.fit_percent, 99.9) << rate_hz;
    EXPECT_TRUE(v.consistent) << rate_hz << ": " << v.message;
    EXPECT_LE(v.theta.residual_rms_rad, 1.05e-6) << rate_hz;
    EXPECT_LE(v.psi.residual_rms_rad, 1.05e-6) << rate_hz;
  }
}

TEST(HeldOutValidationTest, NominalFitOfFrictionAndLagIsAMismatchNamingTheTests) {
  const Parameters truth = testing::ExtendedPaperGyroscope("friction,lag");
  const Recording fit = Record(truth, MultisineExcitation(UniformTimeGrid(3.0, 3000.0)), 1e-6, 51);
  const Identification id = IdentifyRecord(fit, "nominal");
  ASSERT_TRUE(id.usable()) << id.FailureMessage();
  const Recording held_out = Record(truth, MultisineWithPhases(UniformTimeGrid(3.0, 3000.0), 52), 1e-6, 53);
  const Validation v = ValidateModel(id.summary.estimate.parameters, std::nullopt, held_out);
  ASSERT_EQ(v.status.code, StatusCode::kSuccess) << v.message;
  EXPECT_EQ(v.verdict(), "mismatch") << v.message;
  EXPECT_EQ(v.message.rfind("failed: ", 0), 0u) << v.message;
  // Every failing test is named, with its channel; no passing one is.
  const std::pair<const char*, const ChannelResidualTests*> channels[2] = {{"theta", &v.tests.theta},
                                                                           {"psi", &v.tests.psi}};
  int failing = 0;
  for (const auto& [name, c] : channels) {
    const std::string white = std::string("whiteness of ") + name;
    const std::string input = std::string("input correlation of ") + name;
    EXPECT_EQ(v.message.find(white) != std::string::npos, !c->whiteness.passed) << v.message;
    EXPECT_EQ(v.message.find(input) != std::string::npos, !c->input_correlation.passed) << v.message;
    failing += (c->whiteness.passed ? 0 : 1) + (c->input_correlation.passed ? 0 : 1);
  }
  EXPECT_GE(failing, 2) << v.message;
  EXPECT_GT(std::max(v.theta.residual_rms_rad, v.psi.residual_rms_rad), 3.0 * v.theta.noise_sigma_rad);
}

// ---------------------------------------------------------------------------------------
// Offsets, glitches, the given-state mode and the document.

TEST(ValidateModelTest, OffsetsAreFittedAndGlitchesLeftOut) {
  const Parameters truth = testing::ExtendedPaperGyroscope("offsets");
  Recording r = Record(truth, MultisineWithPhases(UniformTimeGrid(2.0, 3000.0), 7), 1e-6, 7);
  for (std::size_t k : {1000u, 2500u, 4000u}) r.theta[k] += 2e-4;
  Parameters start = truth;  // the offsets of another record: validation refits them
  start.theta_offset = 0.0;
  start.psi_offset = 0.0;
  const Validation v = ValidateModel(start, std::nullopt, r);
  ASSERT_EQ(v.status.code, StatusCode::kSuccess) << v.message;
  EXPECT_TRUE(v.consistent) << v.message;
  EXPECT_EQ(v.excluded_samples, 3u);
  // An offset and the initial angle are nearly collinear (they differ only through the
  // spring term k θ): each to 1e-6 rad, their sum, the measured start, to 1e-7.
  EXPECT_NEAR(*v.parameters.theta_offset, *truth.theta_offset, 1e-6);
  EXPECT_NEAR(*v.parameters.psi_offset, *truth.psi_offset, 1e-6);
  EXPECT_NEAR(*v.parameters.theta_offset + v.initial_state[0], *truth.theta_offset, 1e-7);
  EXPECT_NEAR(*v.parameters.psi_offset + v.initial_state[2], *truth.psi_offset, 1e-7);
  EXPECT_EQ(v.parameters.k2, truth.k2) << "physical parameters are never fitted";
  const nlohmann::json j = nlohmann::json::parse(ValidationToJson(v, "r.csv", "m.json"));
  EXPECT_DOUBLE_EQ(j["offsets"]["theta_offset"].get<double>(), *v.parameters.theta_offset);
  EXPECT_EQ(j["excluded_samples"], 3);
}

TEST(ValidateModelTest, GivenInitialStateIsSimulatedAsIs) {
  const Recording r = Record(Parameters::Paper(), MultisineExcitation(UniformTimeGrid(2.0, 3000.0)), 1e-6, 8);
  ValidationOptions o;
  o.fit_initial_state = false;
  const Validation right = ValidateModel(Parameters::Paper(), State4d::Zero(), r, o);
  EXPECT_TRUE(right.consistent) << right.message;
  State4d off = State4d::Zero();
  off[1] = 1e-3;  // 1 mrad/s of pitch rate the record does not have
  const Validation wrong = ValidateModel(Parameters::Paper(), off, r, o);
  EXPECT_FALSE(wrong.consistent);
  EXPECT_EQ(wrong.initial_state, off);
  EXPECT_THROW(ValidateModel(Parameters::Paper(), std::nullopt, r, o), std::invalid_argument);
}

// identify --plot of a multiple-shooting fit: each later segment from its own given state.
TEST(ValidateModelTest, GivenSegmentStartsAreSimulatedFrom) {
  SimulationOptions so;
  so.noise_sigma_rad = 1e-6;
  so.seed = 8;
  const SimulationResult truth = Simulate(Parameters::Paper(), MultisineExcitation(UniformTimeGrid(2.0, 3000.0)), so);
  const Recording& r = truth.recording;
  State4d off = State4d::Zero();
  off[1] = 0.1;  // the first segment's state is wrong ...
  ValidationOptions o;
  o.fit_initial_state = false;
  o.segment_starts = {{3000, truth.states[3000]}};  // ... the second one's right
  const Validation v = ValidateModel(Parameters::Paper(), off, r, o);
  ASSERT_TRUE(v.status.succeeded()) << v.status.message;
  EXPECT_EQ(v.windows, 2);
  double first = 0.0, second = 0.0;
  for (std::size_t k = 0; k < r.size(); ++k) {
    const double e = std::abs(v.theta_simulated[k] - truth.states[k][0]);
    double& worst = k < 3000 ? first : second;
    worst = std::max(worst, e);
  }
  EXPECT_GT(first, 1e-5);   // 0.1 rad/s of rate the record does not have (about 2e-4 rad)
  EXPECT_LT(second, 1e-8);  // the true state: the truth's trajectory
  o.segment_starts = {{0, truth.states[0]}};
  EXPECT_THROW(ValidateModel(Parameters::Paper(), off, r, o), std::invalid_argument);
  o.segment_starts = {{r.size(), truth.states[0]}};
  EXPECT_THROW(ValidateModel(Parameters::Paper(), off, r, o), std::invalid_argument);
  o.segment_starts = {{3000, truth.states[3000]}};
  o.fit_initial_state = true;
  EXPECT_THROW(ValidateModel(Parameters::Paper(), off, r, o), std::invalid_argument);
}

TEST(ValidateModelTest, BadInputThrows) {
  const Recording r = Record(Parameters::Paper(), MultisineExcitation(UniformTimeGrid(1.0, 1000.0)), 1e-6, 9);
  ValidationOptions bad;
  bad.significance = 1.5;
  EXPECT_THROW(ValidateModel(Parameters::Paper(), std::nullopt, r, bad), std::invalid_argument);
  Parameters invalid = Parameters::Paper();
  invalid.Jy = -1.0;
  EXPECT_THROW(ValidateModel(invalid, std::nullopt, r), std::invalid_argument);
  Recording short_record = r;
  for (std::vector<double>* c : {&short_record.t, &short_record.theta, &short_record.psi, &short_record.tau1,
                                 &short_record.tau2}) {
    c->resize(30);
  }
  EXPECT_THROW(ValidateModel(Parameters::Paper(), std::nullopt, short_record), std::invalid_argument);
}

TEST(ValidationToJsonTest, HasTheDocumentedShape) {
  const Recording r = Record(Parameters::Paper(), MultisineExcitation(UniformTimeGrid(2.0, 2000.0)), 1e-6, 10);
  Parameters wrong = Parameters::Paper();
  wrong.k4 *= 1.05;
  for (const Parameters& model : {Parameters::Paper(), wrong}) {
    const Validation v = ValidateModel(model, std::nullopt, r);
    const std::string text = ValidationToJson(v, "r.csv", "m.json");
    ASSERT_EQ(text.back(), '\n');
    const nlohmann::json j = nlohmann::json::parse(text);
    EXPECT_EQ(j["verdict"], v.consistent ? "consistent" : "mismatch");
    EXPECT_EQ(j["message"], v.message);
    for (const char* c : {"theta", "psi"}) {
      for (const char* key : {"fit_percent", "residual_rms_rad", "noise_sigma_rad"}) {
        EXPECT_TRUE(j["channels"][c][key].is_number()) << c << "." << key;
      }
    }
    EXPECT_DOUBLE_EQ(j["channels"]["theta"]["fit_percent"].get<double>(), v.theta.fit_percent);
    EXPECT_DOUBLE_EQ(j["channels"]["psi"]["residual_rms_rad"].get<double>(), v.psi.residual_rms_rad);
    for (const char* t : {"whiteness", "input_correlation"}) {
      EXPECT_TRUE(j["tests"][t]["passed"].is_boolean()) << t;
      EXPECT_TRUE(j["tests"][t]["worst_lag"].is_number_integer()) << t;
      EXPECT_TRUE(j["tests"][t]["statistic"].is_number()) << t;
      EXPECT_TRUE(j["tests"][t]["threshold"].is_number()) << t;
    }
    // Each test over both channels: passed when both pass; the worse channel's figures.
    EXPECT_EQ(j["tests"]["whiteness"]["passed"], v.tests.theta.whiteness.passed && v.tests.psi.whiteness.passed);
    EXPECT_DOUBLE_EQ(j["tests"]["whiteness"]["statistic"].get<double>(),
                     std::max(v.tests.theta.whiteness.statistic, v.tests.psi.whiteness.statistic));
    EXPECT_EQ(j["tests"]["input_correlation"]["passed"],
              v.tests.theta.input_correlation.passed && v.tests.psi.input_correlation.passed);
    EXPECT_TRUE(j["tests"]["input_correlation"]["input"] == "tau1" || j["tests"]["input_correlation"]["input"] == "tau2");
    EXPECT_EQ(j["samples"], r.size());
    EXPECT_EQ(j["input"], "r.csv");
    EXPECT_EQ(j["params"], "m.json");
    EXPECT_DOUBLE_EQ(j["significance"].get<double>(), 0.01);
  }
}

}  // namespace
}  // namespace hosmid
