// The runtime interface: factory table, options validation, baselines, forward–backward,
// automatic L, DifferentiateRecording.

#include "core/differentiator.h"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>
#include <random>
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
    o.name = name;
    const auto d = MakeDifferentiator(o);
    EXPECT_EQ(d->name(), name);
    EXPECT_FALSE(d->Describe().empty());
  }
  DifferentiatorOptions o;
  o.name = "magic";
  try {
    MakeDifferentiator(o);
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
  o.order = 1;
  EXPECT_NE(reason(o).find("order"), std::string::npos);
  o = {};
  o.order = 8;
  EXPECT_NE(reason(o).find("order"), std::string::npos);
  o = {};
  o.name = "filtering";
  o.order = 5;
  o.filtering_order = 3;
  EXPECT_NE(reason(o).find("exceeds"), std::string::npos);
  o = {};
  o.lipschitz = -1.0;
  EXPECT_NE(reason(o).find("Lipschitz"), std::string::npos);
  o = {};
  o.gain_set = GainSet::kUser;
  o.user_gains = {1.0, 2.0};
  EXPECT_NE(reason(o).find("gains"), std::string::npos);
  o = {};
  o.name = "savitzky-golay";
  o.savitzky_golay_window = 8;
  EXPECT_NE(reason(o).find("odd"), std::string::npos);
  o = {};
  o.name = "central-difference";
  o.mode = DifferentiationMode::kForwardBackward;
  EXPECT_NE(reason(o).find("mode"), std::string::npos);
  o = {};
  o.order = 6;
  o.gain_set = GainSet::kLevant2003;
  EXPECT_NE(reason(o).find("levant2003"), std::string::npos);
  o = {};
  o.lipschitz_profile = LipschitzProfileUse::kOn;
  o.lipschitz = 300.0;
  EXPECT_NE(reason(o).find("automatic L"), std::string::npos);
  EXPECT_THROW(LipschitzProfileUseFromString("sometimes"), std::invalid_argument);
  EXPECT_EQ(LipschitzProfileUseFromString(ToString(LipschitzProfileUse::kOff)),
            LipschitzProfileUse::kOff);
}

TEST(DifferentiatorTest, RejectsBadSamples) {
  const auto d = MakeDifferentiator({});
  std::vector<double> f(1000, 0.0);
  f[17] = std::nan("");
  EXPECT_THROW(d->Differentiate(f, 1e-3), std::invalid_argument);
  EXPECT_THROW(d->Differentiate(std::vector<double>(5, 0.0), 1e-3), std::invalid_argument);
  EXPECT_THROW(d->Differentiate(std::vector<double>(1000, 0.0), 0.0), std::invalid_argument);
}

TEST(BaselineDifferentiatorTest, CentralDifferencesExactOnQuadratics) {
  DifferentiatorOptions o;
  o.name = "central-difference";
  const auto d = MakeDifferentiator(o);
  const double tau = 0.01;
  const auto e = d->Differentiate(Sampled(tau, 50, [](double t) { return 1 + 2 * t - 3 * t * t; }), tau);
  for (std::size_t k = 0; k < 50; ++k) {
    const double t = static_cast<double>(k) * tau;
    EXPECT_NEAR(e.first[k], 2 - 6 * t, 1e-11);
    EXPECT_NEAR(e.second[k], -6, 1e-8);
  }
  EXPECT_EQ(e.valid_begin, 1u);
  EXPECT_EQ(e.valid_end, 49u);
}

TEST(BaselineDifferentiatorTest, SavitzkyGolayExactOnPolynomialsIncludingTheEnds) {
  DifferentiatorOptions o;
  o.name = "savitzky-golay";
  o.savitzky_golay_window = 11;
  o.savitzky_golay_polynomial_order = 4;
  const auto d = MakeDifferentiator(o);
  const double tau = 0.01;
  auto f = [](double t) { return 1 + t - 2 * t * t + 0.5 * std::pow(t, 3) - std::pow(t, 4); };
  const auto e = d->Differentiate(Sampled(tau, 80, f), tau);
  for (std::size_t k = 0; k < 80; ++k) {
    const double t = static_cast<double>(k) * tau;
    EXPECT_NEAR(e.value[k], f(t), 1e-12);
    EXPECT_NEAR(e.first[k], 1 - 4 * t + 1.5 * t * t - 4 * std::pow(t, 3), 1e-9);
    EXPECT_NEAR(e.second[k], -4 + 3 * t - 12 * t * t, 1e-6);
  }
  EXPECT_EQ(e.valid_begin, 5u);
  EXPECT_EQ(e.half_width, 5);
}

TEST(BaselineDifferentiatorTest, AutomaticSavitzkyGolayWindowGrowsWithNoise) {
  const double tau = 1e-3;
  std::vector<double> clean = Sampled(tau, 6000, [](double t) { return std::sin(3 * t); });
  std::vector<double> noisy = clean;
  std::mt19937_64 generator(5);
  std::normal_distribution<double> noise(0.0, 1e-4);
  for (double& v : noisy) v += noise(generator);
  const int clean_half = AutomaticSavitzkyGolayHalfWidth(clean, tau, 4);
  const int noisy_half = AutomaticSavitzkyGolayHalfWidth(noisy, tau, 4);
  EXPECT_LT(clean_half, 10);
  EXPECT_GT(noisy_half, 5 * clean_half);
  EXPECT_NEAR(EstimateNoiseSigma(noisy), 1e-4, 1e-5);
}

