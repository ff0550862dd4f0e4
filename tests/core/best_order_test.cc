// Tests of order best (kBestOrder, ChooseHosmByReference in core/differentiate_recording.h):
// the HOSM setting closest to the record's RTS-smoothed derivatives, checked against the
// truth on simulated records of two gyroscopes.

#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/differentiate_recording.h"
#include "core/differentiator.h"
#include "core/excitation.h"
#include "core/order_selection.h"
#include "core/parameters.h"
#include "solvers/simulator.h"

namespace hosmid {
namespace {

// The docs/conventions.md §4 multisine with the states (true rates, accelerations).
SimulationResult Simulated(const Parameters& p, double duration_s, double rate_hz, double noise,
                           unsigned seed, const State4d& x0) {
  SimulationOptions options;
  options.noise_sigma_rad = noise;
  options.seed = seed;
  options.initial_state = x0;
  return Simulate(p, MultisineExcitation(UniformTimeGrid(duration_s, rate_hz)), options);
}

// The held-out "another gyroscope" of docs/differentiators.md (nutation 38 Hz).
Parameters AnotherGyroscope() {
  Parameters p;
  p.h = 0.3;
  p.Jy = 1.1e-3;
  p.Jz = 1.4e-3;
  p.D = p.Jy;
  p.k1 = 6e-3;
  p.k2 = 2e-3;
  p.k3 = 5e-3;
  p.k4 = 2.5e-3;
  return p;
}

// Geometric mean of the relative RMS errors of θ̇, ψ̇, θ̈, ψ̈ from 1 s to 0.5 s before
// the end (the accelerations against the right-limit truth).
double TruthError(const DifferentiatedDataset& d, const SimulationResult& truth) {
  const double tau = truth.recording.sample_time_s();
  const std::size_t begin = static_cast<std::size_t>(std::lround(1.0 / tau));
  const std::size_t end = d.size() - static_cast<std::size_t>(std::lround(0.5 / tau));
  double log_sum = 0.0;
  for (int i = 0; i < 4; ++i) {
    double e = 0.0, f = 0.0;
    for (std::size_t k = begin; k < end; ++k) {
      const double estimate = i < 2 ? d.x[k][1 + 2 * i] : d.acceleration[k][i - 2];
      const double exact = i < 2 ? truth.states[k][1 + 2 * i] : truth.accelerations[k][i - 2];
      e += (estimate - exact) * (estimate - exact);
      f += exact * exact;
    }
    log_sum += 0.5 * std::log(e / f);
  }
  return std::exp(log_sum / 4.0);
}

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
    o.order = kBestOrder;
    ReferenceChoice choice;
    const DifferentiatedDataset best = DifferentiateRecording(c.record.recording, o, nullptr,
                                                              nullptr, &choice);
    // Levant 2–5, five filtering settings, Kalman filters m = 3, 4 at eight process noises.
    ASSERT_EQ(choice.candidates.size(), 25u);
    ASSERT_EQ(choice.candidate_options.size(), 25u);
    EXPECT_NE(best.differentiator.find("best: " + choice.candidates[choice.chosen_index]),
              std::string::npos)
        << best.differentiator;
    double lowest = std::numeric_limits<double>::infinity();
    std::string lowest_name;
    for (std::size_t k = 0; k < choice.candidate_options.size(); ++k) {
      const double e =
          TruthError(DifferentiateRecording(c.record.recording, choice.candidate_options[k]),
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
  o.name = "filtering";
  o.filtering_order = 1;
  o.order = kBestOrder;
  ReferenceChoice choice;
  const DifferentiatedDataset best = DifferentiateRecording(s.recording, o, nullptr, nullptr,
                                                            &choice);
  ASSERT_EQ(choice.candidates.size(), 4u);  // filtering 2+1 … 5+1
  EXPECT_EQ(choice.chosen.name, "filtering");
  EXPECT_EQ(choice.chosen.filtering_order, 1);
  const DifferentiatedDataset again = DifferentiateRecording(s.recording, choice.chosen);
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
  o.order = kBestOrder;
  const ReferenceChoice choice = ChooseHosmByReference(s.recording, o);
  const OrderChoice automatic = ChooseHosmOrder({s.recording.theta, s.recording.psi},
                                                s.recording.sample_time_s());
  ASSERT_TRUE(automatic.AtSamplingFloor());
  ASSERT_EQ(choice.candidates.size(), 1u);
  EXPECT_EQ(choice.chosen.name, "levant");
  EXPECT_EQ(choice.chosen.order, automatic.order);
  EXPECT_NE(choice.candidates[0].find("sampling floor"), std::string::npos);
  // Under noise the floor is left and all 25 candidates are scored.
  const SimulationResult noisy = Simulated(Parameters::Paper(), 3, 3000, 1e-6, 2, State4d::Zero());
  EXPECT_FALSE(ChooseHosmOrder({noisy.recording.theta, noisy.recording.psi},
                               noisy.recording.sample_time_s())
                   .AtSamplingFloor());
  EXPECT_EQ(ChooseHosmByReference(noisy.recording, o).candidates.size(), 25u);
}

TEST(ChooseHosmByReferenceTest, NeedsAHosmDifferentiatorAndANonOfflineMode) {
  const SimulationResult s = Simulated(Parameters::Paper(), 1, 3000, 0.0, 1, State4d::Zero());
  DifferentiatorOptions o;
  o.order = kBestOrder;
  o.mode = DifferentiationMode::kOffline;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("order best"), std::string::npos) << why;
  EXPECT_THROW(DifferentiateRecording(s.recording, o), std::invalid_argument);
  o.mode = DifferentiationMode::kCausal;
  EXPECT_THROW(MakeDifferentiator(o), std::invalid_argument);  // chosen from a record only
  o.name = "savitzky-golay";
  EXPECT_THROW(ChooseHosmByReference(s.recording, o), std::invalid_argument);
  o.name = "levant";
  o.gain_set = GainSet::kUser;
  EXPECT_FALSE(o.IsValid(&why));  // user gains are per order
}

}  // namespace
}  // namespace hosmid
