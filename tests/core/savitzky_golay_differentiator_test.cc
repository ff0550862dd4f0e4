// The Savitzky–Golay baseline (core/savitzky_golay_differentiator.h) and its automatic
// window (core/savitzky_golay.h).

#include "core/savitzky_golay_differentiator.h"

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "core/savitzky_golay.h"

namespace hosmid {
namespace {

std::vector<double> SampledSine(double tau, std::size_t n, double omega) {
  std::vector<double> f(n);
  for (std::size_t k = 0; k < n; ++k) f[k] = std::sin(omega * static_cast<double>(k) * tau);
  return f;
}

TEST(BaselineDifferentiatorTest, SavitzkyGolayExactOnPolynomialsIncludingTheEnds) {
  const SavitzkyGolayDifferentiator d(SavitzkyGolayOptions{.window = 11, .polynomial_order = 4});
  const double tau = 0.01;
  auto f = [](double t) { return 1 + t - 2 * t * t + 0.5 * std::pow(t, 3) - std::pow(t, 4); };
  std::vector<double> samples(80);
  for (std::size_t k = 0; k < samples.size(); ++k) samples[k] = f(static_cast<double>(k) * tau);
  const auto e = d.Differentiate(samples, tau);
  for (std::size_t k = 0; k < 80; ++k) {
    const double t = static_cast<double>(k) * tau;
    EXPECT_NEAR(e.value[k], f(t), 1e-12);
    EXPECT_NEAR(e.first[k], 1 - 4 * t + 1.5 * t * t - 4 * std::pow(t, 3), 1e-9);
    EXPECT_NEAR(e.second[k], -4 + 3 * t - 12 * t * t, 1e-6);
  }
  EXPECT_EQ(e.valid_begin, 5u);
  EXPECT_EQ(e.half_width, 5);
}

TEST(BaselineDifferentiatorTest, AutomaticSavitzkyGolayWindowGrowsWithNoise) {
  const double tau = 1e-3;
  std::vector<double> clean = SampledSine(tau, 6000, 3.0);
  std::vector<double> noisy = clean;
  std::mt19937_64 generator(5);
  std::normal_distribution<double> noise(0.0, 1e-4);
  for (double& v : noisy) v += noise(generator);
  const int clean_half = AutomaticSavitzkyGolayHalfWidth(clean, tau, 4);
  const int noisy_half = AutomaticSavitzkyGolayHalfWidth(noisy, tau, 4);
  EXPECT_LT(clean_half, 10);
  EXPECT_GT(noisy_half, 5 * clean_half);
  EXPECT_NEAR(EstimateNoiseSigma(noisy), 1e-4, 1e-5);
}

TEST(BaselineDifferentiatorTest, SavitzkyGolayAutomaticWindowIsReportedAndBoundsTheValidWindow) {
  SavitzkyGolayOptions o;  // window 0 = automatic, polynomial order 4
  const SavitzkyGolayDifferentiator d(o);
  EXPECT_EQ(d.Describe(), "savitzky-golay order 4 window auto");
  // The bias term bounds f^(6) (p + 2), which needs 4 (6 + 4) samples, plus one.
  EXPECT_EQ(d.MinimumSamples(), 41u);
  const double tau = 1e-3;
  EXPECT_THROW(d.Differentiate(SampledSine(tau, 40, 3.0), tau), std::invalid_argument);
  const std::vector<double> f = SampledSine(tau, 3000, 3.0);
  const auto e = d.Differentiate(f, tau);
  EXPECT_EQ(e.half_width, AutomaticSavitzkyGolayHalfWidth(f, tau, 4));
  EXPECT_EQ(e.valid_begin, static_cast<std::size_t>(e.half_width));
  EXPECT_EQ(e.valid_end, f.size() - static_cast<std::size_t>(e.half_width));
  o.window = 21;
  EXPECT_EQ(SavitzkyGolayDifferentiator(o).Describe(), "savitzky-golay order 4 window 21");
  EXPECT_EQ(SavitzkyGolayDifferentiator(o).MinimumSamples(), 21u);
}

}  // namespace
}  // namespace hosmid
