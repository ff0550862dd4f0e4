// The runtime interface: factory table, options validation, the convergence window, the
// bound behind the automatic L on a simulated record, DifferentiateRecording. The units
// behind it have their own tests: lipschitz_selection_test, forward_backward_test,
// hosm_pass_test, central_difference_differentiator_test, savitzky_golay_differentiator_test.

#include "core/differentiator.h"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/differentiate_recording.h"
#include "core/excitation.h"
#include "core/parameters.h"
#include "core/savitzky_golay.h"
#include "solvers/simulator.h"

namespace hosmid {
namespace {

std::vector<double> Sampled(double tau, std::size_t n, double (*f)(double)) {
  std::vector<double> v(n);
  for (std::size_t k = 0; k < n; ++k) v[k] = f(static_cast<double>(k) * tau);
  return v;
}

TEST(DifferentiatorFactoryTest, EveryKnownNameIsMadeAndUnknownNamesAreListed) {
  for (const std::string& name : KnownDifferentiatorNames()) {
    DifferentiatorOptions o;
    o.kind = DifferentiatorKindFromString(name);
    if (name == "auto") o.order = AutomaticOrder{};  // auto chooses its own order
    const auto d = MakeDifferentiator(o);
    EXPECT_EQ(d->name(), name);
    EXPECT_FALSE(d->Describe().empty());
  }
  try {
    DifferentiatorKindFromString("magic");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    for (const std::string& name : KnownDifferentiatorNames()) {
      EXPECT_NE(what.find(name), std::string::npos) << what;
    }
  }
}

TEST(DifferentiatorFactoryTest, RejectsInvalidOptionsWithAReason) {
  auto reason = [](DifferentiatorOptions o) {
    std::string why;
    EXPECT_FALSE(o.IsValid(&why));
    return why;
  };
  DifferentiatorOptions o;
  o.order = FixedOrder{1};
  EXPECT_NE(reason(o).find("order"), std::string::npos);
  o = {};
  o.order = FixedOrder{8};
  EXPECT_NE(reason(o).find("order"), std::string::npos);
  o = {};
  o.kind = DifferentiatorKind::kFiltering;
  o.order = FixedOrder{5};
  o.filtering_order = 3;
  EXPECT_NE(reason(o).find("exceeds"), std::string::npos);
  o = {};
  o.hosm.lipschitz = -1.0;
  EXPECT_NE(reason(o).find("Lipschitz"), std::string::npos);
  o = {};
  o.hosm.gain_set = GainSet::kUser;
  o.hosm.user_gains = {1.0, 2.0};
  EXPECT_NE(reason(o).find("gains"), std::string::npos);
  o = {};
  o.kind = DifferentiatorKind::kSavitzkyGolay;
  o.savitzky_golay.window = 8;
  EXPECT_NE(reason(o).find("odd"), std::string::npos);
  o = {};
  o.kind = DifferentiatorKind::kCentralDifference;
  o.mode = DifferentiationMode::kForwardBackward;
  EXPECT_NE(reason(o).find("mode"), std::string::npos);
  o = {};
  o.order = FixedOrder{6};
  o.hosm.gain_set = GainSet::kLevant2003;
  EXPECT_NE(reason(o).find("levant2003"), std::string::npos);
  o = {};
  o.hosm.lipschitz_profile = LipschitzProfileUse::kOn;
  o.hosm.lipschitz = 300.0;
  EXPECT_NE(reason(o).find("automatic L"), std::string::npos);
  EXPECT_THROW(LipschitzProfileUseFromString("sometimes"), std::invalid_argument);
  EXPECT_EQ(LipschitzProfileUseFromString(ToString(LipschitzProfileUse::kOff)),
            LipschitzProfileUse::kOff);
}

TEST(DifferentiatorTest, RejectsBadSamples) {
  const auto d = MakeDifferentiator(LevantOptions{});
  std::vector<double> f(1000, 0.0);
  f[17] = std::nan("");
  EXPECT_THROW(d->Differentiate(f, 1e-3), std::invalid_argument);
  EXPECT_THROW(d->Differentiate(std::vector<double>(5, 0.0), 1e-3), std::invalid_argument);
  EXPECT_THROW(d->Differentiate(std::vector<double>(1000, 0.0), 0.0), std::invalid_argument);
}

TEST(ConvergenceIndexTest, FindsTheEndOfTheTransient) {
  LevantDifferentiator<3>::Options lo;
  lo.lipschitz = 2.0;
  DifferentiatorOptions o;
  o.order = FixedOrder{3};
  o.hosm.lipschitz = 2.0;
  const double tau = 1e-3;
  const auto e = MakeDifferentiator(o)->Differentiate(
      Sampled(tau, 30000, [](double t) { return std::sin(t) + 3 * t; }), tau);
  // The transient from z = [f(0), 0, 0, 0] lasts a few seconds; the window starts after
  // the rate estimate has settled to its steady-state level.
  ASSERT_GT(e.valid_begin, 100u);
  ASSERT_LT(e.valid_begin, 15000u);
  double worst = 0;
  for (std::size_t k = e.valid_begin; k < e.size(); ++k) {
    const double t = static_cast<double>(k) * tau;
    worst = std::max(worst, std::abs(e.first[k] - (std::cos(t) + 3)));
  }
  EXPECT_LT(worst, 1e-5);
}

// docs/conventions.md §4 multisine, 3 kHz, noiseless and at 1e-6 rad.
const SimulationResult& Multisine(double noise) {
  static std::map<double, SimulationResult> cache;
  auto it = cache.find(noise);
  if (it == cache.end()) {
    SimulationOptions options;
    options.noise_sigma_rad = noise;
    options.seed = 3;
    it = cache.emplace(noise, Simulate(Parameters::Paper(),
                                       MultisineExcitation(UniformTimeGrid(10, 3000)), options))
             .first;
  }
  return it->second;
}

// sup |θ^(n+1)| of the truth after the fade-in (t ≥ 0.6 s), from differences of the
// accelerations at the sample times (the mean of the left and right limits).
double TrueBound(int order) {
  const SimulationResult& truth = Multisine(0.0);
  const Recording& r = truth.recording;
  const ModelParameters<double> m = ToModel(Parameters::Paper());
  std::vector<double> acc(r.size());
  for (std::size_t k = 1; k < r.size(); ++k) {
    acc[k] = 0.5 * (truth.accelerations[k][0] +
                    Accelerations(truth.states[k], r.tau1[k - 1], r.tau2[k - 1], m)[0]);
  }
  const double tau = r.sample_time_s();
  for (int d = 2; d < order + 1; ++d) {
    for (std::size_t k = 1; k + 1 < acc.size(); ++k) acc[k - 1] = (acc[k] - acc[k - 1]) / tau;
    acc.pop_back();
  }
  double bound = 0;
  for (std::size_t k = 1800; k + 10 < acc.size(); ++k) bound = std::max(bound, std::abs(acc[k]));
  return bound;
}

TEST(AutomaticLipschitzTest, BoundEstimateWithinAFewOfTheTrueBound) {
  for (int order : {2, 3, 4}) {
    const double truth = TrueBound(order);
    for (double noise : {0.0, 1e-6}) {
      // For n ≥ 4 the true bound is set by the fade-in's nutation (~1e-9 rad, far below
      // 1e-6 rad noise), which no estimate from the noisy record can see, nor need.
      if (noise > 0 && order >= 4) continue;
      const Recording& r = Multisine(noise).recording;
      const double estimate = EstimateDerivativeBound(r.theta, r.sample_time_s(), order + 1).bound;
      std::cout << "  order " << order << " noise " << noise << ": true sup|theta^(n+1)| " << truth
                << ", estimated " << estimate << "\n";
      EXPECT_GT(estimate, truth / 4) << "order " << order << " noise " << noise;
      EXPECT_LT(estimate, truth * 4) << "order " << order << " noise " << noise;
    }
  }
}

TEST(DifferentiateRecordingTest, BuildsTheDatasetWithAConvergedWindow) {
  const Recording& r = Multisine(1e-6).recording;
  DifferentiatorOptions o;
  o.order = FixedOrder{3};
  o.skip_s = 0.25;
  const DifferentiatedDataset d = DifferentiateRecording(r, o);
  ASSERT_EQ(d.size(), r.size());
  EXPECT_NO_THROW(d.Validate());
  EXPECT_GE(d.valid_begin, FirstIndexAfter(d.t, 0.25));
  EXPECT_EQ(d.valid_end, r.size());
  EXPECT_EQ(d.torque[100][0], r.tau1[100]);
  EXPECT_EQ(d.psi_measured[100], r.psi[100]);
  EXPECT_NE(d.differentiator.find("levant order 3"), std::string::npos) << d.differentiator;
  Recording bad = r;
  bad.t[10] = bad.t[9];
  EXPECT_THROW(DifferentiateRecording(bad, o), std::invalid_argument);
}

// Step torques (pulses) switch the automatic time-varying L off: the dataset is the one
// of an explicit `lipschitz_profile = off`, and says why; smooth excitations keep `auto`.
TEST(DifferentiateRecordingTest, StepTorquesTurnTheAutomaticProfileOff) {
  const Parameters p = Parameters::Paper();
  auto record = [&](const char* excitation) {
    return Simulate(p, MakeExcitation(excitation, UniformTimeGrid(3.0, 3000.0), p)).recording;
  };
  const Recording pulses = record("pulses");
  EXPECT_TRUE(HasTorqueSteps(pulses));
  EXPECT_FALSE(HasTorqueSteps(record("multisine")));
  EXPECT_FALSE(HasTorqueSteps(record("large-deflection")));
  DifferentiatorOptions automatic;  // levant 5, profile auto
  DifferentiatorOptions off = automatic;
  off.hosm.lipschitz_profile = LipschitzProfileUse::kOff;
  const DifferentiatedDataset a = DifferentiateRecording(pulses, automatic);
  const DifferentiatedDataset b = DifferentiateRecording(pulses, off);
  EXPECT_NE(a.differentiator.find("(profile off: step torques)"), std::string::npos) << a.differentiator;
  EXPECT_EQ(b.differentiator.find("step torques"), std::string::npos) << b.differentiator;
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); k += 97) EXPECT_EQ(a.x[k], b.x[k]) << k;
  // `on` is the user's explicit choice and is kept.
  DifferentiatorOptions on = automatic;
  on.hosm.lipschitz_profile = LipschitzProfileUse::kOn;
  EXPECT_EQ(DifferentiateRecording(pulses, on).differentiator.find("step torques"), std::string::npos);
}

}  // namespace
}  // namespace hosmid
