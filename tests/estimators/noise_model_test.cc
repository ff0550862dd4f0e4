// The noise model of the output-error estimator (docs/output_error.md, "The noise model")
// and the review of its standard errors (estimators/sandwich_uncertainty.h): the option
// read and refused; a record with an unmeasured torque disturbance fitted by its
// predictor under the default "auto", its disturbance reported; a white-noise record left
// to output error in one fit; output error forced on the disturbed record flagged and its
// standard errors raised by the sandwich.

#include <cmath>
#include <iostream>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/excitation.h"
#include "core/noise.h"
#include "core/parameters.h"
#include "estimators/estimator_options.h"
#include "estimators/identify.h"
#include "estimators/output_error.h"
#include "estimators/output_error_details.h"
#include "estimators/result_json.h"
#include "solvers/simulator.h"

namespace hosmid {
namespace {

// The paper's gyroscope, the default multisine, 4 s at 3 kHz, σ = 1e-6 rad; the applied
// torques disturbed by white noise of `fraction` × each command's RMS (the logged ones kept).
Recording Disturbed(double fraction, std::uint64_t seed) {
  const TorqueProfile u = MultisineExcitation(UniformTimeGrid(4.0, 3000.0));
  const TorqueProfile applied = WithWhiteTorqueDisturbance(u, fraction, seed + 2);
  SimulationOptions options;
  options.noise_sigma_rad = 1e-6;
  options.seed = seed;
  Recording r = Simulate(Parameters::Paper(), applied, options).recording;
  r.tau1 = u.tau1;
  r.tau2 = u.tau2;
  return r;
}

Identification IdentifyOne(const Recording& r, const std::string& noise_model = "") {
  IdentifyRequest request;
  request.noise_model = noise_model;
  const std::vector<std::string> names{"record"};
  return Identify(std::span<const Recording>(&r, 1), names, request);
}

const OutputErrorDetails& Details(const Identification& id) {
  const OutputErrorDetails* d = id.summary.Details<OutputErrorDetails>();
  EXPECT_NE(d, nullptr);
  static const OutputErrorDetails kNone;
  return d != nullptr ? *d : kNone;
}

TEST(NoiseModelOptionTest, ReadAndRefused) {
  EXPECT_EQ(ParseNoiseModel("auto"), std::nullopt);
  EXPECT_EQ(ParseNoiseModel("output"), NoiseModel::kOutput);
  EXPECT_EQ(ParseNoiseModel("process"), NoiseModel::kProcess);
  EXPECT_THROW(ParseNoiseModel("kalman"), std::invalid_argument);
  const EstimatorOptions o = EstimatorOptionsFromJson(R"({"output_error": {"noise_model": "process"}})");
  EXPECT_EQ(o.output_error.noise_model, "process");
  EXPECT_THROW(EstimatorOptionsFromJson(R"({"output_error": {"noise_model": "white"}})"), std::invalid_argument);
  IdentifyRequest request;
  request.noise_model = "white";
  EXPECT_THROW(Identifier{request}, std::invalid_argument);
}

TEST(NoiseModelTest, ADisturbedRecordIsFittedByItsPredictorUnderAuto) {
  const Recording r = Disturbed(0.02, 5);
  const Identification id = IdentifyOne(r);
  const Summary& s = id.summary;
  ASSERT_EQ(s.status, StatusCode::kSuccess) << s.BriefReport();
  const OutputErrorDetails& d = Details(id);
  EXPECT_EQ(d.noise_model, "process");
  ASSERT_TRUE(d.disturbance_torque_rms.has_value());
  // The disturbance it was made with: 2 % of each command's RMS, within 20 %.
  const double made[2] = {0.02 * std::sqrt(Eigen::Map<const Eigen::VectorXd>(r.tau1.data(), r.size()).squaredNorm() /
                                           static_cast<double>(r.size())),
                          0.02 * std::sqrt(Eigen::Map<const Eigen::VectorXd>(r.tau2.data(), r.size()).squaredNorm() /
                                           static_cast<double>(r.size()))};
  for (int i = 0; i < 2; ++i) EXPECT_NEAR((*d.disturbance_torque_rms)[i], made[i], 0.2 * made[i]);
  ASSERT_TRUE(s.estimate.standard_errors.has_value());
  const ParameterVector truth = ToVector(Parameters::Paper()), e = ToVector(s.estimate.parameters);
  for (int i = 0; i < 7; ++i) {
    EXPECT_LE(std::abs(e[i] - truth[i]), 4.0 * (*s.estimate.standard_errors)[i]) << kParameterNames[i];
  }
  EXPECT_TRUE(d.uncertainty.residuals_white);
  EXPECT_EQ(d.uncertainty.method, "gauss-newton");
  const nlohmann::json j = nlohmann::json::parse(ResultToJson(id));
  EXPECT_EQ(j["model"]["noise_model"], "process");
  EXPECT_GT(j["model"]["disturbance"]["tau1_rms"].get<double>(), 0.0);
  EXPECT_EQ(j["diagnostics"]["uncertainty"]["method"], "gauss-newton");
  EXPECT_NE(id.Report().find("noise model: process"), std::string::npos) << id.Report();
}

TEST(NoiseModelTest, AWhiteNoiseRecordStaysOutputErrorInOneFit) {
  const Identification id = IdentifyOne(Disturbed(0.0, 5));
  ASSERT_EQ(id.summary.status, StatusCode::kSuccess) << id.summary.BriefReport();
  const OutputErrorDetails& d = Details(id);
  EXPECT_EQ(d.noise_model, "output");
  EXPECT_EQ(d.model_candidates.size(), 1u);
  EXPECT_FALSE(d.disturbance.has_value());
  const nlohmann::json j = nlohmann::json::parse(ResultToJson(id));
  EXPECT_EQ(j["model"]["noise_model"], "output");
  EXPECT_TRUE(j["model"]["disturbance"].is_null());
}

TEST(NoiseModelTest, ColouredResidualsRaiseTheStandardErrorsToTheSandwich) {
  const Recording r = Disturbed(0.02, 5);
  IdentifyRequest request;
  request.noise_model = "output";
  request.model = "nominal";
  const std::vector<std::string> names{"record"};
  const Identification id = Identify(std::span<const Recording>(&r, 1), names, request);
  ASSERT_TRUE(id.summary.IsUsable()) << id.summary.BriefReport();
  const OutputErrorDetails& d = Details(id);
  EXPECT_EQ(d.noise_model, "output");
  EXPECT_FALSE(d.uncertainty.residuals_white);
  EXPECT_EQ(d.uncertainty.method, "sandwich");
  EXPECT_GE(d.uncertainty.batch_samples, 16u);
  // The Gauss–Newton errors were many times too small; the sandwich's are at least 5×
  // larger — and on 4 s still short of the errors (the residual is correlated over much of
  // the record): the review says so.
  EXPECT_GT(d.uncertainty.largest_inflation, 5.0);
  EXPECT_NE(d.uncertainty.note.find("understates"), std::string::npos) << d.uncertainty.note;
  ASSERT_TRUE(id.summary.estimate.standard_errors.has_value());
  const ParameterVector truth = ToVector(Parameters::Paper()), e = ToVector(id.summary.estimate.parameters);
  double worst = 0.0;
  for (int i = 0; i < 7; ++i) worst = std::max(worst, std::abs(e[i] - truth[i]) / (*id.summary.estimate.standard_errors)[i]);
  EXPECT_LT(worst, 20.0);  // 11 here; with the Gauss–Newton errors ~100
  EXPECT_NE(id.Report().find("sandwich"), std::string::npos);
}

// Multiple shooting too: each segment's own state is a nuisance of the sandwich (its
// columns projected out of the segment's rows), not a reason to leave the errors
// uncorrected.
TEST(NoiseModelTest, ASegmentedFitsStandardErrorsAreRaisedToTheSandwichToo) {
  const Recording r = Disturbed(0.02, 5);
  IdentifyRequest request;
  request.noise_model = "output";
  request.model = "nominal";
  request.segments = "1";
  const std::vector<std::string> names{"record"};
  const Identification id = Identify(std::span<const Recording>(&r, 1), names, request);
  ASSERT_TRUE(id.summary.IsUsable()) << id.summary.BriefReport();
  ASSERT_FALSE(id.summary.estimate.segment_starts.empty());
  const OutputErrorDetails& d = Details(id);
  EXPECT_FALSE(d.uncertainty.residuals_white);
  EXPECT_EQ(d.uncertainty.method, "sandwich") << d.uncertainty.note;
  EXPECT_GT(d.uncertainty.largest_inflation, 2.0);
  ASSERT_TRUE(id.summary.estimate.standard_errors.has_value());
  const ParameterVector truth = ToVector(Parameters::Paper()), e = ToVector(id.summary.estimate.parameters);
  double worst = 0.0;
  for (int i = 0; i < 7; ++i) worst = std::max(worst, std::abs(e[i] - truth[i]) / (*id.summary.estimate.standard_errors)[i]);
  EXPECT_LT(worst, 20.0);
  std::cout << "segmented: inflation " << d.uncertainty.largest_inflation << ", worst error " << worst << " SE\n";
}

// Every parameter fixed, only the initial state fitted, on a record whose residuals stay
// coloured (the disturbance): nothing is left for the sandwich to correct — the review
// says so instead of decomposing an empty matrix (it used to crash there).
TEST(NoiseModelTest, AFitWithEveryParameterFixedHasNoStandardErrorToReview) {
  const Recording r = Disturbed(0.02, 5);
  IdentifyRequest request;
  request.noise_model = "output";
  request.model = "nominal";
  const Parameters truth = Parameters::Paper();
  for (int i = 0; i < 7; ++i) request.fixed[std::string(kParameterNames[i])] = ToVector(truth)[i];
  const std::vector<std::string> names{"record"};
  const Identification id = Identify(std::span<const Recording>(&r, 1), names, request);
  ASSERT_TRUE(id.summary.IsUsable()) << id.summary.BriefReport();
  const OutputErrorDetails& d = Details(id);
  EXPECT_FALSE(d.uncertainty.residuals_white);
  EXPECT_NE(d.uncertainty.method, "sandwich");
  EXPECT_EQ(ToVector(id.summary.estimate.parameters), ToVector(truth));
}

}  // namespace
}  // namespace hosmid
