#include "solvers/global_search.h"

#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>

namespace hosmid {
namespace {

// A multimodal function (Rastrigin-like ripples on a shifted bowl) whose global minimum
// 0 at x* = (1.5, −2.5, 0.5) is not the local minimum nearest the box centre.
double Rippled(const Eigen::VectorXd& x) {
  const Eigen::Vector3d star(1.5, -2.5, 0.5);
  double f = 0.0;
  for (int i = 0; i < 3; ++i) {
    const double d = x[i] - star[i];
    f += d * d + 2.0 * (1.0 - std::cos(2.0 * M_PI * d));
  }
  return f;
}

TEST(GlobalSearchTest, FindsGlobalMinimumOfRippledBowl) {
  GlobalSearchOptions o;
  o.starts = 12;
  const GlobalSearchResult r =
      MinimizeGlobally(Rippled, Eigen::Vector3d::Constant(-5.0), Eigen::Vector3d::Constant(5.0), o);
  ASSERT_TRUE(r.status.usable()) << r.status.ToString();
  EXPECT_LT(r.value, 1e-8);
  EXPECT_NEAR(r.x[0], 1.5, 1e-4);
  EXPECT_NEAR(r.x[1], -2.5, 1e-4);
  EXPECT_NEAR(r.x[2], 0.5, 1e-4);
  EXPECT_EQ(r.starts_run, 12);
  EXPECT_GT(r.evaluations, 12);
}

TEST(GlobalSearchTest, NonFiniteValuesAreReplaced) {
  // NaN outside a disc: the search still finds the minimum inside it.
  auto f = [](const Eigen::VectorXd& x) {
    return x.squaredNorm() > 4.0 ? std::nan("") : (x - Eigen::Vector2d(0.5, 0.5)).squaredNorm();
  };
  const GlobalSearchResult r =
      MinimizeGlobally(f, Eigen::Vector2d::Constant(-3.0), Eigen::Vector2d::Constant(3.0));
  ASSERT_TRUE(r.status.usable()) << r.status.ToString();
  EXPECT_NEAR(r.x[0], 0.5, 1e-4);
  EXPECT_NEAR(r.x[1], 0.5, 1e-4);
}

TEST(GlobalSearchTest, SameSeedSameResult) {
  const Eigen::VectorXd lo = Eigen::Vector3d::Constant(-5.0), hi = Eigen::Vector3d::Constant(5.0);
  const GlobalSearchResult a = MinimizeGlobally(Rippled, lo, hi);
  const GlobalSearchResult b = MinimizeGlobally(Rippled, lo, hi);
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.evaluations, b.evaluations);
}

TEST(GlobalSearchTest, RejectsBadBoundsAndOptions) {
  const Eigen::VectorXd lo = Eigen::Vector2d(0.0, 0.0);
  EXPECT_THROW(MinimizeGlobally(Rippled, lo, Eigen::Vector2d(1.0, 0.0)), std::invalid_argument);
  EXPECT_THROW(MinimizeGlobally(Rippled, lo, Eigen::Vector3d::Ones()), std::invalid_argument);
  GlobalSearchOptions o;
  o.starts = 0;
  EXPECT_THROW(MinimizeGlobally(Rippled, lo, Eigen::Vector2d::Ones(), o), std::invalid_argument);
}

}  // namespace
}  // namespace hosmid
