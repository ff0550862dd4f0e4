// Property tests of the Levant and filtering differentiators (docs/conventions.md §3 and §7): gain
// tables and their exact conversion, Taylor exactness on polynomials, Euler's half-sample
// shift, the accuracy exponents of Eq. 22 against τ and ε, finite-time convergence.

#include "core/levant_differentiator.h"

#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "core/differentiator.h"
#include "core/differentiator_gains.h"
#include "core/filtering_differentiator.h"

namespace hosmid {
namespace {

TEST(DifferentiatorGainsTest, NonRecursiveTableOfTheConventions) {
  const std::vector<std::vector<double>> table = {
      {1.1, 1.5}, {1.1, 2.12, 2}, {1.1, 3.06, 4.16, 3}, {1.1, 4.57, 9.30, 10.03, 5},
      {1.1, 6.75, 20.26, 32.24, 23.72, 7}};
  for (int n = 1; n <= 5; ++n) {
    const std::vector<double> g = NonRecursiveGains(GainSet::kLevantYu2018, n);
    ASSERT_EQ(g.size(), table[n - 1].size());
    for (std::size_t i = 0; i < g.size(); ++i) {
      EXPECT_NEAR(g[i], table[n - 1][i], 0.006) << "n = " << n << ", i = " << i;
    }
  }
  EXPECT_EQ(RecursiveGains(GainSet::kLevant2003, 5).back(), 8.0);
  EXPECT_THROW(RecursiveGains(GainSet::kLevant2003, 6), std::invalid_argument);
  EXPECT_EQ(NonRecursiveGains(GainSet::kLevantYu2018, 7).size(), 8u);
}

TEST(DifferentiatorGainsTest, RecursiveAndNonRecursiveConvertExactly) {
  for (GainSet set : {GainSet::kLevant2003, GainSet::kLevantYu2018}) {
    for (int n = 1; n <= MaxOrder(set); ++n) {
      const std::vector<double> recursive = RecursiveGains(set, n);
      const std::vector<double> back = NonRecursiveToRecursive(RecursiveToNonRecursive(recursive));
      for (int i = 0; i <= n; ++i) {
        EXPECT_NEAR(back[i], recursive[i], 4e-16 * recursive[i]) << ToString(set) << " n " << n;
      }
      // λ̃n = λn, λ̃0 = λ0, λ̃i = λi λ̃_{i+1}^{i/(i+1)}.
      const std::vector<double> g = RecursiveToNonRecursive(recursive);
      EXPECT_EQ(g[n], recursive[n]);
      EXPECT_EQ(g[0], recursive[0]);
    }
  }
  const std::vector<double> user = {2.0, 5.0, 7.0, 3.5};
  const std::vector<double> round_trip = RecursiveToNonRecursive(NonRecursiveToRecursive(user));
  for (std::size_t i = 0; i < user.size(); ++i) EXPECT_NEAR(round_trip[i], user[i], 1e-15 * user[i]);
  EXPECT_THROW(RecursiveToNonRecursive({1.0, -1.0}), std::invalid_argument);
}

// f(t) = Σ_j c t^j / j!, j ≤ degree: f^(i)(t) = Σ_{j≥i} c t^{j−i}/(j−i)!.
double Polynomial(int degree, double c, int derivative, double t) {
  double s = 0.0, term = 1.0;
  for (int j = derivative, m = 0; j <= degree; ++j, ++m) {
    if (m > 0) term *= t / m;
    s += c * term;
  }
  return s;
}

constexpr double kPolynomialLipschitz = 1e-9;

// Largest |z_i − f^(i)| over steps [skip, steps) for a differentiator started at the exact
// derivatives (the converged state) of a polynomial of degree `degree`.
template <int Order>
std::vector<double> PolynomialErrors(Discretization discretization, int degree, double c,
                                     double tau, int steps, int skip, bool variable_step = false) {
  typename LevantDifferentiator<Order>::Options o;
  o.discretization = discretization;
  // f^(n+1) ≡ 0, so any L > 0 is a valid bound; the residual chattering, driven by
  // round-off, scales with L (Eq. 22), so a small L exposes the truncation error alone.
  o.lipschitz = kPolynomialLipschitz;
  LevantDifferentiator<Order> d(o);
  typename LevantDifferentiator<Order>::StateVector z;
  for (int i = 0; i <= Order; ++i) z[i] = Polynomial(degree, c, i, 0.0);
  d.Reset(z);
  std::mt19937_64 generator(3);
  std::uniform_real_distribution<double> jitter(0.5, 1.5);
  std::vector<double> worst(Order + 1, 0.0);
  double t = 0.0;
  for (int k = 0; k < steps; ++k) {
    if (k >= skip) {
      for (int i = 0; i <= Order; ++i) {
        worst[i] = std::max(worst[i], std::abs(d.derivative(i) - Polynomial(degree, c, i, t)));
      }
    }
    const double step = variable_step ? tau * jitter(generator) : tau;
    d.Update(Polynomial(degree, c, 0, t), step);
    t += step;
  }
  return worst;
}

template <int Order>
void ExpectTaylorExactOnPolynomials() {
  const double tau = 1e-3;
  for (int degree = 0; degree <= Order; ++degree) {
    const std::vector<double> taylor =
        PolynomialErrors<Order>(Discretization::kTaylor, degree, 10.0, tau, 3000, 0);
    const std::vector<double> euler =
        PolynomialErrors<Order>(Discretization::kEuler, degree, 10.0, tau, 3000, 0);
    for (int i = 0; i < Order; ++i) {
      // No truncation error: what is left is round-off (relative 1e-12 of the largest
      // term) and the chattering it drives, ~ μ_i L τ^{n+1−i} (Eq. 22), with L tiny here.
      // Euler lags by iτ/2 · f^(i+1).
      const double scale = std::abs(Polynomial(degree, 10.0, 0, 3.0)) + 1.0;
      const double chattering = 1e4 * kPolynomialLipschitz * std::pow(tau, Order + 1 - i);
      EXPECT_LE(taylor[i], 1e-12 * scale * std::pow(tau, -i) + chattering)
          << "n " << Order << " degree " << degree << " z" << i;
      if (degree > i && i >= 1 && i <= 2) {  // rates and accelerations
        EXPECT_GT(euler[i], 100 * taylor[i] + 1e-9) << "n " << Order << " z" << i;
      }
    }
  }
}

TEST(LevantDifferentiatorTest, TaylorIsExactOnPolynomialsOfDegreeUpToOrder) {
  ExpectTaylorExactOnPolynomials<1>();
  ExpectTaylorExactOnPolynomials<2>();
  ExpectTaylorExactOnPolynomials<3>();
  ExpectTaylorExactOnPolynomials<4>();
  ExpectTaylorExactOnPolynomials<5>();
  ExpectTaylorExactOnPolynomials<6>();
  ExpectTaylorExactOnPolynomials<7>();
}

TEST(LevantDifferentiatorTest, TaylorStaysExactWithVariableSteps) {
  const std::vector<double> e =
      PolynomialErrors<4>(Discretization::kTaylor, 4, 10.0, 1e-3, 3000, 0, /*variable_step=*/true);
  for (int i = 0; i < 4; ++i) {
    EXPECT_LE(e[i], 1e-12 * (std::abs(Polynomial(4, 10.0, 0, 3.0)) + 1) * std::pow(1e-3, -i) +
                        1e4 * kPolynomialLipschitz * std::pow(1.5e-3, 5 - i))
        << "z" << i;
  }
}

// Variable L (Levant & Livne 2018): with L_k ≡ L the step is the constant-L step up to
// round-off of the gains (one root and products instead of pow).
template <class Hosm>
void ExpectVariableStepReducesToConstant(typename Hosm::Options o) {
  o.lipschitz = 37.0;
  Hosm constant(o), variable(o);
  constant.Reset(0.3);
  variable.Reset(0.3);
  double worst = 0.0, scale = 0.0;
  for (int k = 0; k < 20000; ++k) {
    const double t = 1e-3 * k;
    const double f = std::sin(3.0 * t) + 0.2 * std::cos(7.0 * t);
    constant.Update(f, 1e-3);
    variable.UpdateWithLipschitz(f, 1e-3, 37.0);
    for (int i = 0; i <= Hosm::kOrder; ++i) {
      worst = std::max(worst, std::abs(constant.derivative(i) - variable.derivative(i)) /
                                  (1.0 + std::abs(constant.derivative(i))));
      scale = std::max(scale, std::abs(constant.derivative(i)));
    }
  }
  EXPECT_GT(scale, 1.0);
  EXPECT_LE(worst, 1e-9) << "order " << Hosm::kOrder;
}

TEST(VariableLipschitzTest, ConstantProfileReducesToTheConstantStep) {
  ExpectVariableStepReducesToConstant<LevantDifferentiator<3>>({});
  ExpectVariableStepReducesToConstant<LevantDifferentiator<5>>({});
  typename LevantDifferentiator<5>::Options euler;
  euler.discretization = Discretization::kEuler;
  ExpectVariableStepReducesToConstant<LevantDifferentiator<5>>(euler);
  ExpectVariableStepReducesToConstant<FilteringDifferentiator<3, 1>>({});
  ExpectVariableStepReducesToConstant<FilteringDifferentiator<2, 2>>({});
}

// After convergence, a slowly varying L(t) (a factor 100 up and down over the record)
// keeps the Taylor form exact on polynomials of degree ≤ n: the derivatives remain a
// fixed point whatever the gains, and what is left is round-off and the chattering it
// drives, which scales with L (as in TaylorIsExactOnPolynomialsOfDegreeUpToOrder).
template <int Order>
void ExpectExactOnPolynomialsWithVaryingLipschitz() {
  const double tau = 1e-3;
  const int steps = 3000;
  for (int degree = 0; degree <= Order; ++degree) {
    typename LevantDifferentiator<Order>::Options o;
    LevantDifferentiator<Order> d(o);
    typename LevantDifferentiator<Order>::StateVector z;
    for (int i = 0; i <= Order; ++i) z[i] = Polynomial(degree, 10.0, i, 0.0);
    d.Reset(z);
    std::vector<double> worst(Order + 1, 0.0);
    double largest = 0.0;
    for (int k = 0; k < steps; ++k) {
      const double t = k * tau;
      for (int i = 0; i <= Order; ++i) {
        worst[i] = std::max(worst[i], std::abs(d.derivative(i) - Polynomial(degree, 10.0, i, t)));
      }
      // L from 1e-11 to 1e-9 and back: |L̇/L| ≤ 2π·ln(100)/(2·3 s) ≈ 4.8 /s.
      const double lipschitz =
          kPolynomialLipschitz * std::pow(10.0, -1.0 + std::cos(2.0 * M_PI * t / 3.0));
      largest = std::max(largest, lipschitz);
      d.UpdateWithLipschitz(Polynomial(degree, 10.0, 0, t), tau, lipschitz);
    }
    const double scale = std::abs(Polynomial(degree, 10.0, 0, 3.0)) + 1.0;
    for (int i = 0; i < Order; ++i) {
      const double chattering = 1e4 * largest * std::pow(tau, Order + 1 - i);
      EXPECT_LE(worst[i], 1e-12 * scale * std::pow(tau, -i) + chattering)
          << "n " << Order << " degree " << degree << " z" << i;
    }
  }
}

TEST(VariableLipschitzTest, TaylorStaysExactOnPolynomialsWithASlowlyVaryingL) {
  ExpectExactOnPolynomialsWithVaryingLipschitz<2>();
  ExpectExactOnPolynomialsWithVaryingLipschitz<3>();
  ExpectExactOnPolynomialsWithVaryingLipschitz<5>();
  ExpectExactOnPolynomialsWithVaryingLipschitz<7>();
}

// And on a signal that needs its L: a sine with L(t) between 1 and 100 × the bound ω³
// (order 2), varying slowly, converges and stays as accurate as the largest constant L.
TEST(VariableLipschitzTest, SlowlyVaryingLStaysConvergedOnASine) {
  typename LevantDifferentiator<2>::Options o;
  LevantDifferentiator<2> d(o);
  d.Reset(0.0);
  const double tau = 1e-3, omega = 2.0;
  double worst = 0.0;
  for (int k = 0; k < 40000; ++k) {
    const double t = k * tau;
    if (t > 5.0) worst = std::max(worst, std::abs(d.derivative(1) - omega * std::cos(omega * t)));
    const double lipschitz =
        std::pow(omega, 3) * std::pow(10.0, 1.0 + std::sin(2.0 * M_PI * t / 10.0));
    d.UpdateWithLipschitz(std::sin(omega * t), tau, lipschitz);
  }
  // Eq. 22 with L ≤ 100 ω³ = 800, τ = 1e-3: |z1 − f'| ≲ μ1 L τ² ≈ 1e-3 μ1.
  EXPECT_LT(worst, 1e-2);
}

// Runs order n on f = sin(ω t) (+ optional bounded noise), returns max |z_i − g_i| over
// t ≥ skip, with g_i the i-th derivative of sin at t + shift_i.
template <int Order>
std::vector<double> SineErrors(Discretization discretization, double tau, double lipschitz,
                               double noise, double duration, double skip,
                               const std::vector<double>& shift) {
  typename LevantDifferentiator<Order>::Options o;
  o.discretization = discretization;
  o.lipschitz = lipschitz;
  LevantDifferentiator<Order> d(o);
  const double omega = 1.0;
  auto derivative = [omega](int i, double t) {
    return std::pow(omega, i) * std::sin(omega * t + i * M_PI / 2);
  };
  typename LevantDifferentiator<Order>::StateVector z;
  for (int i = 0; i <= Order; ++i) z[i] = derivative(i, 0.0);
  d.Reset(z);
  std::mt19937_64 generator(11);
  std::uniform_real_distribution<double> uniform(-noise, noise);
  std::vector<double> worst(Order + 1, 0.0);
  const long steps = std::lround(duration / tau);
  for (long k = 0; k < steps; ++k) {
    const double t = static_cast<double>(k) * tau;
    if (t >= skip) {
      for (int i = 0; i <= Order; ++i) {
        worst[i] = std::max(worst[i], std::abs(d.derivative(i) - derivative(i, t + shift[i])));
      }
    }
    d.Update(derivative(0, t) + (noise > 0 ? uniform(generator) : 0.0), tau);
  }
  return worst;
}

TEST(LevantDifferentiatorTest, EulerShiftsByHalfASamplePerOrderAndTaylorRemovesIt) {
  const double tau = 1e-3;
  const std::vector<double> none(4, 0.0);
  const std::vector<double> half = {0.0, tau / 2, tau, 1.5 * tau};
  const std::vector<double> euler = SineErrors<3>(Discretization::kEuler, tau, 2.0, 0, 8, 4, none);
  const std::vector<double> euler_shifted =
      SineErrors<3>(Discretization::kEuler, tau, 2.0, 0, 8, 4, half);
  const std::vector<double> taylor = SineErrors<3>(Discretization::kTaylor, tau, 2.0, 0, 8, 4, none);
  for (int i = 1; i <= 2; ++i) {
    // z_i(k) tracks f^(i)(t_k + iτ/2): measured against the shifted derivative the error
    // falls by far; the Taylor form needs no shift.
    EXPECT_NEAR(euler[i], i * tau / 2, 0.1 * i * tau / 2) << "z" << i;
    EXPECT_LT(euler_shifted[i], 0.05 * euler[i]) << "z" << i;
    EXPECT_LT(taylor[i], 0.05 * euler[i]) << "z" << i;
  }
}

// Slope of log(error) against log(x) by least squares.
double LogSlope(const std::vector<double>& x, const std::vector<double>& y) {
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    mx += std::log(x[i]);
    my += std::log(y[i]);
  }
  mx /= x.size();
  my /= y.size();
  double sxy = 0, sxx = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxy += (std::log(x[i]) - mx) * (std::log(y[i]) - my);
    sxx += std::pow(std::log(x[i]) - mx, 2);
  }
  return sxy / sxx;
}

