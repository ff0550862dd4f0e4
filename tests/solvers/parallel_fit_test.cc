// Both cores in the output-error fit (docs/architecture.md, "Threads and remembered
// answers"): the sensitivity pass shared between two threads is the one-thread pass bit for
// bit (extensions and the predictor's columns included), and so are its chunks; a multiple-shooting fit, whose
// segments Ceres evaluates side by side, lands where one thread does (Ceres sums the
// segments' costs and gradients per thread: the last bits may differ, so within 1e-10
// relative and 1e-6 standard errors); the remembered residuals are the computed ones.

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "core/excitation.h"
#include "core/parameters.h"
#include "core/zoh_integrator.h"
#include "solvers/output_error_fit.h"
#include "solvers/output_sensitivities.h"
#include "solvers/simulator.h"
#include "tests/support/threads_variable.h"

namespace hosmid {
namespace {

using testing::ThreadsVariable;

// A gyroscope with every actuator and sensor group on, under the multisine: 2 s at 500 Hz.
struct Problem {
  ModelParameters<double> model;
  std::vector<double> t;
  std::vector<Eigen::Vector2d> torque;
  std::vector<double> measured;
  SensitivityLayout layout;
};

Problem Extended() {
  Parameters p = Parameters::Paper();
  p.theta_offset = 2e-4;
  p.psi_offset = -1e-4;
  p.coulomb1 = 1e-4;
  p.coulomb2 = 2e-4;
  p.input_delay = -3e-4;
  p.tau1_gain = 1.1;
  p.tau2_gain = 0.9;
  p.tau1_limit = 5e-3;
  p.tau2_limit = 4e-3;
  Problem r;
  r.model = ToModel(p);
  r.t = UniformTimeGrid(2.0, 500.0);
  const TorqueProfile u = MultisineExcitation(r.t);
  for (std::size_t k = 0; k < r.t.size(); ++k) {
    r.torque.push_back({u.tau1[k], u.tau2[k]});
    r.measured.insert(r.measured.end(), {1e-4 * std::sin(0.3 * static_cast<double>(k)), 0.0});
  }
  r.layout.extensions = ModelStructure::Parse("offsets,friction,delay,gain,saturation");
  return r;
}

// The pass with `threads` worker threads: [outputs | jacobian] of each sample.
std::vector<double> Pass(const Problem& p, const SensitivityLayout& layout, const PredictorInput* predictor,
                         const char* threads) {
  ThreadsVariable v(threads);
  const std::size_t rows = 2 * p.t.size();
  std::vector<double> out(rows * (1 + static_cast<std::size_t>(layout.size())));
  EXPECT_TRUE(ComputeOutputSensitivities(p.model, State4d(1e-3, 0.0, -2e-3, 1e-2), p.t, p.torque, 2, layout,
                                         out.data(), out.data() + rows, predictor));
  return out;
}

TEST(ParallelSensitivitiesTest, TwoThreadsAreOneThreadBitForBit) {
  const Problem p = Extended();
  ASSERT_GE(p.layout.size(), 2 * kMinSplitColumns);  // halves of 10 and 9 columns
  EXPECT_EQ(Pass(p, p.layout, nullptr, "2"), Pass(p, p.layout, nullptr, "1"));
  // The predictor, its two intensity columns fitted.
  SensitivityLayout with_q = p.layout;
  with_q.with_disturbance = true;
  PredictorInput predictor;
  predictor.measured = p.measured.data();
  predictor.sample_time_s = p.t[1] - p.t[0];
  predictor.disturbance = 1e-2 * DefaultDisturbanceStart(p.model, predictor.sample_time_s);
  const std::vector<double> two = Pass(p, with_q, &predictor, "2");
  EXPECT_EQ(two, Pass(p, with_q, &predictor, "1"));
  // And both are the streamed pass's rows.
  std::vector<double> streamed;
  ThreadsVariable one("1");
  ASSERT_TRUE(StreamOutputSensitivities(
      p.model, State4d(1e-3, 0.0, -2e-3, 1e-2), p.t, p.torque, 2, with_q,
      [&](std::size_t, double theta, double psi, const double* dtheta, const double* dpsi) {
        streamed.insert(streamed.end(), dtheta, dtheta + with_q.size());
        streamed.insert(streamed.end(), dpsi, dpsi + with_q.size());
        (void)theta;
        (void)psi;
      },
      &predictor));
  EXPECT_EQ(std::vector<double>(two.begin() + static_cast<std::ptrdiff_t>(2 * p.t.size()), two.end()), streamed);
}

// The chunked pass (the fit's): chunks in order, covering the record once, their rows the
// array pass's bit for bit, on one thread and on two, whether or not the record ends on a
// chunk's end.
TEST(ParallelSensitivitiesTest, ChunksArriveInOrderAndAreTheArrayPassBitForBit) {
  Problem p = Extended();
  const std::size_t width = static_cast<std::size_t>(p.layout.size());
  for (std::size_t samples : {p.t.size(), kSensitivityChunkSamples}) {
    ASSERT_LE(samples, p.t.size());
    p.t.resize(samples);
    p.torque.resize(samples);
    const std::vector<double> reference = Pass(p, p.layout, nullptr, "1");
    for (const char* threads : {"1", "2"}) {
      SCOPED_TRACE(threads);
      ThreadsVariable v(threads);
      std::vector<double> outputs, rows;
      std::size_t next = 0;
      ASSERT_TRUE(ChunkOutputSensitivities(
          p.model, State4d(1e-3, 0.0, -2e-3, 1e-2), p.t, p.torque, 2, p.layout,
          [&](std::size_t first, std::size_t count, const double* o, const double* r) {
            EXPECT_EQ(first, next);
            EXPECT_LE(count, kSensitivityChunkSamples);
            next = first + count;
            outputs.insert(outputs.end(), o, o + 2 * count);
            rows.insert(rows.end(), r, r + 2 * count * width);
          }));
      EXPECT_EQ(next, samples);
      outputs.insert(outputs.end(), rows.begin(), rows.end());
      EXPECT_EQ(outputs, reference);
    }
  }
}

// The split pass gives the same rows on every call (no race between the halves), short
// records (one partial chunk) and long ones alike.
TEST(ParallelSensitivitiesTest, TheSplitPassIsTheSameOnEveryCall) {
  Problem p = Extended();
  for (std::size_t samples : {std::size_t{100}, p.t.size()}) {
    Problem q = p;
    q.t.resize(samples);
    q.torque.resize(samples);
    const std::vector<double> first = Pass(q, q.layout, nullptr, "2");
    for (int i = 0; i < 20; ++i) ASSERT_EQ(Pass(q, q.layout, nullptr, "2"), first) << samples << " samples, call " << i;
    EXPECT_EQ(Pass(q, q.layout, nullptr, "1"), first);
  }
}

// A model that diverges ends the pass on both threads (neither waits for the other at a
// chunk's end) and reports it.
TEST(ParallelSensitivitiesTest, ADivergingPassEndsOnBothThreads) {
  Problem p = Extended();
  p.model.k1 = -1e4;  // a spring pushing away: exponential growth until overflow
  p.model.k3 = -1e4;
  for (const char* threads : {"1", "2"}) {
    SCOPED_TRACE(threads);
    ThreadsVariable v(threads);
    std::size_t seen = 0;
    EXPECT_FALSE(ChunkOutputSensitivities(p.model, State4d(1e-3, 0.0, -2e-3, 1e-2), p.t, p.torque, 1, p.layout,
                                          [&](std::size_t, std::size_t count, const double*, const double*) {
                                            seen += count;
                                          }));
    EXPECT_LT(seen, p.t.size());
  }
}

TEST(ParallelFitTest, SegmentedFitOnTwoThreadsLandsWhereOneDoes) {
  const Parameters truth{0.116, 0.0037, 0.0229, 0.0, 0.01, 0.0, 0.02, std::nullopt};
  SimulationOptions so;
  so.noise_sigma_rad = 1e-4;
  so.seed = 5;
  const OutputErrorData d =
      OutputErrorDataOf(Simulate(truth, MultisineExcitation(UniformTimeGrid(20.0, 50.0)), so).recording);
  Parameters start = truth;
  start.Jy *= 1.05;
  start.Jz *= 0.95;
  OutputErrorFitOptions o;
  o.extensions = ModelStructure::Parse("no-springs");
  o.fixed = {"h"};
  o.segment_s = 2.0;
  auto fit = [&](const char* threads) {
    ThreadsVariable v(threads);
    return FitOutputError(d, start, State4d::Zero(), o);
  };
  const OutputErrorFitResult one = fit("1"), two = fit("2");
  ASSERT_TRUE(one.status.usable() && two.status.usable());
  ASSERT_TRUE(one.standard_errors && two.standard_errors);
  const ParameterVector a = ToVector(one.parameters), b = ToVector(two.parameters);
  int compared = 0;
  for (int i = 0; i < 7; ++i) {
    if (a[i] == 0.0 || !std::isfinite((*one.standard_errors)[i])) continue;  // h fixed, no springs
    ++compared;
    EXPECT_NEAR(b[i] / a[i], 1.0, 1e-10) << i;
    EXPECT_LE(std::abs(b[i] - a[i]), 1e-6 * (*one.standard_errors)[i]) << i;
  }
  EXPECT_EQ(compared, 4);  // Jy, Jz, k2, k4
  EXPECT_NEAR(two.residual_rms_rad / one.residual_rms_rad, 1.0, 1e-10);
  EXPECT_EQ(two.segments, one.segments);
}

TEST(ParallelFitTest, RememberedResidualsAreTheComputedOnes) {
  const Parameters p = Parameters::Paper();
  OutputErrorData d = OutputErrorDataOf(Simulate(p, MultisineExcitation(UniformTimeGrid(1.0, 3000.0))).recording);
  const std::vector<double> first = OutputErrorResiduals(d, p, State4d::Zero(), 3);
  EXPECT_EQ(OutputErrorResiduals(d, p, State4d::Zero(), 3), first);
  // A changed angle, x0 or parameter is another question.
  d.theta_measured[100] += 1e-3;
  const std::vector<double> changed = OutputErrorResiduals(d, p, State4d::Zero(), 3);
  EXPECT_NEAR(first[200] - changed[200], 1e-3, 1e-15);
  EXPECT_NE(OutputErrorResiduals(d, p, State4d(1e-4, 0, 0, 0), 3)[2], changed[2]);
  Parameters q = p;
  q.Jy *= 1.01;
  EXPECT_NE(OutputErrorResiduals(d, q, State4d::Zero(), 3)[2000], changed[2000]);
  // Automatic substeps ask the same question as their count.
  EXPECT_EQ(OutputErrorResiduals(d, p, State4d::Zero(), 0),
            OutputErrorResiduals(d, p, State4d::Zero(), AccurateSubsteps(p, State4d::Zero(), d.t, d.torque)));
}

}  // namespace
}  // namespace hosmid