TEST(ForwardBackwardTest, OddDerivativesChangeSignAndTheWholeRecordIsValid) {
  const double tau = 1e-3;
  DifferentiatorOptions o;
  o.order = 4;
  o.lipschitz = 3.0;
  o.mode = DifferentiationMode::kForwardBackward;
  // cos(t) + t: the backward pass starts with every derivative wrong.
  const auto e = MakeDifferentiator(o)->Differentiate(
      Sampled(tau, 20000, [](double t) { return std::cos(t) + t; }), tau);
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
}

TEST(ConvergenceIndexTest, FindsTheEndOfTheTransient) {
  LevantDifferentiator<3>::Options lo;
  lo.lipschitz = 2.0;
  DifferentiatorOptions o;
  o.order = 3;
  o.lipschitz = 2.0;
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

// The profile rule follows a decaying ringing: f = A e^{−t/T} sin(ω t) + a slow sine, so
// |f^(6)| ≈ A ω⁶ e^{−t/T} while the ringing dominates; the profile (safety 3 included)
// must stay within a factor of a few of 3 × that envelope, i.e. fall with it.
TEST(AutomaticLipschitzProfileTest, FollowsADecayingRingingEnvelope) {
  const double tau = 1.0 / 3000.0, omega = 2.0 * M_PI * 88.0, decay_s = 0.5, a = 4e-5;
  const std::size_t n = 24000;
  std::vector<double> f(n);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * tau;
    f[k] = a * std::exp(-t / decay_s) * std::sin(omega * t) + 1e-3 * std::sin(2.0 * M_PI * 0.5 * t);
  }
  const LipschitzProfile profile = AutomaticLipschitzProfile(f, tau, 5, 3.0);
  ASSERT_EQ(profile.lipschitz.size(), n);
  EXPECT_GT(profile.fall_samples, 0.0);
  for (double t : {0.5, 1.0, 2.0, 3.0, 4.0}) {
    const std::size_t k = static_cast<std::size_t>(t / tau);
    const double envelope = 3.0 * a * std::pow(omega, 6) * std::exp(-t / decay_s);
    EXPECT_GT(profile.lipschitz[k], envelope / 4.0) << "t " << t;
    EXPECT_LT(profile.lipschitz[k], envelope * 4.0) << "t " << t;
  }
  // Over 4 s the envelope falls by e^8 ≈ 3000; so does the profile.
  EXPECT_GT(profile.lipschitz[static_cast<std::size_t>(0.5 / tau)],
            300.0 * profile.lipschitz[static_cast<std::size_t>(4.0 / tau)]);
}

TEST(AutomaticLipschitzProfileTest, ConstantLAndOffAreTheConstantPath) {
  // "--lipschitz L" overrides: no profile, the given L.
  std::vector<double> f(6000);
  for (std::size_t k = 0; k < f.size(); ++k) {
    const double t = static_cast<double>(k) * 1e-3;
    f[k] = std::exp(-t) * std::sin(40.0 * t) + std::sin(t);
  }
  DifferentiatorOptions o;
  o.lipschitz = 5e4;
  const DerivativeEstimates given = MakeDifferentiator(o)->Differentiate(f, 1e-3);
  EXPECT_TRUE(given.lipschitz_profile.empty());
  EXPECT_EQ(given.lipschitz, 5e4);
  o.lipschitz = std::nan("");
  o.lipschitz_profile = LipschitzProfileUse::kOn;
  const DerivativeEstimates varying = MakeDifferentiator(o)->Differentiate(f, 1e-3);
  ASSERT_EQ(varying.lipschitz_profile.size(), f.size());
  EXPECT_EQ(varying.lipschitz,
            *std::max_element(varying.lipschitz_profile.begin(), varying.lipschitz_profile.end()));
  o.lipschitz_profile = LipschitzProfileUse::kOff;
  EXPECT_TRUE(MakeDifferentiator(o)->Differentiate(f, 1e-3).lipschitz_profile.empty());
}

TEST(DifferentiateRecordingTest, BuildsTheDatasetWithAConvergedWindow) {
  const Recording& r = Multisine(1e-6).recording;
  DifferentiatorOptions o;
  o.order = 3;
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
  off.lipschitz_profile = LipschitzProfileUse::kOff;
  const DifferentiatedDataset a = DifferentiateRecording(pulses, automatic);
  const DifferentiatedDataset b = DifferentiateRecording(pulses, off);
  EXPECT_NE(a.differentiator.find("(profile off: step torques)"), std::string::npos) << a.differentiator;
  EXPECT_EQ(b.differentiator.find("step torques"), std::string::npos) << b.differentiator;
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); k += 97) EXPECT_EQ(a.x[k], b.x[k]) << k;
  // `on` is the user's explicit choice and is kept.
  DifferentiatorOptions on = automatic;
  on.lipschitz_profile = LipschitzProfileUse::kOn;
  EXPECT_EQ(DifferentiateRecording(pulses, on).differentiator.find("step torques"), std::string::npos);
}

}  // namespace
}  // namespace hosmid
