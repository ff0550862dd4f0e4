// The forward–backward blend (core/forward_backward.h), on synthetic passes and through
// the interface.

#include "core/forward_backward.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

namespace hosmid {
namespace {

// Passes of n samples whose estimates are constants: forward [value, first, second], and
// the backward pass of a signal with the same derivatives (its odd derivative negated).
struct ConstantPasses {
  HosmPass forward, backward;
};
ConstantPasses Constant(std::size_t n, double forward_value, double backward_value) {
  ConstantPasses p;
  p.forward = {std::vector<double>(n, forward_value), std::vector<double>(n, 1.0),
               std::vector<double>(n, 2.0), std::vector<double>(n, 0.0)};
  p.backward = {std::vector<double>(n, backward_value), std::vector<double>(n, -1.0),
                std::vector<double>(n, 2.0), std::vector<double>(n, 0.0)};
  return p;
}

TEST(BlendForwardBackwardTest, EachPassAloneWhereOnlyItCoversAndTheAverageInTheMiddle) {
  // n = 1000, both converged after 100 samples of their own time (order 3: ramp 20).
  const std::size_t n = 1000;
  const ConstantPasses p = Constant(n, 1.0, 3.0);
  const DerivativeEstimates e = BlendForwardBackward(p.forward, 100, p.backward, 100, 3);
  ASSERT_EQ(e.size(), n);
  EXPECT_EQ(e.valid_begin, 0u);
  EXPECT_EQ(e.valid_end, n);
  // Before the forward pass converged, and until 1.5 × its index: the backward pass.
  for (std::size_t k : {0u, 50u, 120u, 148u}) EXPECT_EQ(e.value[k], 3.0) << k;
  // The mirror image at the end: the forward pass.
  for (std::size_t k : {999u, 950u, 879u, 851u}) EXPECT_EQ(e.value[k], 1.0) << k;
  // Both ramped in (from 149 + 20 to 850 − 20): the average.
  for (std::size_t k : {170u, 500u, 829u}) EXPECT_DOUBLE_EQ(e.value[k], 2.0) << k;
  // Inside the ramp: a weighted mean, rising monotonically toward the forward pass.
  EXPECT_GT(e.value[155], 2.0);
  EXPECT_LT(e.value[155], 3.0);
  EXPECT_GT(e.value[155], e.value[165]);
  // The derivatives agree everywhere (the odd one's sign undone, the even one's kept).
  for (std::size_t k = 0; k < n; ++k) {
    EXPECT_DOUBLE_EQ(e.first[k], 1.0) << k;
    EXPECT_DOUBLE_EQ(e.second[k], 2.0) << k;
  }
  // The L and half-width are the caller's to fill.
  EXPECT_TRUE(std::isnan(e.lipschitz));
  EXPECT_TRUE(e.lipschitz_profile.empty());
}

TEST(BlendForwardBackwardTest, TheValidWindowIsTheLongestCoveredRun) {
  // Neither pass converges before 700: the forward one covers [700, 1000), the backward
  // one [0, 300); the longer (here the first of two equal runs) is valid.
  const std::size_t n = 1000;
  const ConstantPasses p = Constant(n, 1.0, 3.0);
  const DerivativeEstimates e = BlendForwardBackward(p.forward, 700, p.backward, 700, 3);
  EXPECT_EQ(e.valid_begin, 0u);
  EXPECT_EQ(e.valid_end, 300u);
  EXPECT_EQ(e.value[100], 3.0);
  EXPECT_EQ(e.value[900], 1.0);
  const DerivativeEstimates shorter = BlendForwardBackward(p.forward, 600, p.backward, 700, 3);
  EXPECT_EQ(shorter.valid_begin, 600u);
  EXPECT_EQ(shorter.valid_end, n);
}

TEST(ForwardBackwardTest, OddDerivativesChangeSignAndTheWholeRecordIsValid) {
  const double tau = 1e-3;
  DifferentiatorOptions o;
  o.order = FixedOrder{4};
  o.hosm.lipschitz = 3.0;
  o.mode = DifferentiationMode::kForwardBackward;
  // cos(t) + t: the backward pass starts with every derivative wrong.
  std::vector<double> f(20000);
  for (std::size_t k = 0; k < f.size(); ++k) {
    const double t = static_cast<double>(k) * tau;
    f[k] = std::cos(t) + t;
  }
  const auto e = MakeDifferentiator(o)->Differentiate(f, tau);
  EXPECT_EQ(e.valid_begin, 0u);
  EXPECT_EQ(e.valid_end, 20000u);
  double worst1 = 0, worst2 = 0;
  for (std::size_t k = 0; k < 20000; ++k) {
    const double t = static_cast<double>(k) * tau;
    worst1 = std::max(worst1, std::abs(e.first[k] - (1 - std::sin(t))));
    worst2 = std::max(worst2, std::abs(e.second[k] + std::cos(t)));
  }
  EXPECT_LT(worst1, 1e-6);
  EXPECT_LT(worst2, 1e-4);
  EXPECT_EQ(e.lipschitz, 3.0);
}

}  // namespace
}  // namespace hosmid