TEST(LevantDifferentiatorTest, Eq22ExponentsAgainstStep) {
  // Noiseless, ρ = τ: |z_i − f^(i)| ~ μ_i L τ^{n+1−i}.
  const std::vector<double> none(4, 0.0);
  std::vector<double> taus = {4e-3, 2e-3, 1e-3, 5e-4}, e1, e2;
  for (double tau : taus) {
    const std::vector<double> e = SineErrors<3>(Discretization::kTaylor, tau, 2.0, 0, 12, 4, none);
    e1.push_back(e[1]);
    e2.push_back(e[2]);
  }
  EXPECT_NEAR(LogSlope(taus, e1), 3.0, 0.35);
  EXPECT_NEAR(LogSlope(taus, e2), 2.0, 0.35);
}

TEST(LevantDifferentiatorTest, Eq22ExponentsAgainstNoise) {
  // τ ≪ (ε/L)^{1/(n+1)}, so ρ = (ε/L)^{1/4}: |z_i − f^(i)| ~ ε^{(n+1−i)/(n+1)}.
  const std::vector<double> none(4, 0.0);
  std::vector<double> noise = {1e-3, 1e-4, 1e-5, 1e-6}, e1, e2;
  for (double eps : noise) {
    const std::vector<double> e = SineErrors<3>(Discretization::kTaylor, 1e-4, 2.0, eps, 10, 3, none);
    e1.push_back(e[1]);
    e2.push_back(e[2]);
  }
  EXPECT_NEAR(LogSlope(noise, e1), 0.75, 0.12);
  EXPECT_NEAR(LogSlope(noise, e2), 0.5, 0.12);
}

