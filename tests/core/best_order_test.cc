// Tests of order best (BestOrder, ChooseHosmByReference in core/differentiate_recording.h):
// the HOSM setting closest to the record's RTS-smoothed derivatives, checked against the
// truth on simulated records of two gyroscopes.

#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include <gtest/gtest.h>

#include "core/differentiate_recording.h"
#include "core/differentiator.h"
#include "core/excitation.h"
#include "core/order_selection.h"
#include "core/parameters.h"
#include "solvers/simulator.h"
#include "tests/support/differentiator_records.h"

namespace hosmid {
namespace {

using testing::AnotherGyroscope;
using testing::TruthError;
// The docs/conventions.md §4 multisine with the states.
constexpr auto Simulated = testing::SimulatedMultisine;

TEST(ChooseHosmByReferenceTest, WithinTenPercentOfTheBestCandidateByTheTruth) {
  struct Case {
    const char* name;
    SimulationResult record;
  };
  const State4d rest = State4d::Zero();
  const State4d moving(1e-3, 8e-3, -2e-3, -6e-3);
  const Case cases[] = {
      {"paper 3 kHz 1e-6", Simulated(Parameters::Paper(), 5, 3000, 1e-6, 21, rest)},
      {"paper 3 kHz 1e-5", Simulated(Parameters::Paper(), 5, 3000, 1e-5, 22, rest)},
      {"another 2 kHz 1e-5", Simulated(AnotherGyroscope(), 5, 2000, 1e-5, 23, moving)},
  };
  for (const Case& c : cases) {
    DifferentiatorOptions o;
    o.order = BestOrder{};
    ReferenceChoice choice;
    const DifferentiatedDataset best = DifferentiateRecording(c.record.recording, o, nullptr,
                                                              nullptr, &choice);
    // Levant 2–5, five filtering settings, the tuned Kalman filter.
    ASSERT_EQ(choice.candidates.size(), 10u);
    ASSERT_EQ(choice.candidate_options.size(), 10u);
    EXPECT_NE(best.differentiator.find("best: " + choice.candidates[choice.chosen_index]),
              std::string::npos)
        << best.differentiator;
    double lowest = std::numeric_limits<double>::infinity();
    std::string lowest_name;
    for (std::size_t k = 0; k < choice.candidate_options.size(); ++k) {
      const double e =
          TruthError(DifferentiateRecording(c.record.recording,
                                            OptionsFor(choice.candidate_options[k])),
                     c.record);
      if (e < lowest) {
        lowest = e;
        lowest_name = choice.candidates[k];
      }
    }
    const double chosen = TruthError(best, c.record);
    std::cout << "  " << c.name << ": chose " << choice.candidates[choice.chosen_index]
              << " (truth error " << chosen << "), best by the truth " << lowest_name << " ("
              << lowest << ")\n";
    EXPECT_LE(chosen, 1.1 * lowest) << c.name;
  }
}

TEST(ChooseHosmByReferenceTest, GivesTheChosenSettingsOwnEstimates) {
  const SimulationResult s = Simulated(Parameters::Paper(), 2, 3000, 1e-6, 24, State4d::Zero());
  DifferentiatorOptions o;
  o.kind = DifferentiatorKind::kFiltering;
  o.filtering_order = 1;
  o.order = BestOrder{};
  ReferenceChoice choice;
  const DifferentiatedDataset best = DifferentiateRecording(s.recording, o, nullptr, nullptr,
                                                            &choice);
  ASSERT_EQ(choice.candidates.size(), 4u);  // filtering 2+1 … 5+1
  ASSERT_EQ(KindOf(choice.chosen), DifferentiatorKind::kFiltering);
  EXPECT_EQ(std::get<FilteringOptions>(choice.chosen).filtering_order, 1);
  const DifferentiatedDataset again = DifferentiateRecording(s.recording, OptionsFor(choice.chosen));
  ASSERT_EQ(again.size(), best.size());
  for (std::size_t k = 0; k < best.size(); ++k) {
    ASSERT_EQ(again.x[k], best.x[k]) << k;
    ASSERT_EQ(again.acceleration[k], best.acceleration[k]) << k;
  }
  EXPECT_EQ(again.valid_begin, best.valid_begin);
}

TEST(ChooseHosmByReferenceTest, NoiselessRecordsKeepTheSamplingFloorsOrder) {
  const SimulationResult s = Simulated(Parameters::Paper(), 3, 3000, 0.0, 1, State4d::Zero());
  DifferentiatorOptions o;
  o.order = BestOrder{};
  const ReferenceChoice choice = ChooseHosmByReference(s.recording, o);
  const OrderChoice automatic = ChooseHosmOrder({s.recording.theta, s.recording.psi},
                                                s.recording.sample_time_s());
  ASSERT_TRUE(automatic.AtSamplingFloor());
  ASSERT_EQ(choice.candidates.size(), 1u);
  EXPECT_EQ(KindOf(choice.chosen), DifferentiatorKind::kLevant);
  EXPECT_EQ(OrderOf(choice.chosen), automatic.order);
  EXPECT_NE(choice.candidates[0].find("sampling floor"), std::string::npos);
  // Under noise the floor is left and all 10 candidates are scored.
  const SimulationResult noisy = Simulated(Parameters::Paper(), 3, 3000, 1e-6, 2, State4d::Zero());
  EXPECT_FALSE(ChooseHosmOrder({noisy.recording.theta, noisy.recording.psi},
                               noisy.recording.sample_time_s())
                   .AtSamplingFloor());
  EXPECT_EQ(ChooseHosmByReference(noisy.recording, o).candidates.size(), 10u);
}

TEST(ChooseHosmByReferenceTest, NeedsAHosmDifferentiatorAndANonOfflineMode) {
  const SimulationResult s = Simulated(Parameters::Paper(), 1, 3000, 0.0, 1, State4d::Zero());
  DifferentiatorOptions o;
  o.order = BestOrder{};
  o.mode = DifferentiationMode::kOffline;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("order best"), std::string::npos) << why;
  EXPECT_THROW(DifferentiateRecording(s.recording, o), std::invalid_argument);
  o.mode = DifferentiationMode::kCausal;
  EXPECT_THROW(MakeDifferentiator(o), std::invalid_argument);  // chosen from a record only
  o.kind = DifferentiatorKind::kSavitzkyGolay;
  EXPECT_THROW(ChooseHosmByReference(s.recording, o), std::invalid_argument);
  o.kind = DifferentiatorKind::kLevant;
  o.hosm.gain_set = GainSet::kUser;
  EXPECT_FALSE(o.IsValid(&why));  // user gains are per order
}

}  // namespace
}  // namespace hosmid
