#include "solvers/newton_raphson.h"

#include <cmath>

#include <gtest/gtest.h>

namespace hosmid {
namespace {

TEST(NewtonRaphsonTest, SquareRootConvergesQuadratically) {
  const NewtonRaphsonResult r =
      NewtonRaphson([](double x) { return std::make_pair(x * x - 2.0, 2.0 * x); }, 1.0);
  ASSERT_TRUE(r.status.succeeded()) << r.status.ToString();
  EXPECT_NEAR(r.x, std::sqrt(2.0), 1e-15);
  EXPECT_LE(r.iterations, 7);
}

TEST(NewtonRaphsonTest, LowerBoundDampsTheStep) {
  // f(x) = 1 − 1/x (root 1): from x0 = 3 the Newton step x − f/f' = 2x − x² = −3 crosses
  // zero; halving toward the bound brings it back into the basin (0, 2).
  NewtonRaphsonOptions options;
  options.lower_bound = 0.0;
  const NewtonRaphsonResult r = NewtonRaphson(
      [](double x) { return std::make_pair(1.0 - 1.0 / x, 1.0 / (x * x)); }, 3.0, options);
  ASSERT_TRUE(r.status.succeeded()) << r.status.ToString();
  EXPECT_NEAR(r.x, 1.0, 1e-14);
  EXPECT_GE(r.damped_steps, 1);
}

TEST(NewtonRaphsonTest, ReportsZeroDerivativeIterationLimitAndNonFinite) {
  const NewtonRaphsonResult flat =
      NewtonRaphson([](double) { return std::make_pair(1.0, 0.0); }, 1.0);
  EXPECT_EQ(flat.status.code, StatusCode::kIllConditioned);
  EXPECT_EQ(flat.status.message, "zero derivative");
  EXPECT_FALSE(flat.status.usable());
  NewtonRaphsonOptions options;
  options.max_iterations = 2;
  const NewtonRaphsonResult slow = NewtonRaphson(
      [](double x) { return std::make_pair(std::atan(x), 1.0 / (1.0 + x * x)); }, 1.3, options);
  EXPECT_EQ(slow.status.code, StatusCode::kNotConverged);
  EXPECT_EQ(slow.status.message, "iteration limit reached");
  EXPECT_TRUE(slow.status.usable());
  EXPECT_EQ(slow.iterations, 2);
  const NewtonRaphsonResult blown = NewtonRaphson(
      [](double x) { return std::make_pair(x > 2.0 ? std::nan("") : x - 3.0, 1.0); }, 1.0);
  EXPECT_EQ(blown.status.code, StatusCode::kFailure);
  EXPECT_EQ(blown.status.message, "function not finite");
}

}  // namespace
}  // namespace hosmid
