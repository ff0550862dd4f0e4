// ResidualsFollowThemselves: the misfit rule that keeps a fit whose residuals follow
// themselves from being called a success (docs/output_error.md, "Residual tests").

#include "estimators/residual_diagnostics.h"

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <gtest/gtest.h>

#include "estimators/output_error.h"

namespace hosmid {
namespace {

// The tests of N samples whose θ residual is AR(1) with lag-one correlation rho (ψ white)
// under white torques.
ResidualDiagnostics TestsOfAr1Theta(double rho, std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<double> r(2 * n);
  std::vector<Eigen::Vector2d> torque(n);
  double theta = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    theta = rho * theta + std::sqrt(1.0 - rho * rho) * normal(rng);
    r[2 * k] = 1e-4 * theta;
    r[2 * k + 1] = 1e-4 * normal(rng);
    torque[k] = Eigen::Vector2d(normal(rng), normal(rng));
  }
  return TestResiduals(r, torque, {});
}

TEST(ResidualsFollowThemselvesTest, NamesAChannelWhoseResidualFollowsItselfAsMuchAsTheNoise) {
  const ResidualDiagnostics d = TestsOfAr1Theta(0.6, 5000, 1);
  const std::string misfit = ResidualsFollowThemselves(d, kMisfitCorrelation);
  EXPECT_NE(misfit.find("theta residual follows itself"), std::string::npos) << misfit;
  EXPECT_NE(misfit.find("lag 1"), std::string::npos) << misfit;
}

TEST(ResidualsFollowThemselvesTest, AFailedWhitenessTestWithASmallCorrelationIsNoMisfit) {
  // ρ = 0.1 over 20000 samples fails whiteness (statistic ≈ 14 > 3.5) but is a small
  // misfit: a long record's correct fit with a slight bias looks like this.
  const ResidualDiagnostics d = TestsOfAr1Theta(0.1, 20000, 2);
  ASSERT_FALSE(d.theta.whiteness.passed);
  EXPECT_EQ(ResidualsFollowThemselves(d, kMisfitCorrelation), "");
}

TEST(ResidualsFollowThemselvesTest, WhiteResidualsAndMissingTestsAreNoMisfit) {
  EXPECT_EQ(ResidualsFollowThemselves(TestsOfAr1Theta(0.0, 5000, 3), kMisfitCorrelation), "");
  EXPECT_EQ(ResidualsFollowThemselves(ResidualDiagnostics{}, kMisfitCorrelation), "");
}

}  // namespace
}  // namespace hosmid
