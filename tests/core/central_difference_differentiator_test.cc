// The central-difference baseline (core/central_difference_differentiator.h).

#include "core/central_difference_differentiator.h"

#include <cmath>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

namespace hosmid {
namespace {

TEST(BaselineDifferentiatorTest, CentralDifferencesExactOnQuadratics) {
  const CentralDifferenceDifferentiator d;
  const double tau = 0.01;
  std::vector<double> f(50);
  for (std::size_t k = 0; k < f.size(); ++k) {
    const double t = static_cast<double>(k) * tau;
    f[k] = 1 + 2 * t - 3 * t * t;
  }
  const auto e = d.Differentiate(f, tau);
  for (std::size_t k = 0; k < 50; ++k) {
    const double t = static_cast<double>(k) * tau;
    EXPECT_NEAR(e.first[k], 2 - 6 * t, 1e-11);
    EXPECT_NEAR(e.second[k], -6, 1e-8);
  }
  EXPECT_EQ(e.valid_begin, 1u);
  EXPECT_EQ(e.valid_end, 49u);
}

TEST(BaselineDifferentiatorTest, CentralDifferencesNeedTheFourSamplesOfTheEndStencil) {
  const CentralDifferenceDifferentiator d;
  EXPECT_EQ(d.name(), "central-difference");
  EXPECT_EQ(d.MinimumSamples(), 4u);
  EXPECT_THROW(d.Differentiate(std::vector<double>{0.0, 1.0, 4.0}, 1.0), std::invalid_argument);
  // f = k²: f' = 2k at every sample (the end stencils are exact on quadratics too), f'' = 2.
  const auto e = d.Differentiate(std::vector<double>{0.0, 1.0, 4.0, 9.0}, 1.0);
  EXPECT_EQ(e.value, (std::vector<double>{0.0, 1.0, 4.0, 9.0}));
  EXPECT_EQ(e.first, (std::vector<double>{0.0, 2.0, 4.0, 6.0}));
  EXPECT_EQ(e.second, (std::vector<double>{2.0, 2.0, 2.0, 2.0}));
  EXPECT_TRUE(std::isnan(e.lipschitz));
}

}  // namespace
}  // namespace hosmid
