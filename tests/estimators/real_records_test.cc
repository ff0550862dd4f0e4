// Real-hardware records (docs/model.md, "Model extensions"; docs/output_error.md, "Model
// structure"): each extension simulated and identified back, the automatic model
// structure on records with and without extensions, glitches, fixed and bounded
// parameters. Records are short (3–6 s) to keep the suite fast; the 10 s figures are in
// bench/ and docs/output_error.md.

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/differentiate_recording.h"
#include "core/excitation.h"
#include "core/model_structure.h"
#include "core/noise.h"
#include "core/outlier_screening.h"
#include "estimators/differentiator_request.h"
#include "estimators/estimator_options.h"
#include "estimators/output_error.h"
#include "estimators/registry.h"
#include "estimators/output_error_details.h"
#include "estimators/result_json.h"
#include "solvers/simulator.h"
#include "tests/support/extended_gyroscope.h"
#include "tests/support/threads_variable.h"

namespace hosmid {
namespace {


// The identify pipeline on a simulated record: glitches (per channel) added after the
// noise, screened before differentiating.
Summary Identify(const Parameters& truth, double duration_s, double sigma, std::uint64_t seed,
                 const EstimatorOptions& options, std::size_t glitches = 0,
                 OutlierReport* report = nullptr) {
  SimulationOptions so;
  so.noise_sigma_rad = sigma;
  so.seed = seed;
  Recording r = Simulate(truth, MultisineExcitation(UniformTimeGrid(duration_s, 3000.0)), so).recording;
  std::mt19937_64 generator(seed + 1);
  AddGlitches(glitches, 2e-4, &generator, &r.theta);
  AddGlitches(glitches, 2e-4, &generator, &r.psi);
  const DifferentiatedDataset data = DifferentiateScreened(r, DefaultIdentifyDifferentiatorOptions(), report);
  return MakeEstimator("output-error", options)->Estimate(data);
}

// The model structures an output-error Summary's selection tried (0 without details).
std::size_t CandidatesOf(const Summary& s) {
  const OutputErrorDetails* d = s.Details<OutputErrorDetails>();
  return d != nullptr ? d->model_candidates.size() : 0;
}

// max over the seven of |p̂ − p| / σ_CRLB.
double WorstCrlbRatio(const Summary& s, const Parameters& truth) {
  EXPECT_TRUE(s.estimate.crlb_standard_deviations.has_value());
  if (!s.estimate.crlb_standard_deviations) return std::numeric_limits<double>::infinity();
  const ParameterVector e = ToVector(s.estimate.parameters), t = ToVector(truth);
  double worst = 0.0;
  for (int i = 0; i < 7; ++i) worst = std::max(worst, std::abs(e[i] - t[i]) / (*s.estimate.crlb_standard_deviations)[i]);
  return worst;
}

class ExtensionIdentifiedBackTest : public ::testing::TestWithParam<std::string> {};

TEST_P(ExtensionIdentifiedBackTest, NoiselessRecordGivesTheTruthBack) {
  const Parameters truth = testing::ExtendedPaperGyroscope(GetParam());
  EstimatorOptions options;
  options.output_error.model = GetParam();
  const Summary s = Identify(truth, 3.0, 0.0, 1, options);
  ASSERT_TRUE(s.IsUsable()) << s.BriefReport();
  EXPECT_EQ(s.model_extensions, ModelStructure::Parse(GetParam()).Names());
  for (std::string_view name : kAllParameterNames) {
    const std::optional<double> want = FindParameter(truth, name);
    if (!want || name == "D") continue;
    const double got = FindParameter(s.estimate.parameters, name).value_or(std::numeric_limits<double>::quiet_NaN());
    EXPECT_LE(std::abs(got - *want), 1e-6 * std::abs(*want)) << name << " " << got << " vs " << *want;
  }
}

INSTANTIATE_TEST_SUITE_P(EachGroup, ExtensionIdentifiedBackTest,
                         ::testing::Values("offsets", "bias", "friction", "lag"));

TEST(AutomaticModelStructureTest, FindsExactlyTheEffectsPresent) {
  for (const std::string groups : {"offsets", "friction,lag"}) {
    const Parameters truth = testing::ExtendedPaperGyroscope(groups);
    const Summary s = Identify(truth, 6.0, 1e-6, 21, EstimatorOptions{});
    ASSERT_EQ(s.status, StatusCode::kSuccess) << groups << ": " << s.BriefReport();
    EXPECT_EQ(s.model_extensions, ModelStructure::Parse(groups).Names()) << s.message;
    EXPECT_GT(CandidatesOf(s), 1u);
    EXPECT_LE(WorstCrlbRatio(s, truth), 4.0) << groups << ": " << s.BriefReport();
  }
}

TEST(AutomaticModelStructureTest, NominalRecordsStayNominalInOneFit) {
  // No spurious extension on 20 nominal records (the target allows one in 20).
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const Summary s = Identify(Parameters::Paper(), 3.0, 1e-6, seed, EstimatorOptions{});
    ASSERT_EQ(s.status, StatusCode::kSuccess) << s.BriefReport();
    EXPECT_TRUE(s.model_extensions.empty()) << seed;
    EXPECT_EQ(CandidatesOf(s), 1u) << seed << ": the nominal fit decides early";
    EXPECT_LE(WorstCrlbRatio(s, Parameters::Paper()), 4.0) << seed;
  }
}

TEST(AutomaticModelStructureTest, GlitchesAreReportedAndNeitherBiasNorBlockTheFit) {
  OutlierReport report;
  const Summary s = Identify(Parameters::Paper(), 4.0, 1e-6, 5, EstimatorOptions{}, 12, &report);
  ASSERT_EQ(s.status, StatusCode::kSuccess) << s.BriefReport();
  EXPECT_TRUE(s.model_extensions.empty());
  EXPECT_EQ(report.theta.size(), 12u);
  EXPECT_EQ(report.psi.size(), 12u);
  const OutputErrorDetails* details = s.Details<OutputErrorDetails>();
  ASSERT_NE(details, nullptr);
  EXPECT_EQ(details->outlier_samples, report.samples);
  EXPECT_LE(WorstCrlbRatio(s, Parameters::Paper()), 4.0);
  // Efficiency kept: the standard errors stay within 2× the bound.
  for (int i = 0; i < 7; ++i) {
    EXPECT_LE((*s.estimate.standard_errors)[i], 2.0 * (*s.estimate.crlb_standard_deviations)[i]) << i;
  }
}

TEST(AutomaticModelStructureTest, BenchTopRecordNeedsBiasFrictionAndLag) {
  // The bench-top gyroscope of docs/output_error.md ("Model structure"): biases five times
  // the spring torque, Coulomb friction, a 1 ms lag, 16-bit encoders, glitches, 2 kHz; 8 s
  // (the bench's is 12 s; at 6 s the fit no longer reaches the noise). The score test must
  // lead the selection to these three groups in a few fits (on 12 s it took 26 structures
  // before, and chose offsets for the biases).
  Parameters truth = Parameters::Paper();
  truth.h = 0.3;
  truth.Jy = 1.2e-3;
  truth.Jz = 1.6e-3;
  truth.k1 = 6e-3;
  truth.k2 = 2e-3;
  truth.k3 = 5e-3;
  truth.k4 = 2.5e-3;
  truth.tau1_bias = 4e-4;
  truth.tau2_bias = -3e-4;
  truth.coulomb1 = 3e-4;
  truth.coulomb2 = 2e-4;
  truth.actuator_lag = 1e-3;
  SimulationOptions so;
  so.quantization_step_rad = 2.0 * std::numbers::pi / 65536.0;
  so.seed = 7;
  Recording r = Simulate(truth, MultisineExcitation(UniformTimeGrid(8.0, 2000.0)), so).recording;
  std::mt19937_64 generator(8);
  AddGlitches(15, 2e-4, &generator, &r.theta);
  AddGlitches(15, 2e-4, &generator, &r.psi);
  const DifferentiatedDataset data = DifferentiateScreened(r, DefaultIdentifyDifferentiatorOptions());
  const Summary s = MakeEstimator("output-error", EstimatorOptions{})->Estimate(data);
  ASSERT_EQ(s.status, StatusCode::kSuccess) << s.BriefReport();
  EXPECT_EQ(s.model_extensions, ModelStructure::Parse("bias,friction,lag").Names()) << s.message;
  EXPECT_LE(CandidatesOf(s), 12u);
  EXPECT_LE(WorstCrlbRatio(s, truth), 4.0) << s.BriefReport();
}

TEST(AutomaticModelStructureTest, SelectionIsTheSameOnOneThreadAndOnTwo) {
  // A round's two candidates are fitted side by side (each on one thread): the selection
  // and its estimate are those of one thread, bit for bit.
  const Parameters truth = testing::ExtendedPaperGyroscope("friction,lag");
  Summary one, two;
  {
    const testing::ThreadsVariable threads("1");
    one = Identify(truth, 4.0, 1e-6, 21, EstimatorOptions{});
  }
  {
    const testing::ThreadsVariable threads("2");
    two = Identify(truth, 4.0, 1e-6, 21, EstimatorOptions{});
  }
  ASSERT_TRUE(one.IsUsable() && two.IsUsable()) << one.BriefReport() << two.BriefReport();
  EXPECT_GT(CandidatesOf(one), 2u);
  EXPECT_EQ(one.model_extensions, two.model_extensions);
  EXPECT_EQ(CandidatesOf(one), CandidatesOf(two));
  EXPECT_EQ(ToVector(one.estimate.parameters), ToVector(two.estimate.parameters));
  EXPECT_EQ(one.estimate.parameters.coulomb1, two.estimate.parameters.coulomb1);
  EXPECT_EQ(one.estimate.parameters.actuator_lag, two.estimate.parameters.actuator_lag);
}

// Offsets and biases together on the paper's gyroscope at small angles (3 s, 1e-6 rad):
// the yaw offset is exactly collinear with the yaw bias (ψ enters the model only through
// k3 ψ), so the uncertainty holds it where the fit ended and says so; the pitch pair,
// which the coupling's cos θ tells apart, gets standard errors that cover the truth. Until
// 2026-12-25 the exact yaw pair left the whole information singular: ill-conditioned, no
// standard error for anything, blamed on the small deflections.
TEST(AutomaticModelStructureTest, OffsetsAndBiasesTogetherHoldTheYawOffset) {
  EstimatorOptions options;
  options.output_error.model = "offsets,bias";
  const Parameters truth = testing::ExtendedPaperGyroscope("offsets");
  const Summary s = Identify(truth, 3.0, 1e-6, 6, options);
  ASSERT_TRUE(s.IsUsable()) << s.BriefReport();
  const OutputErrorDetails* d = s.Details<OutputErrorDetails>();
  ASSERT_NE(d, nullptr);
  EXPECT_EQ(d->unidentified_parameters, std::vector<std::string>{"psi_offset"});
  const auto& se = s.estimate.extension_standard_errors;
  ASSERT_TRUE(se.count("theta_offset") && se.count("tau1_bias") && !se.count("psi_offset"));
  EXPECT_LT(std::abs(*s.estimate.parameters.theta_offset - *truth.theta_offset), 3.0 * se.at("theta_offset"));
  EXPECT_LT(std::abs(*s.estimate.parameters.tau1_bias - truth.tau1_bias.value_or(0.0)), 3.0 * se.at("tau1_bias"));
}

TEST(FixedAndBoundedParametersTest, FixedStayPutAndTheBoundCoversOnlyTheFree) {
  EstimatorOptions options;
  options.output_error.model = "nominal";
  const Summary free = Identify(Parameters::Paper(), 3.0, 1e-6, 3, options);
  options.output_error.fixed = ParseFixedParameters("Jz=9e-4");
  const Summary s = Identify(Parameters::Paper(), 3.0, 1e-6, 3, options);
  ASSERT_TRUE(s.IsUsable()) << s.BriefReport();
  EXPECT_EQ(s.estimate.parameters.Jz, 9e-4);
  EstimatorOptions bounded;
  bounded.output_error.model = "nominal";
  bounded.output_error.fit.bounds = ParseParameterBounds("k1=0:3.99e-3");
  const Summary b = Identify(Parameters::Paper(), 3.0, 1e-6, 3, bounded);
  ASSERT_TRUE(b.IsUsable()) << b.BriefReport();
  EXPECT_LE(b.estimate.parameters.k1, 3.99e-3);
  EXPECT_GT(free.estimate.parameters.k1, 3.99e-3) << "the bound must bind for the test to mean anything";
  ASSERT_TRUE(s.estimate.standard_errors && free.estimate.crlb_standard_deviations);
  EXPECT_TRUE(std::isnan((*s.estimate.standard_errors)[2])) << "no standard error for a fixed parameter";
  EXPECT_TRUE(std::isnan((*s.estimate.crlb_standard_deviations)[2]));
  // Knowing Jz can only tighten the bound on the others (the information of a sub-block;
  // the two bounds are taken at slightly different estimates and σ̂, hence the 1 %).
  for (int i : {0, 1, 3, 4, 5, 6}) {
    EXPECT_LE((*s.estimate.crlb_standard_deviations)[i], (*free.estimate.crlb_standard_deviations)[i] * 1.01) << i;
  }
  EXPECT_THROW(ParseFixedParameters("Jq=1"), std::invalid_argument);
  EXPECT_THROW(ParseParameterBounds("k1=1:0"), std::invalid_argument);
  EXPECT_THROW(ParseParameterBounds("k1=0"), std::invalid_argument);
}

TEST(RealRecordsResultTest, ExtensionsAndModelRoundTripThroughTheResultJson) {
  EstimatorOptions options;
  options.output_error.model = "friction";
  const Summary s = Identify(testing::ExtendedPaperGyroscope("friction"), 3.0, 1e-6, 4, options);
  ASSERT_TRUE(s.IsUsable()) << s.BriefReport();
  Identification id;
  id.estimator = "output-error";
  id.summary = s;
  const std::string text = ResultToJson(id);
  EXPECT_NE(text.find("\"extensions\": [\n      \"friction\"\n    ]"), std::string::npos) << text.substr(0, 400);
  const Estimate e = EstimateFromResultJson(text);
  EXPECT_EQ(e.parameters.coulomb1, s.estimate.parameters.coulomb1);
  EXPECT_EQ(e.parameters.coulomb2, s.estimate.parameters.coulomb2);
  EXPECT_EQ(e.extension_standard_errors.at("coulomb1"), s.estimate.extension_standard_errors.at("coulomb1"));
  EXPECT_EQ(StructureOf(e.parameters).ToString(), "friction");
}

}  // namespace
}  // namespace hosmid
