// Tests of the tuned Kalman filter and RTS smoother (core/kalman_tuning.h): per channel
// and per derivative within 10 % of the best candidate by the truth, over the window they
// score, on simulated records of two gyroscopes, and no worse than the process-noise grid
// the filter's tuning replaces (order best's former Kalman candidates); exact on
// polynomials; deterministic; bad input.

#include "core/kalman_tuning.h"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "core/differentiator_options.h"
#include "core/rts_smoother.h"
#include "tests/support/differentiator_records.h"

namespace hosmid {
namespace {

using testing::AnotherGyroscope;
using testing::SimulatedMultisine;

// Relative truth error over the window the tunings score (the middle 80 %).
double Error(const std::vector<double>& estimate, const SimulationResult& truth, int channel,
             int derivative) {
  return testing::RelativeTruthError(estimate, truth, channel, derivative,
                                     testing::MiddleEightyPercent(truth));
}

TEST(TuneKalmanFilterTest, EachDerivativeWithinTenPercentOfItsBestCandidateByTheTruth) {
  struct Case {
    const char* name;
    SimulationResult record;
  };
  const State4d moving(1e-3, 8e-3, -2e-3, -6e-3);
  const Case cases[] = {
      {"paper 3 kHz 1e-6", SimulatedMultisine(Parameters::Paper(), 5, 3000, 1e-6, 31, State4d::Zero())},
      {"another 2 kHz 1e-5", SimulatedMultisine(AnotherGyroscope(), 5, 2000, 1e-5, 32, moving)},
      {"another 2 kHz 1e-6", SimulatedMultisine(AnotherGyroscope(), 5, 2000, 1e-6, 33, moving)},
  };
  for (const Case& c : cases) {
    const double tau = c.record.recording.sample_time_s();
    for (int channel = 0; channel < 2; ++channel) {
      const std::vector<double>& f = channel == 0 ? c.record.recording.theta : c.record.recording.psi;
      RtsSmootherResult tuned;
      const KalmanTuning tuning = TuneKalmanFilter(f, tau, &tuned);
      ASSERT_EQ(tuning.candidates.size(), 28u);  // 2 × 10 octaves + 2 × 4 refinements
      // The best of the candidates it tried, by the truth, per derivative.
      double lowest[2] = {std::numeric_limits<double>::infinity(),
                          std::numeric_limits<double>::infinity()};
      for (const KalmanCandidate& k : tuning.candidates) {
        const RtsSmootherResult r = KalmanFilterAtRatio(f, tau, k.setting.model_order,
                                                        k.setting.NoiseRatio());
        lowest[0] = std::min(lowest[0], Error(r.first, c.record, channel, 1));
        lowest[1] = std::min(lowest[1], Error(r.second, c.record, channel, 2));
      }
      const double chosen[2] = {Error(tuned.first, c.record, channel, 1),
                                Error(tuned.second, c.record, channel, 2)};
      // The process-noise grid of order best before the tuning: m = 3, 4 at q = 10^e B²τ,
      // e = −4 … 3, one setting for both derivatives.
      double grid[2] = {std::numeric_limits<double>::infinity(),
                        std::numeric_limits<double>::infinity()};
      double grid_geometric = std::numeric_limits<double>::infinity();
      for (int m : {3, 4}) {
        for (int e = -4; e <= 3; ++e) {
          const RtsSmootherResult r = KalmanFilterEstimate(f, tau, m, std::pow(10.0, e));
          const double d1 = Error(r.first, c.record, channel, 1);
          const double d2 = Error(r.second, c.record, channel, 2);
          grid[0] = std::min(grid[0], d1);
          grid[1] = std::min(grid[1], d2);
          grid_geometric = std::min(grid_geometric, std::sqrt(d1 * d2));
        }
      }
      std::cout << "  " << c.name << " channel " << channel << ": " << tuning.Describe()
                << "; truth errors rate " << chosen[0] << " (best candidate " << lowest[0]
                << ", best of the old grid " << grid[0] << "), acceleration " << chosen[1]
                << " (" << lowest[1] << ", " << grid[1] << ")\n";
      EXPECT_LE(chosen[0], 1.1 * lowest[0]) << c.name << " channel " << channel;
      EXPECT_LE(chosen[1], 1.1 * lowest[1]) << c.name << " channel " << channel;
      // No worse than the old grid's best single setting chosen with the truth.
      EXPECT_LE(std::sqrt(chosen[0] * chosen[1]), 1.05 * grid_geometric) << c.name;
    }
  }
}

TEST(TuneRtsSmootherTest, RatesWithinTenPercentOfTheBestCandidateByTheTruth) {
  const State4d moving(1e-3, 8e-3, -2e-3, -6e-3);
  const SimulationResult records[] = {
      SimulatedMultisine(Parameters::Paper(), 5, 3000, 1e-6, 31, State4d::Zero()),
      SimulatedMultisine(AnotherGyroscope(), 5, 2000, 1e-6, 33, moving)};
  for (const SimulationResult& s : records) {
    const double tau = s.recording.sample_time_s();
    for (int channel = 0; channel < 2; ++channel) {
      const std::vector<double>& f = channel == 0 ? s.recording.theta : s.recording.psi;
      RtsSmootherResult tuned;
      const RtsTuning tuning = TuneRtsSmoother(f, tau, &tuned);
      ASSERT_EQ(tuning.candidates.size(), 22u);  // 2 × 5 (every other octave) + 2 × 6 refinements
      double lowest = std::numeric_limits<double>::infinity();
      for (const auto& [setting, residual] : tuning.candidates) {
        lowest = std::min(lowest, Error(RtsSmoothAtRatio(f, tau, setting.model_order,
                                                         setting.NoiseRatio()).first,
                                        s, channel, 1));
      }
      const double chosen = Error(tuned.first, s, channel, 1);
      const double untuned = Error(RtsSmooth(f, tau, kDefaultRtsModelOrder).first, s, channel, 1);
      std::cout << "  channel " << channel << ": " << tuning.Describe() << ", rate truth error "
                << chosen << " (best candidate " << lowest << ", untuned " << untuned << ")\n";
      EXPECT_LE(chosen, 1.1 * lowest);
      EXPECT_LE(chosen, untuned);
    }
  }
}

TEST(TuneKalmanFilterTest, ReproducesAPolynomialOfTheModelDegreeExactly) {
  // Every candidate reproduces a cubic (degree ≤ m) exactly, so the tuned output does too.
  const double tau = 1e-3;
  std::vector<double> f(600);
  for (std::size_t k = 0; k < f.size(); ++k) {
    const double t = static_cast<double>(k) * tau;
    f[k] = 0.1 + 0.3 * t - 0.2 * t * t + 0.05 * t * t * t;
  }
  RtsSmootherResult r;
  TuneKalmanFilter(f, tau, &r);
  for (std::size_t k = 100; k < f.size(); ++k) {
    const double t = static_cast<double>(k) * tau;
    ASSERT_NEAR(r.first[k], 0.3 - 0.4 * t + 0.15 * t * t, 1e-7) << k;
    ASSERT_NEAR(r.second[k], -0.4 + 0.3 * t, 1e-4) << k;
  }
}

TEST(TuneKalmanFilterTest, IsDeterministicAndRejectsShortRecords) {
  const SimulationResult s = SimulatedMultisine(Parameters::Paper(), 1, 3000, 1e-6, 34, State4d::Zero());
  const double tau = s.recording.sample_time_s();
  RtsSmootherResult a, b;
  const KalmanTuning first = TuneKalmanFilter(s.recording.theta, tau, &a);
  const KalmanTuning again = TuneKalmanFilter(s.recording.theta, tau, &b);
  EXPECT_EQ(first.Describe(), again.Describe());
  EXPECT_EQ(a.first, b.first);
  EXPECT_EQ(a.second, b.second);
  const std::vector<double> few(KalmanTuningMinimumSamples() - 1, 0.0);
  EXPECT_THROW(TuneKalmanFilter(few, tau), std::invalid_argument);
  EXPECT_THROW(KalmanFilterAtRatio(s.recording.theta, tau, 3, 0.0), std::invalid_argument);
  EXPECT_THROW(KalmanFilterAtRatio(s.recording.theta, tau, 6, 1e-6), std::invalid_argument);
}

}  // namespace
}  // namespace hosmid
