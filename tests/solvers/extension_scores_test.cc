// The score test of solvers/extension_scores.h: on noiseless records of the paper's
// gyroscope with one effect the nominal model lacks, at the nominal model's fit (where the
// test is meant: its own columns have nothing left to explain), the group that is present
// predicts (nearly) the whole RSS and more than any other; the lag is the delay's
// first-order twin but cannot lead; multiple shooting's pieces each bring their own state;
// the saturation's scan finds its limit (at the unclipped model: it holds the others); with only a small wobble left nothing predicts
// much.

#include "solvers/extension_scores.h"

#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/excitation.h"
#include "core/parameters.h"
#include "core/zoh_integrator.h"
#include "solvers/output_error_fit.h"

namespace hosmid {
namespace {

constexpr int kSubsteps = 4;
const std::vector<ModelExtension> kCandidates = {ModelExtension::kOffsets, ModelExtension::kBias,
                                                 ModelExtension::kFriction, ModelExtension::kLag,
                                                 ModelExtension::kDelay, ModelExtension::kSaturation};

// 2 s at 2 kHz of `truth` under the multisine from rest (torques ≈ 1e-2 N·m, angles ≈ 1e-2
// rad), its measured angles the model's
// (offsets added) plus `wobble` × a sinusoid.
OutputErrorData Record(const Parameters& truth, double wobble = 0.0) {
  OutputErrorData d;
  d.t = UniformTimeGrid(2.0, 2000.0);
  const TorqueProfile u = MultisineExcitation(d.t);
  for (std::size_t k = 0; k < d.t.size(); ++k) d.torque.push_back({u.tau1[k], u.tau2[k]});
  const std::vector<double> y = ModelAngles(ToModel(truth), State4d::Zero(), d.t, d.torque, kSubsteps);
  for (std::size_t k = 0; k < d.t.size(); ++k) {
    const double w = wobble * std::sin(0.37 * static_cast<double>(k));
    d.theta_measured.push_back(y[2 * k] + w);
    d.psi_measured.push_back(y[2 * k + 1] - w);
  }
  return d;
}

// The scores at the nominal model's fit of the record (`segment_s` > 0: multiple shooting).
ExtensionScores Scores(const OutputErrorData& d, double segment_s = 0.0) {
  OutputErrorFitOptions o;
  o.substeps = kSubsteps;
  o.compute_uncertainty = false;
  o.segment_s = segment_s;
  const OutputErrorFitResult fit = FitOutputError(d, Parameters::Paper(), State4d::Zero(), o);
  EXPECT_TRUE(fit.status.usable()) << fit.status.message;
  const std::vector<SegmentStart> segments =
      fit.records.empty() ? std::vector<SegmentStart>{} : fit.records.front().segment_starts;
  if (segment_s > 0.0) {
    EXPECT_FALSE(segments.empty());
  }
  const std::optional<ExtensionScores> s = ScoreExtensions(d, fit.parameters, fit.initial_state, segments,
                                                           kSubsteps, ModelStructure{}, kCandidates, {}, false);
  EXPECT_TRUE(s.has_value());
  return s.value_or(ExtensionScores{});
}

// The group predicts at least `share` of the RSS (and not more than all of it), more than
// any other but its nearly collinear `twin` (friction and a bias come close: a Coulomb
// torque is a constant of the rate's sign) (offsets and biases at small deflections: b ≈
// k·offset; the lag, the delay's twin to first order).
void ExpectExplains(const ExtensionScores& s, ModelExtension present, double share,
                    std::optional<ModelExtension> twin = std::nullopt) {
  ASSERT_GT(s.rss, 0.0);
  EXPECT_GE(s.rss_decrease.at(present), share * s.rss) << ToString(present);
  EXPECT_LE(s.rss_decrease.at(present), s.rss * (1.0 + 1e-9));
  for (const auto& [e, decrease] : s.rss_decrease) {
    if (e != present && e != twin) {
      EXPECT_LT(decrease, s.rss_decrease.at(present)) << ToString(e);
    }
  }
}

TEST(ExtensionScoresTest, ABiasRecordPointsToTheBias) {
  Parameters truth = Parameters::Paper();
  truth.tau1_bias = 2e-4;
  truth.tau2_bias = -1e-4;
  const ExtensionScores s = Scores(Record(truth));
  ExpectExplains(s, ModelExtension::kBias, 0.9, ModelExtension::kOffsets);
  EXPECT_EQ(s.residual_count, 2 * Record(truth).size());
}

TEST(ExtensionScoresTest, FrictionAndOffsetsArePointedToByTheirRecords) {
  Parameters friction = Parameters::Paper();
  friction.coulomb1 = 2e-4;
  friction.coulomb2 = 1e-4;
  ExpectExplains(Scores(Record(friction)), ModelExtension::kFriction, 0.9);
  Parameters offsets = Parameters::Paper();
  offsets.theta_offset = 1e-4;
  offsets.psi_offset = -2e-4;
  OutputErrorData d = Record(Parameters::Paper());
  for (std::size_t k = 0; k < d.size(); ++k) {
    d.theta_measured[k] += *offsets.theta_offset;
    d.psi_measured[k] += *offsets.psi_offset;
  }
  ExpectExplains(Scores(d), ModelExtension::kOffsets, 0.9, ModelExtension::kBias);
}

TEST(ExtensionScoresTest, TheLagIsTheDelaysTwinButCannotLead) {
  Parameters late = Parameters::Paper();
  late.input_delay = 0.3 / 2000.0;
  const ExtensionScores s = Scores(Record(late));
  ExpectExplains(s, ModelExtension::kDelay, 0.9, ModelExtension::kLag);
  EXPECT_DOUBLE_EQ(s.rss_decrease.at(ModelExtension::kLag), s.rss_decrease.at(ModelExtension::kDelay));
  Parameters early = Parameters::Paper();
  early.input_delay = -0.3 / 2000.0;
  const ExtensionScores e = Scores(Record(early));
  ExpectExplains(e, ModelExtension::kDelay, 0.9);
  EXPECT_LT(e.rss_decrease.at(ModelExtension::kLag), 1e-3 * e.rss);
}

TEST(ExtensionScoresTest, EachShootingPieceHasItsOwnState) {
  Parameters truth = Parameters::Paper();
  truth.tau1_bias = 2e-4;
  truth.tau2_bias = -1e-4;
  ExpectExplains(Scores(Record(truth), 0.5), ModelExtension::kBias, 0.9, ModelExtension::kOffsets);
}

TEST(ExtensionScoresTest, TheSaturationScanFindsItsLimit) {
  // The scan holds the other parameters (a lower bound of what a fit gains): at the
  // record's own unclipped model it finds the limit, and the whole RSS.
  Parameters truth = Parameters::Paper();
  const StructureDefaults largest = FitStartDefaults(Record(truth));
  truth.tau1_limit = 0.7 * largest.tau1_limit;
  truth.tau2_limit = 0.7 * largest.tau2_limit;
  const OutputErrorData d = Record(truth);
  const std::optional<ExtensionScores> s = ScoreExtensions(d, Parameters::Paper(), State4d::Zero(), {}, kSubsteps,
                                                           ModelStructure{}, kCandidates, {}, false);
  ASSERT_TRUE(s.has_value());
  EXPECT_GE(s->rss_decrease.at(ModelExtension::kSaturation), (1.0 - 1e-9) * s->rss);
  // A fixed limit is not scanned.
  const std::vector<std::string> fixed = {"tau1_limit", "tau2_limit"};
  const std::optional<ExtensionScores> held = ScoreExtensions(d, Parameters::Paper(), State4d::Zero(), {}, kSubsteps,
                                                              ModelStructure{}, kCandidates, fixed, false);
  ASSERT_TRUE(held.has_value());
  EXPECT_EQ(held->rss_decrease.at(ModelExtension::kSaturation), 0.0);
}

TEST(ExtensionScoresTest, NothingPredictsMuchOfAWobble) {
  const ExtensionScores s = Scores(Record(Parameters::Paper(), 1e-5));
  for (const auto& [e, decrease] : s.rss_decrease) EXPECT_LT(decrease, 0.02 * s.rss) << ToString(e);
}

}  // namespace
}  // namespace hosmid
