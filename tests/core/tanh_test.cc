// core/tanh.h against libm: within 2 ulp over ±30 (both branches and the switch between
// them at 0.625), odd, exact at 0, ±1 from 22 on, NaN for NaN; a dual number gets the
// double path's value and the derivative (1 − tanh²) v.

#include "core/tanh.h"

#include <cmath>
#include <cstdint>
#include <limits>

#include <gtest/gtest.h>
#include <Eigen/Core>

#include "tests/support/ulps.h"

namespace hosmid {
namespace {

using testing::Dual;
using testing::Ulps;

double WorstUlps(double lo, double hi, int samples, std::uint32_t seed) {
  return testing::WorstOverUniform(lo, hi, samples, seed, [](double x) { return Ulps(Tanh(x), std::tanh(x)); });
}

TEST(TanhTest, WithinTwoUlpsOfLibm) {
  EXPECT_LE(WorstUlps(-0.625, 0.625, 200000, 1), 2.0);
  EXPECT_LE(WorstUlps(0.5, 0.75, 200000, 2), 2.0);
  EXPECT_LE(WorstUlps(-30.0, 30.0, 200000, 3), 2.0);
  // Tiny arguments: x itself below 2^-27, within an ulp of libm above.
  for (double x = 1e-300; x < 1e-2; x *= 3.0) EXPECT_LE(Ulps(Tanh(x), std::tanh(x)), 1.0) << x;
  EXPECT_EQ(Tanh(1e-10), 1e-10);
}

TEST(TanhTest, OddExactAtZeroSaturatedBeyond) {
  EXPECT_EQ(Tanh(0.0), 0.0);
  EXPECT_TRUE(std::signbit(Tanh(-0.0)));
  for (double x : {1e-5, 0.3, 0.625, 0.7, 3.1, 21.9}) EXPECT_EQ(Tanh(-x), -Tanh(x)) << x;
  for (double x : {22.0, 40.0, 1e300, std::numeric_limits<double>::infinity()}) {
    EXPECT_EQ(Tanh(x), 1.0) << x;
    EXPECT_EQ(Tanh(-x), -1.0) << x;
  }
  EXPECT_TRUE(std::isnan(Tanh(std::numeric_limits<double>::quiet_NaN())));
}

TEST(TanhTest, DualNumbersTakeTheDoublePathAndTheChainRule) {
  for (double value : {0.2, -1.7}) {
    const Dual t = Tanh(Dual(value, Eigen::Vector2d(2.0, -0.5)));
    const double d = Tanh(value);
    EXPECT_EQ(t.a, d);
    EXPECT_EQ(t.v, Eigen::Vector2d((1.0 - d * d) * 2.0, (1.0 - d * d) * -0.5));
  }
}

}  // namespace
}  // namespace hosmid
