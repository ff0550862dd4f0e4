// Multiple shooting (solvers/fit_segments.h; docs/output_error.md, "Segments"): a record
// cut into segments that cover it, states from the measured angles, the segmented fit
// exact on a noiseless spring-free record and its residuals reproduced piece by piece,
// and the drift of an unmeasured torque that a single shooting interval cannot follow.

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/excitation.h"
#include "core/parameters.h"
#include "solvers/fit_segments.h"
#include "solvers/output_error_fit.h"
#include "solvers/simulator.h"

namespace hosmid {
namespace {

// A spring-free gyroscope with the Quanser's inertias and h (docs/model.md, "Hardware-like records").
Parameters SpringFree() { return Parameters{0.116, 0.0037, 0.0229, 0.0, 0.01, 0.0, 0.02, std::nullopt}; }

OutputErrorData Simulated(const Parameters& p, double duration_s, double rate_hz) {
  return OutputErrorDataOf(Simulate(p, MultisineExcitation(UniformTimeGrid(duration_s, rate_hz))).recording);
}

FitRecord Whole(const OutputErrorData& d) {
  FitRecord r;
  r.data = &d;
  return r;
}

TEST(SegmentBoundsTest, CoverTheRecordInPiecesOfTheRequestedLength) {
  OutputErrorData d;
  for (int k = 0; k <= 1000; ++k) d.t.push_back(0.02 * k);  // 20 s at 50 Hz
  const FitRecord record = Whole(d);
  const auto bounds = SegmentBounds(record, 2.0);
  ASSERT_EQ(bounds.size(), 10u);
  EXPECT_EQ(bounds.front().first, 0u);
  EXPECT_EQ(bounds.back().second, d.t.size());
  for (std::size_t j = 0; j < bounds.size(); ++j) {
    if (j > 0) {
      EXPECT_EQ(bounds[j].first, bounds[j - 1].second);
    }
    EXPECT_NEAR(d.t[bounds[j].first], 2.0 * static_cast<double>(j), 1e-9);
  }
  EXPECT_EQ(SegmentBounds(record, 0.0).size(), 1u);
  EXPECT_EQ(SegmentBounds(record, 30.0).size(), 1u);
  EXPECT_EQ(SegmentBounds(record, 2.6).size(), 8u);  // 20 / 2.6 = 7.7 → 8
  // Pieces of 5 samples would be too short: as many as hold kMinOutputErrorSamples each.
  const auto short_pieces = SegmentBounds(record, 0.1);
  EXPECT_EQ(short_pieces.size(), d.t.size() / kMinOutputErrorSamples);
  for (const auto& [begin, end] : short_pieces) EXPECT_GE(end - begin, kMinOutputErrorSamples);
}

TEST(StateFromAnglesTest, ExactOnQuadraticMotionAndLeavesGlitchesOut) {
  OutputErrorData d;
  for (int k = 0; k < 40; ++k) {
    const double t = 1.0 + 0.01 * k;
    const double s = t - 1.2;  // sample 20 is the start
    d.t.push_back(t);
    d.theta_measured.push_back(0.3 + 0.5 * s - 2.0 * s * s);
    d.psi_measured.push_back(-0.1 - 0.25 * s + 1.5 * s * s);
  }
  d.excluded.assign(d.t.size(), 0);
  d.theta_measured[22] += 1.0;  // a glitch, left out
  d.excluded[22] = 1;
  const State4d x = StateFromAngles(d, 20, 40, 0.05, -0.02);
  EXPECT_NEAR(x[0], 0.3 - 0.05, 1e-12);
  EXPECT_NEAR(x[1], 0.5, 1e-9);
  EXPECT_NEAR(x[2], -0.1 + 0.02, 1e-12);
  EXPECT_NEAR(x[3], -0.25, 1e-9);
}

TEST(SegmentedFitTest, ExactOnANoiselessSpringFreeRecordAndItsResidualsReproduce) {
  const Parameters truth = SpringFree();
  const OutputErrorData d = Simulated(truth, 20.0, 50.0);
  Parameters start = truth;
  start.Jy *= 1.05;
  start.Jz *= 0.95;
  start.k2 *= 1.2;
  start.k4 *= 0.8;
  OutputErrorFitOptions o;
  o.extensions = ModelStructure::Parse("no-springs");
  o.fixed = {"h"};
  o.segment_s = 2.0;
  const OutputErrorFitResult fit = FitOutputError(d, start, State4d::Zero(), o);
  ASSERT_TRUE(fit.status.usable()) << fit.status.message;
  EXPECT_EQ(fit.segments, 10);
  EXPECT_NEAR(fit.segment_s, 2.0, 0.02);
  ASSERT_EQ(fit.records.size(), 1u);
  ASSERT_EQ(fit.records[0].segment_starts.size(), 9u);
  EXPECT_LT(fit.residual_rms_rad, 1e-8);
  EXPECT_NEAR(fit.parameters.Jy / truth.Jy, 1.0, 1e-6);
  EXPECT_NEAR(fit.parameters.Jz / truth.Jz, 1.0, 1e-6);
  EXPECT_NEAR(fit.parameters.k2 / truth.k2, 1.0, 1e-5);
  EXPECT_NEAR(fit.parameters.k4 / truth.k4, 1.0, 1e-5);
  // Every shooting interval's own state is its x(t_begin) on the record's one trajectory:
  // simulated piece by piece from them, the residuals are the fit's.
  const std::vector<double> r =
      OutputErrorResiduals(d, fit.parameters, fit.initial_state, fit.substeps, fit.records[0].segment_starts);
  ASSERT_EQ(r.size(), 2 * d.size());
  double squares = 0.0;
  for (double e : r) squares += e * e;
  EXPECT_NEAR(std::sqrt(squares / static_cast<double>(r.size())), fit.residual_rms_rad, 1e-10);
  // The residual count holds every sample, the unknowns every segment's state.
  EXPECT_EQ(fit.residual_count, 2 * d.size());
  EXPECT_EQ(fit.free_unknowns, 4 + 4 * fit.segments);  // Jy, Jz, k2, k4 and the states
  ASSERT_TRUE(fit.standard_errors.has_value());
  EXPECT_TRUE(std::isfinite((*fit.standard_errors)[1]));
}

// An unmeasured torque (a bias the model does not have) on a spring-free gyroscope: the
// single-shooting simulation drifts away (the angles integrate it twice), the segments
// follow the record and keep the inertias close (30 s at 50 Hz, biases 5e-4 / −7e-4 N·m).
TEST(SegmentedFitTest, FollowsAnUnmeasuredTorqueThatSingleShootingCannot) {
  Parameters truth = SpringFree();
  truth.tau1_bias = 5e-4;  // N·m, not fitted below
  truth.tau2_bias = -7e-4;
  const OutputErrorData d = Simulated(truth, 30.0, 50.0);
  OutputErrorFitOptions o;
  o.extensions = ModelStructure::Parse("no-springs");
  o.fixed = {"h"};
  const Parameters start = SpringFree();
  const OutputErrorFitResult single = FitOutputError(d, start, State4d::Zero(), o);
  o.segment_s = 1.0;
  const OutputErrorFitResult segmented = FitOutputError(d, start, State4d::Zero(), o);
  ASSERT_TRUE(segmented.status.usable()) << segmented.status.message;
  const double single_rms = single.status.usable() ? single.residual_rms_rad : std::numeric_limits<double>::infinity();
  EXPECT_GT(single_rms, 10.0 * segmented.residual_rms_rad);
  // (Seen: residual 1.5e-3 rad against 4.7e-2; Jy −0.8 %, Jz +1.5 % against −9.7 %, +12.8 %.)
  EXPECT_NEAR(segmented.parameters.Jy / truth.Jy, 1.0, 0.03);
  EXPECT_NEAR(segmented.parameters.Jz / truth.Jz, 1.0, 0.03);
  if (single.status.usable()) {
    EXPECT_GT(std::abs(single.parameters.Jz / truth.Jz - 1.0), 2.0 * std::abs(segmented.parameters.Jz / truth.Jz - 1.0));
  }
}

// The same fit twice, with the heap's free lists reordered in between (small blocks the
// size of a segment's state freed in increasing address order come back highest first):
// bit for bit the same estimate. Ceres orders the blocks of an ordering group by address;
// with a separate allocation per block the states' order followed the heap and the
// estimate's last bits with it (a rank-deficient Quanser fit moved with the input file's
// name).
TEST(SegmentedFitTest, TheEstimateDoesNotDependOnTheHeapLayout) {
  Parameters truth = SpringFree();
  truth.tau1_bias = 5e-4;
  truth.tau2_bias = -7e-4;
  const OutputErrorData d = Simulated(truth, 12.0, 50.0);
  OutputErrorFitOptions o;
  o.extensions = ModelStructure::Parse("no-springs");
  o.fixed = {"h"};
  o.segment_s = 1.0;  // 12 records: the Schur solver
  o.max_iterations = 6;
  const OutputErrorFitResult first = FitOutputError(d, SpringFree(), State4d::Zero(), o);
  std::vector<void*> blocks;
  for (int i = 0; i < 256; ++i) blocks.push_back(std::malloc(32));
  std::sort(blocks.begin(), blocks.end());
  for (void* b : blocks) std::free(b);
  const OutputErrorFitResult again = FitOutputError(d, SpringFree(), State4d::Zero(), o);
  ASSERT_TRUE(first.status.usable() && again.status.usable());
  EXPECT_EQ(first.iterations, again.iterations);
  EXPECT_EQ(first.final_cost, again.final_cost);
  EXPECT_EQ(first.parameters.Jy, again.parameters.Jy);
  EXPECT_EQ(first.parameters.Jz, again.parameters.Jz);
  EXPECT_EQ(first.parameters.k2, again.parameters.k2);
  EXPECT_EQ(first.parameters.k4, again.parameters.k4);
}

// A warm start (model selection's next candidate, a refit): a segmented fit restarted from
// its own estimate, its segments from their fitted states (FitRecord::segment_states),
// begins at the cost it ended with — springs at their bound 0 included. From the angles'
// states, or with k1 and k3 lifted off 0, it began 1–2 orders of magnitude higher (Quanser
// NR002: 359 against 0.79), and a candidate's short budget ended it above its parent.
TEST(SegmentedFitTest, AWarmStartBeginsAtTheCostItEndedWith) {
  Parameters truth = SpringFree();
  truth.tau1_bias = 5e-4;  // the drift a spring-free gimbal cannot follow in one piece
  truth.tau2_bias = -7e-4;
  const OutputErrorData d = Simulated(truth, 12.0, 50.0);
  OutputErrorFitOptions o;
  o.fixed = {"h"};  // springs fitted: k1, k3 end at (or near) their bound 0
  o.segment_s = 2.0;
  o.max_iterations = 10;
  o.compute_uncertainty = false;
  Parameters start = SpringFree();
  start.k1 = 0.0;
  start.k3 = 0.0;
  const OutputErrorFitResult first = FitOutputError(d, start, State4d::Zero(), o);
  ASSERT_TRUE(first.status.usable()) << first.status.message;
  ASSERT_EQ(first.records.size(), 1u);
  ASSERT_EQ(first.records[0].segment_starts.size(), 5u);
  Parameters from = first.parameters;
  from.k1 = 0.0;  // at the bound, as a fit leaves it
  const std::vector<double> r =
      OutputErrorResiduals(d, from, first.initial_state, first.substeps, first.records[0].segment_starts);
  double half_squares = 0.0;
  for (double e : r) half_squares += 0.5 * e * e;
  o.substeps = first.substeps;
  const OutputErrorFitResult warm = FitOutputError(d, from, first.initial_state, o, first.records[0].segment_starts);
  ASSERT_TRUE(warm.status.usable()) << warm.status.message;
  EXPECT_NEAR(warm.initial_cost / half_squares, 1.0, 1e-9);
  EXPECT_LE(warm.final_cost, warm.initial_cost);
  const OutputErrorFitResult cold = FitOutputError(d, from, first.initial_state, o);
  EXPECT_GT(cold.initial_cost, 2.0 * half_squares);  // the states from the angles
}

TEST(SegmentedFitTest, OptionsRefuseANegativeLength) {
  OutputErrorFitOptions o;
  o.segment_s = -1.0;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("segment_s"), std::string::npos);
}

}  // namespace
}  // namespace hosmid
