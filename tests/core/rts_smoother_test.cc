// The Rauch–Tung–Striebel smoother (core/rts_smoother.h), its forward Kalman filter and their registered
// differentiators: exact on polynomials of the model's degree without noise, error
// falling with the noise, the factory row, bad arguments.

#include "core/rts_smoother.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "core/differentiator.h"
#include "core/noise.h"

namespace hosmid {
namespace {

constexpr double kTau = 1e-3;  // s

// Largest |estimate − truth| over the record, relative to the truth's largest |value|.
double WorstRelative(const std::vector<double>& estimate, const std::vector<double>& truth) {
  double worst = 0.0, scale = 0.0;
  for (std::size_t k = 0; k < truth.size(); ++k) {
    worst = std::max(worst, std::abs(estimate[k] - truth[k]));
    scale = std::max(scale, std::abs(truth[k]));
  }
  return worst / scale;
}

struct Polynomial {
  std::vector<double> coefficients;  // c_0 + c_1 t + …
  double operator()(double t, int derivative) const {
    double s = 0.0;
    for (std::size_t q = static_cast<std::size_t>(derivative); q < coefficients.size(); ++q) {
      double falling = 1.0;
      for (int j = 0; j < derivative; ++j) falling *= static_cast<double>(q) - j;
      s += coefficients[q] * falling * std::pow(t, static_cast<double>(q) - derivative);
    }
    return s;
  }
};

// f, f', f'' of a fixed polynomial of degree m at n samples, step kTau.
struct PolynomialSamples {
  std::vector<double> value, first, second;
};
PolynomialSamples SampledPolynomial(int m, std::size_t n) {
  Polynomial p{{0.3, 2.0, -1.5, 0.7, -0.2, 0.05}};
  p.coefficients.resize(static_cast<std::size_t>(m) + 1);
  PolynomialSamples s{std::vector<double>(n), std::vector<double>(n), std::vector<double>(n)};
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * kTau;
    s.value[k] = p(t, 0);
    s.first[k] = p(t, 1);
    s.second[k] = p(t, 2);
  }
  return s;
}

// A polynomial of degree ≤ m is in the model's noise-free null space: the start fits it
// exactly, every innovation is zero, so the smoothed f, f', f'' are exact at every sample
// (ends included), whatever the estimated noise and process noise.
TEST(RtsSmootherTest, ExactOnPolynomialsOfTheModelDegreeWithoutNoise) {
  const std::size_t n = 4000;
  for (int m : {2, 3, 4, 5}) {
    const PolynomialSamples s = SampledPolynomial(m, n);
    const std::vector<double>& f = s.value;
    const std::vector<double>& first = s.first;
    const std::vector<double>& second = s.second;
    const RtsSmootherResult r = RtsSmooth(f, kTau, m);
    EXPECT_LT(WorstRelative(r.value, f), 1e-11) << "model order " << m;
    EXPECT_LT(WorstRelative(r.first, first), 1e-8) << "model order " << m;
    EXPECT_LT(WorstRelative(r.second, second), 1e-6) << "model order " << m;
  }
}

// The forward filter alone: exact on the same polynomials, and causal after its start.
TEST(KalmanFilterTest, ExactOnPolynomialsAndCausalAfterItsStart) {
  const std::size_t n = 4000;
  for (int m : {2, 3, 4, 5}) {
    const PolynomialSamples s = SampledPolynomial(m, n);
    const std::vector<double>& f = s.value;
    const std::vector<double>& first = s.first;
    const std::vector<double>& second = s.second;
    const RtsSmootherResult r = KalmanFilterEstimate(f, kTau, m);
    EXPECT_LT(WorstRelative(r.value, f), 1e-9) << "model order " << m;
    EXPECT_LT(WorstRelative(r.first, first), 1e-6) << "model order " << m;
    EXPECT_LT(WorstRelative(r.second, second), 1e-4) << "model order " << m;
    // Causal recursion from 4m + 1 on: a change at sample j moves the estimates before j
    // only through the record's σ and q (estimated from the whole record, as the HOSM's
    // automatic L is), far less than it moves x_j|j.
    const std::size_t begin = KalmanFilterCausalBegin(m);
    EXPECT_EQ(begin, static_cast<std::size_t>(4 * m + 1));
    const std::size_t j = n / 2;
    std::vector<double> changed = f;
    changed[j] += 1e-3;
    const RtsSmootherResult c = KalmanFilterEstimate(changed, kTau, m);
    double before = 0.0;
    for (std::size_t k = begin; k < j; ++k) {
      before = std::max(before, std::abs(c.first[k] - r.first[k]));
    }
    const double at = std::abs(c.first[j] - r.first[j]);  // f_j enters x_j|j
    EXPECT_GT(at, 1e3 * before) << "model order " << m;
  }
  DifferentiatorOptions o;
  o.kind = DifferentiatorKind::kKalman;
  o.order = FixedOrder{3};
  const auto d = MakeDifferentiator(o);
  EXPECT_EQ(d->name(), "kalman");
  std::vector<double> f(500);
  for (std::size_t k = 0; k < f.size(); ++k) f[k] = std::sin(static_cast<double>(k) * kTau);
  EXPECT_EQ(d->Differentiate(f, kTau).valid_begin, KalmanFilterCausalBegin(3));
  o.process_noise_factor = 0.0;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("process noise"), std::string::npos) << why;
}

