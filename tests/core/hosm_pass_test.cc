// One causal HOSM pass (core/hosm_pass.h): the instantiation table and the convergence
// index.

#include "core/hosm_pass.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "core/differentiator.h"

namespace hosmid {
namespace {

TEST(HosmPassTest, EveryValidCombinationIsInstantiatedAndNoOther) {
  for (int order = 2; order <= kMaxDifferentiatorOrder; ++order) {
    ASSERT_TRUE(LevantOptions{.order = order}.IsValid(nullptr));
    EXPECT_NE(HosmPassFor(order, 0), nullptr) << "levant " << order;
  }
  for (int order = 2; order <= 5; ++order) {
    for (int filtering_order = 1; order + filtering_order <= kMaxDifferentiatorOrder;
         ++filtering_order) {
      const FilteringOptions filtering{.order = order, .filtering_order = filtering_order};
      ASSERT_TRUE(filtering.IsValid(nullptr));
      EXPECT_NE(HosmPassFor(order, filtering_order), nullptr)
          << "filtering " << order << "+" << filtering_order;
    }
  }
  const FilteringOptions too_high{.order = 5, .filtering_order = 3};
  EXPECT_FALSE(too_high.IsValid(nullptr));
  EXPECT_EQ(HosmPassFor(5, 3), nullptr);  // n + n_f = 8 > 7
  EXPECT_EQ(HosmPassFor(1, 0), nullptr);
  EXPECT_EQ(HosmPassFor(8, 0), nullptr);
}

TEST(HosmPassTest, APassStartsAtTheFirstSampleAndTracksAPolynomial) {
  const HosmOptions o;
  const double tau = 1e-2;
  std::vector<double> f(1000);
  for (std::size_t k = 0; k < f.size(); ++k) {
    const double t = static_cast<double>(k) * tau;
    f[k] = 2.0 + t - 0.5 * t * t;
  }
  HosmPass pass;
  HosmPassFor(3, 0)(o, LipschitzSchedule{10.0, {}}, f, tau, &pass);
  ASSERT_EQ(pass.value.size(), f.size());
  ASSERT_EQ(pass.error.size(), f.size());
  // z(0) = [f_0, 0, 0, 0]: the output at sample k is computed from f_0 … f_{k−1}.
  EXPECT_EQ(pass.value[0], f[0]);
  EXPECT_EQ(pass.first[0], 0.0);
  EXPECT_EQ(pass.error[0], 0.0);
  const std::size_t last = f.size() - 1;
  const double t = static_cast<double>(last) * tau;
  EXPECT_NEAR(pass.first[last], 1.0 - t, 1e-3);
  EXPECT_NEAR(pass.second[last], -1.0, 1e-2);
  EXPECT_DOUBLE_EQ(pass.error[last], pass.value[last] - f[last]);
}

TEST(ConvergenceIndexTest, OnePastTheTransientPlusTenPercentAndNPlusOne) {
  // |e| = 1 up to sample 299, then 1e-3: the threshold is 4 × 1e-3, the transient ends
  // at 300, the margin is 30 + (n + 1).
  std::vector<double> error(1000, 1e-3);
  for (std::size_t k = 0; k < 300; ++k) error[k] = (k % 2 == 0) ? 1.0 : -1.0;
  EXPECT_EQ(ConvergenceIndex(error, 3), 300u + 30u + 4u);
  // No transient: only the n + 1 samples.
  EXPECT_EQ(ConvergenceIndex(std::vector<double>(1000, 1e-3), 3), 4u);
  // An error 4 × the tail's peak is not yet a transient; above it is.
  error.assign(1000, 1e-3);
  error[500] = 4e-3;
  EXPECT_EQ(ConvergenceIndex(error, 3), 4u);
  error[500] = 4.1e-3;
  EXPECT_EQ(ConvergenceIndex(error, 3), 501u + 50u + 4u);
  // Too short to tell: fewer than 8 (n + 1) samples.
  EXPECT_EQ(ConvergenceIndex(std::vector<double>(31, 0.0), 3), 31u);
}

TEST(ConvergenceIndexTest, UnderAProfileTheErrorIsJudgedRelativeToL) {
  // e_k = 1e-6 L_k with L falling 1000× along the record: converged everywhere relative
  // to L, though the absolute error of the first half is far above the tail's.
  const std::size_t n = 2000;
  std::vector<double> profile(n);
  HosmPass pass;
  pass.error.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    profile[k] = 1e3 * std::pow(1e-3, static_cast<double>(k) / static_cast<double>(n - 1));
    pass.error[k] = 1e-6 * profile[k] * ((k % 2 == 0) ? 1.0 : -1.0);
  }
  EXPECT_EQ(PassConvergenceIndex(pass, LipschitzSchedule{1.0, profile}, 5), 6u);
  EXPECT_GT(PassConvergenceIndex(pass, LipschitzSchedule{1.0, {}}, 5), n / 2);
}

}  // namespace
}  // namespace hosmid
