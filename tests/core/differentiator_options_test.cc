// DifferentiatorOptions::operator==: every field takes part (two pipelines that differ in
// any one field, user gains included, must never share a differentiated dataset).

#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/differentiator.h"

namespace hosmid {
namespace {

TEST(DifferentiatorOptionsTest, DefaultsAreEqualIncludingTheAutomaticNaNLipschitz) {
  const DifferentiatorOptions a, b;
  ASSERT_TRUE(std::isnan(a.lipschitz));
  EXPECT_TRUE(a == b);
  EXPECT_FALSE(a != b);
}

TEST(DifferentiatorOptionsTest, EveryFieldTakesPart) {
  const std::vector<std::pair<std::string, std::function<void(DifferentiatorOptions&)>>> changes = {
      {"name", [](DifferentiatorOptions& o) { o.name = "filtering"; }},
      {"order", [](DifferentiatorOptions& o) { o.order = 3; }},
      {"discretization", [](DifferentiatorOptions& o) { o.discretization = Discretization::kEuler; }},
      {"lipschitz", [](DifferentiatorOptions& o) { o.lipschitz = 10.0; }},
      {"lipschitz_safety_factor", [](DifferentiatorOptions& o) { o.lipschitz_safety_factor = 2.0; }},
      {"refine_lipschitz", [](DifferentiatorOptions& o) { o.refine_lipschitz = false; }},
      {"lipschitz_profile", [](DifferentiatorOptions& o) { o.lipschitz_profile = LipschitzProfileUse::kOff; }},
      {"mode", [](DifferentiatorOptions& o) { o.mode = DifferentiationMode::kForwardBackward; }},
      {"filtering_order", [](DifferentiatorOptions& o) { o.filtering_order = 1; }},
      {"gain_set", [](DifferentiatorOptions& o) { o.gain_set = GainSet::kLevant2003; }},
      {"user_gains", [](DifferentiatorOptions& o) { o.user_gains = {1.1, 1.5}; }},
      {"savitzky_golay_window", [](DifferentiatorOptions& o) { o.savitzky_golay_window = 31; }},
      {"savitzky_golay_polynomial_order",
       [](DifferentiatorOptions& o) { o.savitzky_golay_polynomial_order = 3; }},
      {"process_noise_factor", [](DifferentiatorOptions& o) { o.process_noise_factor = 10.0; }},
      {"skip_s", [](DifferentiatorOptions& o) { o.skip_s = 2.5; }},
  };
  for (const auto& [field, change] : changes) {
    DifferentiatorOptions changed;
    change(changed);
    EXPECT_FALSE(changed == DifferentiatorOptions{}) << field << " is ignored by operator==";
    EXPECT_TRUE(changed == changed) << field;
  }
}

}  // namespace
}  // namespace hosmid
