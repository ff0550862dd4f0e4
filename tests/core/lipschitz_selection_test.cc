// The automatic L (core/lipschitz_selection.h): the bound of known signals, the floor, the
// fall limit, the time-varying profile and when it is used, and the forward/backward
// refinement.

#include "core/lipschitz_selection.h"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <vector>

#include <gtest/gtest.h>

#include "core/differentiator.h"

namespace hosmid {
namespace {

// f = a sin(ω t) sampled every τ: sup |f^(n+1)| = a ω^(n+1).
std::vector<double> Sine(double a, double omega, double tau, std::size_t n) {
  std::vector<double> f(n);
  for (std::size_t k = 0; k < n; ++k) f[k] = a * std::sin(omega * static_cast<double>(k) * tau);
  return f;
}

// An 88 Hz ringing of amplitude a decaying with decay_s on a slow sine (a decaying
// nutation): |f^(6)| ≈ a ω⁶ e^{−t/decay_s} while the ringing dominates.
std::vector<double> DecayingRinging(double tau, std::size_t n, double a, double decay_s) {
  const double omega = 2.0 * M_PI * 88.0;
  std::vector<double> f(n);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * tau;
    f[k] = a * std::exp(-t / decay_s) * std::sin(omega * t) + 1e-3 * std::sin(2.0 * M_PI * 0.5 * t);
  }
  return f;
}

TEST(AutomaticLipschitzTest, BoundOfASineIsItsAmplitudeTimesOmegaToTheNPlusOne) {
  const double tau = 1e-3, a = 1e-3, omega = 2.0 * M_PI * 2.0;
  const std::vector<double> f = Sine(a, omega, tau, 5000);
  for (int order : {2, 3, 5}) {
    const double truth = a * std::pow(omega, order + 1);
    // Safety factor 1: the estimated bound itself (the 99th percentile of |f^(n+1)|,
    // a cos(π/200) ≈ 0.99988 of the peak for a sine).
    EXPECT_NEAR(AutomaticLipschitz(f, tau, order, 1.0) / truth, 1.0, 1e-2) << "order " << order;
    EXPECT_NEAR(AutomaticLipschitz(f, tau, order, 3.0) / truth, 3.0, 3e-2) << "order " << order;
  }
}

TEST(AutomaticLipschitzTest, BoundOfAPolynomialOfDegreeNPlusOneIsItsConstantDerivative) {
  // f = c t³ / 6 + t² − t: f''' ≡ c for order n = 2, the Savitzky–Golay estimate of
  // polynomial order n + 3 is exact on it.
  const double tau = 1e-3, c = 2.5;
  std::vector<double> f(4000);
  for (std::size_t k = 0; k < f.size(); ++k) {
    const double t = static_cast<double>(k) * tau;
    f[k] = c * t * t * t / 6.0 + t * t - t;
  }
  EXPECT_NEAR(AutomaticLipschitz(f, tau, 2, 3.0), 3.0 * c, 1e-3 * 3.0 * c);
}

TEST(AutomaticLipschitzTest, AConstantRecordGetsThePositiveFloor) {
  const double tau = 1e-3, level = 0.25;
  const std::vector<double> f(2000, level);
  for (int order : {2, 5}) {
    EXPECT_DOUBLE_EQ(AutomaticLipschitz(f, tau, order, 3.0),
                     1e-12 * level * std::pow(tau, -(order + 1.0)))
        << "order " << order;
  }
  EXPECT_GT(AutomaticLipschitz(std::vector<double>(2000, 0.0), tau, 3, 3.0), 0.0);
}

TEST(LimitLipschitzFallTest, ASpikeFallsByAFactorEPerTSamplesEitherWay) {
  const double fall_samples = 25.0;
  std::vector<double> l(400, 0.0);
  l[150] = 1e6;
  LimitLipschitzFall(fall_samples, &l);
  for (std::size_t k = 0; k < l.size(); ++k) {
    const double distance = std::abs(static_cast<double>(k) - 150.0);
    EXPECT_NEAR(l[k] / (1e6 * std::exp(-distance / fall_samples)), 1.0, 1e-12) << k;
  }
  // A rise is not limited (larger gains are always safe) but is anticipated: before the
  // step the profile already rises, by at most e per T samples.
  std::vector<double> step(400, 1.0);
  std::fill(step.begin() + 300, step.end(), 100.0);
  LimitLipschitzFall(fall_samples, &step);
  EXPECT_EQ(step[300], 100.0);
  EXPECT_EQ(step[399], 100.0);
  EXPECT_NEAR(step[250] / (100.0 * std::exp(-50.0 / fall_samples)), 1.0, 1e-12);
  EXPECT_EQ(step[0], 1.0);  // 100 e^{−300/25} < 1
}

// The profile rule follows a decaying ringing: f = A e^{−t/T} sin(ω t) + a slow sine, so
// |f^(6)| ≈ A ω⁶ e^{−t/T} while the ringing dominates; the profile (safety 3 included)
// must stay within a factor of a few of 3 × that envelope, i.e. fall with it.
TEST(AutomaticLipschitzProfileTest, FollowsADecayingRingingEnvelope) {
  const double tau = 1.0 / 3000.0, omega = 2.0 * M_PI * 88.0, decay_s = 0.5, a = 4e-5;
  const std::size_t n = 24000;
  const std::vector<double> f = DecayingRinging(tau, n, a, decay_s);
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

TEST(AutomaticLipschitzProfileTest, IsUsedAutomaticallyOnlyWhereTheBoundVariesTenfold) {
  LevantOptions o;  // levant 5, profile auto
  o.hosm.refine_lipschitz = false;
  const HosmPassFunction pass = HosmPassFor(o.order, 0);
  ASSERT_NE(pass, nullptr);
  const double tau = 1.0 / 3000.0;
  auto choose = [&](const std::vector<double>& f) {
    const std::vector<double> reversed(f.rbegin(), f.rend());
    return ChooseLipschitz(o.hosm, o.order, pass, f, reversed, tau);
  };
  // A stationary sine: its local bound is constant, one L.
  const std::vector<double> sine = Sine(1e-3, 2.0 * M_PI * 3.0, tau, 12000);
  const LipschitzProfile flat = AutomaticLipschitzProfile(sine, tau, 5, 3.0);
  const auto [low, high] = std::minmax_element(flat.lipschitz.begin(), flat.lipschitz.end());
  EXPECT_LT(*high, 10.0 * *low);
  const LipschitzChoice constant = choose(sine);
  EXPECT_TRUE(constant.profile.empty());
  EXPECT_EQ(constant.scale, AutomaticLipschitz(sine, tau, 5, 3.0));
  // A decaying ringing: L(t), unrefined = the profile itself.
  const std::vector<double> ringing = DecayingRinging(tau, 12000, 4e-5, 0.5);
  const LipschitzChoice varying = choose(ringing);
  EXPECT_EQ(varying.scale, 1.0);
  EXPECT_EQ(varying.profile, AutomaticLipschitzProfile(ringing, tau, 5, 3.0).lipschitz);
  ASSERT_EQ(varying.profile_reversed.size(), varying.profile.size());
  EXPECT_EQ(varying.profile_reversed.front(), varying.profile.back());
  // off: one L even there; on: L(t) even for the sine.
  o.hosm.lipschitz_profile = LipschitzProfileUse::kOff;
  EXPECT_TRUE(choose(ringing).profile.empty());
  o.hosm.lipschitz_profile = LipschitzProfileUse::kOn;
  EXPECT_EQ(choose(sine).profile.size(), sine.size());
}

// A slow sine carrying a 1e-9 ringing at 88 Hz (what the fade-in rings on the noiseless
// multisine): the ringing sets sup |f^(6)| ≈ 3e7 /s⁶, 30 000× the slow content's 1e3, so
// L0 = 3 × bound makes order 5 chatter far above what the estimates need. The refinement
// must choose a smaller L of the grid L0 · 3^j (measured: 3^−4 L0), and that L must be
// more accurate against the exact derivative (measured: 5.8e-6 → 7.2e-8 RMS).
TEST(LipschitzRefinementTest, ChoosesASmallerMoreAccurateLOnANoiselessRecord) {
  const double tau = 1.0 / 3000.0, omega = 2.0 * M_PI * 0.5, fast = 2.0 * M_PI * 88.0;
  const std::size_t n = 18000;
  std::vector<double> f(n), rate(n);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * tau;
    f[k] = std::sin(omega * t) + 1e-9 * std::sin(fast * t);
    rate[k] = omega * std::cos(omega * t) + 1e-9 * fast * std::cos(fast * t);
  }
  const std::vector<double> reversed(f.rbegin(), f.rend());
  LevantOptions o;
  o.hosm.lipschitz_profile = LipschitzProfileUse::kOff;
  const HosmPassFunction pass = HosmPassFor(o.order, 0);
  const double initial = AutomaticLipschitz(f, tau, o.order, o.hosm.lipschitz_safety_factor);
  const double refined = ChooseLipschitz(o.hosm, o.order, pass, f, reversed, tau).scale;
  o.hosm.refine_lipschitz = false;
  EXPECT_EQ(ChooseLipschitz(o.hosm, o.order, pass, f, reversed, tau).scale, initial);
  EXPECT_LT(refined, initial / 10.0);
  const double steps = std::log(refined / initial) / std::log(3.0);
  EXPECT_NEAR(steps, std::round(steps), 1e-9);
  // RMS rate error over the middle half with each L, given explicitly.
  auto rate_error = [&](double lipschitz) {
    DifferentiatorOptions fixed;
    fixed.hosm.lipschitz = lipschitz;
    const DerivativeEstimates e = MakeDifferentiator(fixed)->Differentiate(f, tau);
    double sum = 0.0;
    for (std::size_t k = n / 4; k < n - n / 4; ++k) sum += std::pow(e.first[k] - rate[k], 2);
    return std::sqrt(sum / static_cast<double>(n - 2 * (n / 4)));
  };
  std::cout << "  L0 " << initial << " refined " << refined << ": rate errors " << rate_error(initial)
            << " -> " << rate_error(refined) << "\n";
  EXPECT_LT(rate_error(refined), rate_error(initial) / 10.0);
}

TEST(AutomaticLipschitzProfileTest, ConstantLAndOffAreTheConstantPath) {
  // "--lipschitz L" overrides: no profile, the given L.
  std::vector<double> f(6000);
  for (std::size_t k = 0; k < f.size(); ++k) {
    const double t = static_cast<double>(k) * 1e-3;
    f[k] = std::exp(-t) * std::sin(40.0 * t) + std::sin(t);
  }
  DifferentiatorOptions o;
  o.hosm.lipschitz = 5e4;
  const DerivativeEstimates given = MakeDifferentiator(o)->Differentiate(f, 1e-3);
  EXPECT_TRUE(given.lipschitz_profile.empty());
  EXPECT_EQ(given.lipschitz, 5e4);
  o.hosm.lipschitz = std::nan("");
  o.hosm.lipschitz_profile = LipschitzProfileUse::kOn;
  const DerivativeEstimates varying = MakeDifferentiator(o)->Differentiate(f, 1e-3);
  ASSERT_EQ(varying.lipschitz_profile.size(), f.size());
  EXPECT_EQ(varying.lipschitz,
            *std::max_element(varying.lipschitz_profile.begin(), varying.lipschitz_profile.end()));
  o.hosm.lipschitz_profile = LipschitzProfileUse::kOff;
  EXPECT_TRUE(MakeDifferentiator(o)->Differentiate(f, 1e-3).lipschitz_profile.empty());
}

}  // namespace
}  // namespace hosmid