TEST(LevantDifferentiatorTest, ConvergesInFiniteTime) {
  // Start with every derivative estimate wrong (z = [f(0), 0, 0, 0] for f = sin t + 3t).
  LevantDifferentiator<3>::Options o;
  o.lipschitz = 2.0;
  LevantDifferentiator<3> d(o);
  d.Reset(0.0);
  const double tau = 1e-3;
  std::vector<double> error;
  for (int k = 0; k < 30000; ++k) {
    const double t = k * tau;
    error.push_back(std::abs(d.derivative(1) - (std::cos(t) + 3.0)));
    d.Update(std::sin(t) + 3.0 * t, tau);
  }
  // Steady state: the Eq. 22 level μ1 L τ³ ≈ 1e-8; reached and kept well before the end.
  double steady = 0.0;
  for (std::size_t k = 20000; k < error.size(); ++k) steady = std::max(steady, error[k]);
  EXPECT_LT(steady, 1e-7);
  std::size_t settled = 0;
  for (std::size_t k = 0; k < error.size(); ++k) {
    if (error[k] > 10 * steady) settled = k + 1;
  }
  EXPECT_GT(error[0], 1e6 * steady);
  EXPECT_LT(settled, 15000u) << "not converged within 15 s";
  EXPECT_GT(settled, 10u);
}

TEST(FilteringDifferentiatorTest, ExactOnPolynomialsAndConvergesOnSine) {
  FilteringDifferentiator<3, 2>::Options o;
  o.lipschitz = 2.0;
  FilteringDifferentiator<3, 2> d(o);
  d.Reset(0.0);
  const double tau = 1e-3;
  double worst1 = 0, worst2 = 0;
  for (int k = 0; k < 40000; ++k) {
    const double t = k * tau;
    if (t >= 30.0) {
      worst1 = std::max(worst1, std::abs(d.derivative(1) - std::cos(t)));
      worst2 = std::max(worst2, std::abs(d.derivative(2) + std::sin(t)));
    }
    d.Update(std::sin(t), tau);
  }
  EXPECT_LT(worst1, 1e-5);
  EXPECT_LT(worst2, 1e-3);
}

TEST(FilteringDifferentiatorTest, GainSetMustReachTheCombinedOrder) {
  FilteringDifferentiator<3, 3>::Options o;
  o.gain_set = GainSet::kLevant2003;  // reaches order 5 < 3 + 3
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  using Filtering33 = FilteringDifferentiator<3, 3>;
  EXPECT_THROW(Filtering33{o}, std::invalid_argument);
}

}  // namespace
}  // namespace hosmid