// A signal outside the model's null space (a sum of sines) with white noise: the error of
// the smoothed rates and accelerations falls with σ, and at 1e-7 rad it is small.
TEST(RtsSmootherTest, ErrorFallsWithTheNoise) {
  const std::size_t n = 6000;
  std::vector<double> clean(n), first(n), second(n);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * kTau;
    clean[k] = 1e-2 * std::sin(2.0 * t + 0.3) + 4e-3 * std::sin(7.0 * t + 1.0);
    first[k] = 2e-2 * std::cos(2.0 * t + 0.3) + 2.8e-2 * std::cos(7.0 * t + 1.0);
    second[k] = -4e-2 * std::sin(2.0 * t + 0.3) - 0.196 * std::sin(7.0 * t + 1.0);
  }
  // Relative RMS over the middle 80 %.
  auto relative_rms = [](const std::vector<double>& e, const std::vector<double>& truth) {
    const std::size_t size = truth.size();
    double s = 0.0, f = 0.0;
    for (std::size_t k = size / 10; k < size - size / 10; ++k) {
      s += (e[k] - truth[k]) * (e[k] - truth[k]);
      f += truth[k] * truth[k];
    }
    return std::sqrt(s / f);
  };
  for (int m : {3, 4}) {
    double previous_rate = 0.0, previous_acceleration = 0.0;
    for (double sigma : {1e-4, 1e-5, 1e-6, 1e-7}) {
      std::mt19937_64 generator(5);
      std::vector<double> f = clean;
      AddGaussianNoise(sigma, &generator, &f);
      const RtsSmootherResult r = RtsSmooth(f, kTau, m);
      const double rate = relative_rms(r.first, first);
      const double acceleration = relative_rms(r.second, second);
      std::cout << "  model " << m << ", sigma " << sigma << ": rates " << rate
                << ", accelerations " << acceleration << ", sigma estimate " << r.noise_sigma
                << "\n";
      EXPECT_NEAR(r.noise_sigma, sigma, 0.1 * sigma);
      if (previous_rate > 0.0) {
        EXPECT_LT(rate, previous_rate) << "model " << m << ", sigma " << sigma;
        EXPECT_LT(acceleration, previous_acceleration) << "model " << m << ", sigma " << sigma;
      }
      previous_rate = rate;
      previous_acceleration = acceleration;
    }
    EXPECT_LT(previous_rate, 1e-3) << "model " << m << " at 1e-7";
    EXPECT_LT(previous_acceleration, 1e-2) << "model " << m << " at 1e-7";
  }
}

TEST(RtsSmootherTest, RejectsBadArguments) {
  const std::vector<double> f(1000, 0.5);
  EXPECT_THROW(RtsSmooth(f, kTau, 1), std::invalid_argument);
  EXPECT_THROW(RtsSmooth(f, kTau, 6), std::invalid_argument);
  EXPECT_THROW(RtsSmooth(f, kTau, 3, 0.0), std::invalid_argument);
  EXPECT_THROW(RtsSmooth(std::vector<double>(RtsSmootherMinimumSamples(3) - 1, 0.0), kTau, 3),
               std::invalid_argument);
  // A constant record (σ̂ at its floor, no derivative content) is reproduced.
  const RtsSmootherResult r = RtsSmooth(f, kTau, 3);
  EXPECT_NEAR(r.value[500], 0.5, 1e-13);
  EXPECT_NEAR(r.first[500], 0.0, 1e-9);
}

TEST(RtsSmootherDifferentiatorTest, IsRegisteredAndUsesTheModelOrder) {
  DifferentiatorOptions o;
  o.kind = DifferentiatorKind::kRtsSmoother;
  o.order = AutomaticOrder{};
  const auto d = MakeDifferentiator(o);
  EXPECT_EQ(d->name(), "rts-smoother");
  EXPECT_NE(d->Describe().find("tuned"), std::string::npos) << d->Describe();
  o.order = FixedOrder{3};
  EXPECT_NE(MakeDifferentiator(o)->Describe().find("constant jerk"), std::string::npos);
  o.order = FixedOrder{4};
  EXPECT_NE(MakeDifferentiator(o)->Describe().find("constant snap"), std::string::npos);
  o.order = FixedOrder{7};
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("rts-smoother"), std::string::npos) << why;
  o.order = FixedOrder{3};
  o.mode = DifferentiationMode::kForwardBackward;
  EXPECT_FALSE(o.IsValid(&why));
  // Through the interface: the whole record is valid and equals RtsSmooth.
  std::vector<double> f(2000);
  for (std::size_t k = 0; k < f.size(); ++k) f[k] = std::sin(3.0 * static_cast<double>(k) * kTau);
  o.mode = DifferentiationMode::kCausal;
  const DerivativeEstimates e = MakeDifferentiator(o)->Differentiate(f, kTau);
  const RtsSmootherResult r = RtsSmooth(f, kTau, 3);
  EXPECT_EQ(e.valid_begin, 0u);
  EXPECT_EQ(e.valid_end, f.size());
  EXPECT_EQ(e.first, r.first);
  EXPECT_EQ(e.second, r.second);
}

}  // namespace
}  // namespace hosmid
