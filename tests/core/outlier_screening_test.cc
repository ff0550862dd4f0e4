#include "core/outlier_screening.h"

#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace hosmid {
namespace {

// A smooth, well-sampled signal (3 kHz) with white noise and spikes at known samples.
std::vector<double> Signal(std::size_t n, double sigma, std::uint64_t seed) {
  std::mt19937_64 generator(seed);
  std::normal_distribution<double> noise(0.0, sigma);
  std::vector<double> y(n);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) / 3000.0;
    y[k] = 0.01 * std::sin(2.0 * M_PI * 0.7 * t) + 2e-4 * std::sin(2.0 * M_PI * 88.0 * t) + noise(generator);
  }
  return y;
}

TEST(OutlierScreeningTest, FindsEverySpikeAndOnlyThem) {
  std::vector<double> y = Signal(30000, 1e-6, 3);
  const std::vector<double> clean = y;
  std::vector<std::size_t> spikes;
  std::mt19937_64 generator(11);
  std::uniform_int_distribution<std::size_t> where(0, y.size() - 1);
  while (spikes.size() < 30) {
    const std::size_t k = where(generator);
    if (std::find(spikes.begin(), spikes.end(), k) != spikes.end()) continue;
    spikes.push_back(k);
    y[k] += (spikes.size() % 2 == 0 ? 2e-4 : -2e-4);
  }
  std::sort(spikes.begin(), spikes.end());
  const SpikeScreen s = ScreenSpikes(y);
  EXPECT_EQ(s.indices, spikes);
  EXPECT_NEAR(s.noise_sigma, 1e-6, 1e-7);
  for (std::size_t k : spikes) EXPECT_NEAR(s.cleaned[k], clean[k], 1e-5) << k;
}

TEST(OutlierScreeningTest, CleanGaussianAndQuantizedRecordsHaveNoGlitches) {
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    EXPECT_TRUE(ScreenSpikes(Signal(30000, 1e-6, seed)).indices.empty()) << seed;
  }
  // 16384 counts per turn: the quantization is the noise.
  const double q = 2.0 * M_PI / 16384.0;
  std::vector<double> y = Signal(30000, 0.0, 1);
  for (double& v : y) v = 10.0 * v;  // swings of 0.1 rad
  for (double& v : y) v = q * std::round(v / q);
  EXPECT_TRUE(ScreenSpikes(y).indices.empty());
  // A record at rest, quantized: not a glitch either.
  std::vector<double> rest(3000, 3.0 * q);
  rest[1500] = 4.0 * q;
  rest[1501] = 4.0 * q;
  EXPECT_TRUE(ScreenSpikes(rest).indices.empty());
}

TEST(OutlierScreeningTest, ScreensBothChannelsOfARecording) {
  Recording r;
  const std::size_t n = 3000;
  r.theta = Signal(n, 1e-6, 1);
  r.psi = Signal(n, 1e-6, 2);
  for (std::size_t k = 0; k < n; ++k) {
    r.t.push_back(static_cast<double>(k) / 3000.0);
    r.tau1.push_back(0.0);
    r.tau2.push_back(0.0);
  }
  r.theta[100] += 1e-4;
  r.psi[100] -= 1e-4;
  r.psi[2000] += 1e-4;
  const OutlierReport report = ScreenRecording(&r);
  EXPECT_EQ(report.theta, (std::vector<std::size_t>{100}));
  EXPECT_EQ(report.psi, (std::vector<std::size_t>{100, 2000}));
  EXPECT_EQ(report.samples, (std::vector<std::size_t>{100, 2000}));
  EXPECT_LT(std::abs(r.psi[2000] - Signal(n, 1e-6, 2)[2000]), 1e-5);
}

// The step of an encoder's grid, also with a few samples off it (missed samples bridged
// by interpolation, a glitch replaced): their stray small steps are not the grid's.
TEST(QuantizationStepTest, FindsTheGridStepDespiteAFewSamplesOffIt) {
  constexpr double kQuantum = 9.587379924285257e-05;  // 16 bits per revolution
  std::vector<double> y(4000);
  for (std::size_t k = 0; k < y.size(); ++k) {
    y[k] = kQuantum * std::round(0.01 * std::sin(0.003 * static_cast<double>(k)) / kQuantum);
  }
  EXPECT_NEAR(QuantizationStep(y), kQuantum, 1e-12 * kQuantum);
  for (std::size_t k = 100; k < y.size(); k += 400) y[k] = 0.5 * (y[k - 1] + y[k + 1]) + 1e-7 * static_cast<double>(k % 7 + 1);
  EXPECT_NEAR(QuantizationStep(y), kQuantum, 1e-9 * kQuantum);
  // Mostly at rest (a few steps between long level stretches, as a closed loop holding
  // its references), with samples a few ulps off their level where missed samples were
  // interpolated: those are no steps.
  constexpr double kDegreeStep = 0.09 * 3.141592653589793 / 180.0;
  std::vector<double> rest(4000);
  for (std::size_t k = 0; k < rest.size(); ++k) rest[k] = kDegreeStep * static_cast<double>(k / 500 + 3);
  for (std::size_t k = 50; k < rest.size(); k += 97) rest[k] = std::nextafter(rest[k], 1.0);
  EXPECT_NEAR(QuantizationStep(rest), kDegreeStep, 1e-9 * kDegreeStep);
  // A record that is not quantized.
  std::vector<double> smooth(4000);
  for (std::size_t k = 0; k < smooth.size(); ++k) smooth[k] = 0.01 * std::sin(0.003 * static_cast<double>(k));
  EXPECT_EQ(QuantizationStep(smooth), 0.0);
}

}  // namespace
// A quantized angle that barely moves reads one or two counts: its 6th differences see
// almost nothing, its noise is still at least the quantization's q/√12.
TEST(AngleNoiseSigmaTest, AQuantizedAngleAtRestHasTheQuantizationsNoise) {
  const double q = 2.0 * M_PI / 4096.0;
  std::vector<double> y(2000, 0.0);
  for (std::size_t k = 0; k < y.size(); ++k) y[k] = q * std::round(1e-3 * std::sin(1e-3 * static_cast<double>(k)) / q);
  for (std::size_t k = 500; k < 1500; ++k) y[k] += q;  // one step up and back
  EXPECT_NEAR(AngleNoiseSigma(y), q / std::sqrt(12.0), 1e-6 * q);
  // Gaussian noise above the quantization: its own σ.
  std::mt19937_64 generator(3);
  std::normal_distribution<double> normal(0.0, 1e-3);
  for (double& v : y) v = normal(generator);
  EXPECT_NEAR(AngleNoiseSigma(y), 1e-3, 0.1e-3);
}

}  // namespace hosmid
