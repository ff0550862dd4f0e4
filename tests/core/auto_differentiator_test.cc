// Tests of the default differentiator auto (core/auto_differentiator.h): the HOSM at the
// sampling floor, the tuned Kalman filter under noise — there better than every fixed HOSM
// setting by the truth on records of two gyroscopes —, its options (the CLI/Python rule
// that gives way to levant: tests/estimators/differentiator_request_test.cc).

#include "core/auto_differentiator.h"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <string>
#include <utility>

#include <gtest/gtest.h>

#include "core/differentiate_recording.h"
#include "core/differentiator.h"
#include "core/order_selection.h"
#include "tests/support/differentiator_records.h"

namespace hosmid {
namespace {

using testing::AnotherGyroscope;
using testing::SimulatedMultisine;
using testing::TruthError;

DifferentiatorOptions Auto() {
  DifferentiatorOptions o;
  o.kind = DifferentiatorKind::kAuto;
  o.order = AutomaticOrder{};
  return o;
}

TEST(AutoDifferentiatorTest, KeepsTheHosmAtTheSamplingFloor) {
  const SimulationResult s = SimulatedMultisine(Parameters::Paper(), 3, 3000, 0.0, 1, State4d::Zero());
  const DifferentiatedDataset d = DifferentiateRecording(s.recording, Auto());
  DifferentiatorOptions levant;
  levant.order = AutomaticOrder{};
  const DifferentiatedDataset hosm = DifferentiateRecording(s.recording, levant);
  EXPECT_EQ(d.theta_setting.rfind("levant order 5", 0), 0u) << d.theta_setting;
  EXPECT_NE(d.psi_setting.find("sampling floor"), std::string::npos) << d.psi_setting;
  ASSERT_EQ(d.size(), hosm.size());
  for (std::size_t k = 0; k < d.size(); ++k) {
    ASSERT_EQ(d.x[k], hosm.x[k]) << k;  // the same HOSM, sample for sample
    ASSERT_EQ(d.acceleration[k], hosm.acceleration[k]) << k;
  }
}

TEST(AutoDifferentiatorTest, UnderNoiseBeatsEveryFixedHosmSettingByTheTruth) {
  const State4d moving(1e-3, 8e-3, -2e-3, -6e-3);
  const std::pair<const char*, SimulationResult> cases[] = {
      {"paper 3 kHz 1e-6", SimulatedMultisine(Parameters::Paper(), 5, 3000, 1e-6, 41, State4d::Zero())},
      {"another 2 kHz 1e-5", SimulatedMultisine(AnotherGyroscope(), 5, 2000, 1e-5, 42, moving)},
  };
  for (const auto& named : cases) {
    // Not a structured binding: clang 14 cannot capture one in the lambda below.
    const char* name = named.first;
    const SimulationResult& s = named.second;
    const DifferentiatedDataset d = DifferentiateRecording(s.recording, Auto());
    EXPECT_EQ(d.theta_setting.rfind("kalman", 0), 0u) << d.theta_setting;
    EXPECT_EQ(d.psi_setting.rfind("kalman", 0), 0u) << d.psi_setting;
    double best = std::numeric_limits<double>::infinity();
    std::string best_name;
    auto consider = [&](DifferentiatorOptions o, const std::string& label) {
      const double e = TruthError(DifferentiateRecording(s.recording, o), s);
      if (e < best) {
        best = e;
        best_name = label;
      }
    };
    for (int n = kLowestAutomaticOrder; n <= kHighestAutomaticOrder; ++n) {
      DifferentiatorOptions o;
      o.order = FixedOrder{n};
      consider(o, "levant " + std::to_string(n));
    }
    for (const auto& [n, nf] : {std::pair{2, 1}, {3, 1}, {4, 1}, {2, 2}, {3, 2}}) {
      DifferentiatorOptions o;
      o.kind = DifferentiatorKind::kFiltering;
      o.order = FixedOrder{n};
      o.filtering_order = nf;
      consider(o, "filtering " + std::to_string(n) + "+" + std::to_string(nf));
    }
    const double chosen = TruthError(d, s);
    std::cout << "  " << name << ": auto " << chosen << " (" << d.theta_setting << "), best fixed HOSM "
              << best_name << " " << best << "\n";
    EXPECT_LT(chosen, best) << name;
  }
}

TEST(AutoDifferentiatorTest, ChoosesItsOwnOrderAndIsCausal) {
  DifferentiatorOptions o = Auto();
  std::string why;
  EXPECT_TRUE(o.IsValid(&why)) << why;
  EXPECT_EQ(MakeDifferentiator(o)->name(), "auto");
  o.order = FixedOrder{3};
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("auto chooses its own order"), std::string::npos) << why;
  o.order = BestOrder{};
  EXPECT_FALSE(o.IsValid(&why));
  o = Auto();
  o.mode = DifferentiationMode::kForwardBackward;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("causal"), std::string::npos) << why;
  o = Auto();
  o.hosm.lipschitz = -1.0;  // the levant branch's options are checked too
  EXPECT_FALSE(o.IsValid(&why));
  o = Auto();
  o.process_noise_factor = 10.0;  // its kalman branch tunes its own
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("process noise"), std::string::npos) << why;
  o = Auto();
  o.mode = DifferentiationMode::kOffline;  // resolved per record, like any mode offline
  EXPECT_TRUE(o.IsValid(&why)) << why;
  EXPECT_TRUE(AutoOptions{}.IsValid(&why)) << why;
  AutoOptions user;
  user.levant.gain_set = GainSet::kUser;  // per order, and auto chooses the order
  user.levant.user_gains = {1.1, 2.12, 2};
  EXPECT_FALSE(user.IsValid(&why));
}

}  // namespace
}  // namespace hosmid
