#include "core/noise.h"

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

namespace hosmid {
namespace {

TEST(NoiseTest, GaussianNoiseIsReproducibleAndHasTheRequestedSigma) {
  std::vector<double> a(20000, 1.0), b(20000, 1.0);
  std::mt19937_64 g1(5), g2(5);
  AddGaussianNoise(2e-6, &g1, &a);
  AddGaussianNoise(2e-6, &g2, &b);
  EXPECT_EQ(a, b);
  double sum = 0.0, sum2 = 0.0;
  for (double v : a) {
    sum += v - 1.0;
    sum2 += (v - 1.0) * (v - 1.0);
  }
  const double n = static_cast<double>(a.size());
  EXPECT_NEAR(std::sqrt(sum2 / n), 2e-6, 0.04e-6);  // ±2%, ~4 standard errors
  EXPECT_NEAR(sum / n, 0.0, 4.0 * 2e-6 / std::sqrt(n));
  std::mt19937_64 g3(6);
  std::vector<double> c(20000, 1.0);
  AddGaussianNoise(2e-6, &g3, &c);
  EXPECT_NE(a, c);
}

TEST(NoiseTest, ZeroSigmaLeavesDataAndGeneratorUntouched) {
  std::vector<double> a = {1.0, 2.0};
  std::mt19937_64 g(9), reference(9);
  AddGaussianNoise(0.0, &g, &a);
  EXPECT_EQ(a, (std::vector<double>{1.0, 2.0}));
  EXPECT_EQ(g(), reference());
  EXPECT_THROW(AddGaussianNoise(-1.0, &g, &a), std::invalid_argument);
  EXPECT_THROW(AddGaussianNoise(std::nan(""), &g, &a), std::invalid_argument);
}

TEST(NoiseTest, QuantizeRoundsToTheNearestStep) {
  std::vector<double> a = {0.26, -0.26, 0.24, 0.0, 1.49};
  Quantize(0.5, &a);
  EXPECT_EQ(a, (std::vector<double>{0.5, -0.5, 0.0, 0.0, 1.5}));
  std::vector<double> b = {0.123};
  Quantize(0.0, &b);
  EXPECT_EQ(b[0], 0.123);
  EXPECT_THROW(Quantize(-0.1, &b), std::invalid_argument);
}

}  // namespace
}  // namespace hosmid
