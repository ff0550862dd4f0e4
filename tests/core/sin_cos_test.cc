// core/sin_cos.h against libm: within 1 ulp on [−π/4, π/4] (the kernels alone), 2 ulp
// over ±1e5 rad (the reduction too), exact at 0, odd and even, libm's own beyond the
// reduction's limit and for non-finite arguments; a dual number gets the double path's
// values and the chain rule's derivatives.

#include "core/sin_cos.h"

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
  return testing::WorstOverUniform(lo, hi, samples, seed, [](double x) {
    double s = 0.0, c = 0.0;
    SinCos(x, &s, &c);
    // Near a zero of sin or cos an ulp of the result is tiny against the argument's own
    // rounding: compare there in absolute terms (≤ 2^-60 of the argument's scale).
    const double rs = std::sin(x), rc = std::cos(x);
    return std::max(std::fabs(rs) > 1e-3 ? Ulps(s, rs) : std::fabs(s - rs) / 0x1p-60,
                    std::fabs(rc) > 1e-3 ? Ulps(c, rc) : std::fabs(c - rc) / 0x1p-60);
  });
}

TEST(SinCosTest, WithinAnUlpOfLibmOnTheKernelsRange) {
  EXPECT_LE(WorstUlps(-0.78539816339744830962, 0.78539816339744830962, 200000, 1), 1.0);
}

TEST(SinCosTest, WithinTwoUlpsOfLibmAfterTheReduction) {
  EXPECT_LE(WorstUlps(-8.0, 8.0, 200000, 2), 2.0);
  EXPECT_LE(WorstUlps(-1e5, 1e5, 200000, 3), 2.0);
}

TEST(SinCosTest, ExactAtZeroOddAndEvenLibmBeyond) {
  double s = 1.0, c = 0.0;
  SinCos(0.0, &s, &c);
  EXPECT_EQ(s, 0.0);
  EXPECT_EQ(c, 1.0);
  for (double x : {0.3, 1.2, 2.9, 77.7, 12345.6}) {
    double s1, c1, s2, c2;
    SinCos(x, &s1, &c1);
    SinCos(-x, &s2, &c2);
    EXPECT_EQ(s2, -s1) << x;
    EXPECT_EQ(c2, c1) << x;
  }
  for (double x : {2e5, -3e7, 1e300}) {
    double sx, cx;
    SinCos(x, &sx, &cx);
    EXPECT_EQ(sx, std::sin(x));
    EXPECT_EQ(cx, std::cos(x));
  }
  double sn, cn;
  SinCos(std::numeric_limits<double>::quiet_NaN(), &sn, &cn);
  EXPECT_TRUE(std::isnan(sn) && std::isnan(cn));
}

TEST(SinCosTest, DualNumbersTakeTheDoublePathAndTheChainRule) {
  const Dual x(1.3, Eigen::Vector2d(2.0, -0.5));
  Dual s, c;
  SinCos(x, &s, &c);
  double sd, cd;
  SinCos(1.3, &sd, &cd);
  EXPECT_EQ(s.a, sd);
  EXPECT_EQ(c.a, cd);
  EXPECT_EQ(s.v, Eigen::Vector2d(cd * 2.0, cd * -0.5));
  EXPECT_EQ(c.v, Eigen::Vector2d(-sd * 2.0, -sd * -0.5));
}

}  // namespace
}  // namespace hosmid
