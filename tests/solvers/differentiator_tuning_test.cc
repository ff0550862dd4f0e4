// NLopt gain tuning by simulation (paper §IV.C): the tuned gains are never worse than the
// published ones on the reference class, and the cost is normalized to 1 there.

#include "solvers/differentiator_tuning.h"

#include <stdexcept>

#include <gtest/gtest.h>

namespace hosmid {
namespace {

TEST(DifferentiatorTuningTest, PublishedGainsCostOneAndTunedAreNoWorse) {
  DifferentiatorTuningOptions o;
  o.order = 2;
  o.signals = 2;
  o.duration_s = 40.0;
  o.max_evaluations = 60;
  std::vector<double> errors;
  EXPECT_DOUBLE_EQ(EvaluateDifferentiatorGains(o, NonRecursiveGains(GainSet::kLevantYu2018, 2), &errors), 1.0);
  ASSERT_EQ(errors.size(), 2u);
  const DifferentiatorTuningResult r = TuneDifferentiatorGains(o);
  ASSERT_TRUE(r.status.usable()) << r.status.ToString();
  EXPECT_LE(r.tuned_cost, 1.0);
  EXPECT_GT(r.evaluations, 1);
  ASSERT_EQ(r.tuned_non_recursive.size(), 3u);
  for (std::size_t i = 0; i < 2; ++i) EXPECT_LE(r.tuned_errors[i], r.published_errors[i] * (1 + 1e-12));
  // The reported cost is the one of the reported gains.
  EXPECT_NEAR(EvaluateDifferentiatorGains(o, r.tuned_non_recursive, nullptr), r.tuned_cost, 1e-12);
}

TEST(DifferentiatorTuningTest, RejectsInvalidOptions) {
  DifferentiatorTuningOptions o;
  o.order = 9;
  EXPECT_THROW(TuneDifferentiatorGains(o), std::invalid_argument);
  o = {};
  o.skip_s = o.duration_s;
  EXPECT_THROW(TuneDifferentiatorGains(o), std::invalid_argument);
}

}  // namespace
}  // namespace hosmid
