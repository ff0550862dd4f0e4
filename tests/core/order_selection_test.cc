// The automatic HOSM order (ChooseHosmOrder) and mode offline (ChooseOfflineDifferentiator)
// on simulated records of the paper gyroscope, scored against the simulator's true rates.

#include "core/order_selection.h"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "core/differentiate_recording.h"
#include "core/differentiator.h"
#include "core/excitation.h"
#include "core/parameters.h"
#include "solvers/simulator.h"

namespace hosmid {
namespace {

// The docs/conventions.md §4 multisine, 6 s at 3 kHz, with the states (true rates); seed 11
// (the exp_differentiator sweep that measured μ_i used 10 s and the experiments' seed).
const SimulationResult& Record(double noise) {
  static std::map<double, SimulationResult> cache;
  auto it = cache.find(noise);
  if (it == cache.end()) {
    SimulationOptions options;
    options.noise_sigma_rad = noise;
    options.seed = 11;
    it = cache.emplace(noise, Simulate(Parameters::Paper(),
                                       MultisineExcitation(UniformTimeGrid(6, 3000)), options))
             .first;
  }
  return it->second;
}

// Relative RMS error of θ̇ and ψ̇ (pooled) from 2.5 s inside the valid window.
double RateError(const DifferentiatedDataset& d, const SimulationResult& truth) {
  double e = 0.0, f = 0.0;
  const std::size_t begin = std::max(d.valid_begin, FirstIndexAfter(d.t, 2.5));
  for (std::size_t k = begin; k < d.valid_end; ++k) {
    for (int c : {1, 3}) {
      const double r = d.x[k][c] - truth.states[k][c];
      e += r * r;
      f += truth.states[k][c] * truth.states[k][c];
    }
  }
  return std::sqrt(e / f);
}

OrderChoice Choose(const Recording& r) {
  return ChooseHosmOrder({r.theta, r.psi}, r.sample_time_s());
}

TEST(ChooseHosmOrderTest, NoiselessKeepsTheFloorsOrderAndNoiseLowersIt) {
  // Noiseless: the sampling floor τ^{n+1−i} L falls with n: order 5 (rates 2e-8 there).
  // Under noise the measured best orders (exp_differentiator noise sweep, 10 s): 4 at
  // 1e-6 rad (order 3 within 10 % of it in rates and accelerations, and predicted within
  // 1.1× of it here, so either), 3 at 1e-5, 2 at 1e-4.
  const std::map<double, std::vector<int>> expected{
      {0.0, {5}}, {1e-6, {3, 4}}, {1e-5, {3}}, {1e-4, {2}}};
  for (const auto& [noise, orders] : expected) {
    const OrderChoice c = Choose(Record(noise).recording);
    EXPECT_NE(std::find(orders.begin(), orders.end(), c.order), orders.end())
        << "noise " << noise << ": " << c.Describe();
    ASSERT_EQ(c.predictions.size(), 4u);
    ASSERT_EQ(c.noise_sigma.size(), 2u);
    if (noise > 0) {
      EXPECT_NEAR(c.noise_sigma[0] / noise, 1.0, 0.1) << noise;
    }
  }
}

TEST(ChooseHosmOrderTest, IsDeterministic) {
  const Recording& r = Record(1e-6).recording;
  const OrderChoice a = Choose(r), b = Choose(r);
  EXPECT_EQ(a.order, b.order);
  for (std::size_t i = 0; i < a.predictions.size(); ++i) {
    EXPECT_EQ(a.predictions[i].log_cost, b.predictions[i].log_cost);
  }
  EXPECT_EQ(a.Describe(), b.Describe());
}

// What the choice is for: under noise the automatic order's rates are within 1.25× of
// the best fixed order's (measured with the truth), and much better than order 5's.
TEST(ChooseHosmOrderTest, AutomaticOrderIsNearTheBestFixedOrderUnderNoise) {
  for (double noise : {1e-6, 1e-5}) {
    const SimulationResult& s = Record(noise);
    DifferentiatorOptions o;
    o.order = AutomaticOrder{};
    OrderChoice choice;
    const DifferentiatedDataset automatic = DifferentiateRecording(s.recording, o, &choice);
    EXPECT_NE(automatic.differentiator.find("chosen automatically"), std::string::npos);
    EXPECT_NE(automatic.differentiator.find(fmt::format("levant order {}", choice.order)),
              std::string::npos)
        << automatic.differentiator;
    double best = std::numeric_limits<double>::infinity(), order5 = 0.0;
    for (int n = kLowestAutomaticOrder; n <= kHighestAutomaticOrder; ++n) {
      o.order = FixedOrder{n};
      const double e = RateError(DifferentiateRecording(s.recording, o), s);
      best = std::min(best, e);
      if (n == 5) order5 = e;
    }
    const double e = RateError(automatic, s);
    std::cout << "  noise " << noise << ": automatic order " << choice.order << " rates " << e
              << ", best fixed " << best << ", order 5 " << order5 << "\n";
    EXPECT_LE(e, 1.25 * best) << noise;
  }
}

TEST(ChooseHosmOrderTest, AnExplicitOrderWins) {
  DifferentiatorOptions o;
  o.order = FixedOrder{3};
  OrderChoice choice;
  choice.order = -1;
  const DifferentiatedDataset d = DifferentiateRecording(Record(0.0).recording, o, &choice);
  EXPECT_NE(d.differentiator.find("levant order 3"), std::string::npos) << d.differentiator;
  EXPECT_EQ(d.differentiator.find("chosen automatically"), std::string::npos);
  EXPECT_EQ(choice.order, -1);  // untouched
  EXPECT_EQ(ResolveAutomaticOrder(Record(0.0).recording, o).order, OrderPolicy{FixedOrder{3}});
}

TEST(ChooseHosmOrderTest, UnresolvedChoicesAreRejectedByTheFactory) {
  DifferentiatorOptions automatic;
  automatic.order = AutomaticOrder{};
  EXPECT_NO_THROW(automatic.Validate());
  EXPECT_THROW(MakeDifferentiator(automatic), std::invalid_argument);
  DifferentiatorOptions offline;
  offline.mode = DifferentiationMode::kOffline;
  EXPECT_NO_THROW(offline.Validate());
  EXPECT_THROW(MakeDifferentiator(offline), std::invalid_argument);
  EXPECT_EQ(DifferentiationModeFromString("offline"), DifferentiationMode::kOffline);
  EXPECT_EQ(ToString(DifferentiationMode::kOffline), "offline");
  DifferentiatorOptions user = automatic;
  user.hosm.gain_set = GainSet::kUser;
  user.hosm.user_gains = {1.1, 2.12, 2};
  std::string why;
  EXPECT_FALSE(user.IsValid(&why));
  EXPECT_NE(why.find("explicit order"), std::string::npos) << why;
}

// Mode offline picks, without the truth, a candidate the truth says is good where the
// HOSM is clearly beaten: under 1e-5 rad noise the smoothers' (Savitzky–Golay, RTS) rates
// are several times better than forward–backward HOSM's. The chosen one is within 1.5×
// of the best candidate's rate error (the truth decides "best").
TEST(ChooseOfflineDifferentiatorTest, PicksAClearlyBetterCandidate) {
  const SimulationResult& s = Record(1e-5);
  DifferentiatorOptions o;
  o.order = AutomaticOrder{};
  o.mode = DifferentiationMode::kOffline;
  const OfflineChoice c = ChooseOfflineDifferentiator(s.recording, o);
  const std::vector<std::string> names = {"levant", "savitzky-golay", "rts-smoother"};
  ASSERT_EQ(c.candidates.size(), names.size());
  std::vector<double> truth_errors;
  for (const std::string& name : names) {
    DifferentiatorOptions candidate = o;
    if (name == "levant") {
      candidate = ResolveAutomaticOrder(s.recording, o);
      candidate.mode = DifferentiationMode::kForwardBackward;
    } else {
      candidate.kind = DifferentiatorKindFromString(name);
      candidate.mode = DifferentiationMode::kCausal;
      candidate.order = AutomaticOrder{};  // the tuned smoother; automatic window for the other
    }
    truth_errors.push_back(RateError(DifferentiateRecording(s.recording, candidate), s));
  }
  std::cout << "  " << c.Describe() << "\n  rates with the truth:";
  for (std::size_t i = 0; i < names.size(); ++i) std::cout << " " << names[i] << " " << truth_errors[i];
  std::cout << "\n";
  const double best = *std::min_element(truth_errors.begin() + 1, truth_errors.end());
  ASSERT_LT(best * 2, truth_errors[0]);  // the premise: a smoother clearly wins
  EXPECT_NE(KindOf(c.chosen), DifferentiatorKind::kLevant) << c.Describe();
  EXPECT_LE(truth_errors[c.chosen_index], 1.5 * best) << c.Describe();
  OfflineChoice via_dataset;
  const DifferentiatedDataset d = DifferentiateRecording(s.recording, o, nullptr, &via_dataset);
  EXPECT_EQ(via_dataset.chosen, c.chosen);
  EXPECT_NE(d.differentiator.find("offline: "), std::string::npos) << d.differentiator;
  EXPECT_NEAR(RateError(d, s), truth_errors[c.chosen_index], 1e-12);
}

}  // namespace
}  // namespace hosmid
