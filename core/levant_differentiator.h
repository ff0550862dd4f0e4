#ifndef HOSMID_CORE_LEVANT_DIFFERENTIATOR_H_
#define HOSMID_CORE_LEVANT_DIFFERENTIATOR_H_

// Levant's arbitrary-order robust exact differentiator (Levant 2003; docs/conventions.md §3,
// Eqs. 18–22), non-recursive form of order n, with e = z0 − f and ⌈e⌋^p = |e|^p sign(e):
//
//   ż_i = −λ̃_{n−i} L^{(i+1)/(n+1)} ⌈e⌋^{(n−i)/(n+1)} + z_{i+1},   i = 0 … n−1
//   ż_n = −λ̃_0 L sign(e)
//
// L ≥ sup |f^(n+1)| (Eq. 21: gains designed for L = 1 are scaled by the powers of L
// above). After a finite transient, with noise bound ε and step τ (Eq. 22),
//   |z_i − f^(i)| ≤ μ_i L ρ^{n+1−i},   ρ = max(τ, (ε/L)^{1/(n+1)}).
//
// Discretizations, over one step τ_k = t_{k+1} − t_k (variable steps allowed):
//  - explicit Euler (the paper's): z_i(k+1) = z_i + τ_k (−k_i ⌈e⌋^… + z_{i+1}). Then
//    z_i(k) tracks f^(i)(t_k + iτ/2): a half-sample shift per order (docs/conventions.md §3).
//  - Livne & Levant 2014 Taylor terms (default): τ_k z_{i+1} is replaced by
//    Σ_{j=1}^{n−i} τ_k^j / j! · z_{i+j}, which is exact on polynomials of degree ≤ n and
//    restores the τ^{n+1−i} accuracy of Eq. 22.
//
// The output at sample k is z(k), computed from f(t_0) … f(t_{k−1}); Update(f_k, τ_k)
// then produces z(k+1). The hot loop has no allocation, no branch on the order, and a
// single fractional power per step: r = |e|^{1/(n+1)} (by square roots where the
// exponent allows, else one log and one exp), then |e|^{(n−i)/(n+1)} = r^{n−i} by products.

#include <array>
#include <cmath>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "core/differentiator_gains.h"

namespace hosmid {

enum class Discretization {
  kEuler,   // explicit Euler, the paper's (half-sample shift per derivative order)
  kTaylor,  // Livne & Levant 2014 Taylor terms (default)
};

std::string_view ToString(Discretization discretization);
/// "euler" | "taylor"; throws std::invalid_argument otherwise.
Discretization DiscretizationFromString(std::string_view name);

namespace internal {

/// |a|^{1/N} for a ≥ 0, with the cheapest form for each N (N = 2 … 8): square roots for
/// N = 2, 4, 8, else one log and one exp (measured faster than glibc's cbrt).
template <int N>
inline double RootOfMagnitude(double a) {
  static_assert(N >= 2 && N <= kMaxDifferentiatorOrder + 1);
  if constexpr (N == 2) {
    return std::sqrt(a);
  } else if constexpr (N == 4) {
    return std::sqrt(std::sqrt(a));
  } else if constexpr (N == 8) {
    return std::sqrt(std::sqrt(std::sqrt(a)));
  } else {
    return a > 0.0 ? std::exp(std::log(a) * (1.0 / N)) : 0.0;
  }
}

/// The correction gains k_i = λ̃_{N−i} L^{(i+1)/(N+1)}, i = 0 … N, of an N-th order
/// (possibly extended) differentiator for the Lipschitz constant L (Eq. 21), from one root
/// L^{1/(N+1)} and products; `unit_gains` = λ̃_0 … λ̃_N, for L = 1.
template <int N>
inline std::array<double, N + 1> GainsForLipschitz(const std::array<double, N + 1>& unit_gains,
                                                   double lipschitz) {
  const double root = RootOfMagnitude<N + 1>(lipschitz);
  std::array<double, N + 1> gains;
  double power = root;
  for (int i = 0; i <= N; ++i) {
    gains[i] = unit_gains[N - i] * power;
    power *= root;
  }
  return gains;
}

/// sign(e) as −1, 0, +1.
inline double Sign(double e) { return static_cast<double>((e > 0.0) - (e < 0.0)); }

/// The gains λ̃ of a (gain set, order), or the user's; throws std::invalid_argument.
std::vector<double> ResolveGains(GainSet set, const std::vector<double>& user_gains, int order);

}  // namespace internal

template <int Order>
class LevantDifferentiator {
  static_assert(Order >= 1 && Order <= kMaxDifferentiatorOrder,
                "Levant differentiator orders 1 to 7 are supported");

 public:
  static constexpr int kOrder = Order;
  /// z = [z0, …, zn]: estimates of f, f', …, f^(n).
  using StateVector = Eigen::Matrix<double, Order + 1, 1>;

  struct Options {
    // L ≥ sup |f^(n+1)|, (unit of f)/s^(n+1); scales the gains (Eq. 21).
    double lipschitz = 1.0;
    // Livne–Levant Taylor terms (default) or the paper's explicit Euler.
    Discretization discretization = Discretization::kTaylor;
    // Published gains for L = 1 (docs/conventions.md §3), or kUser.
    GainSet gain_set = GainSet::kLevantYu2018;
    // Non-recursive λ̃0 … λ̃n (for L = 1) when gain_set == kUser (Eqs. 18–19).
    std::vector<double> user_gains;

    bool IsValid(std::string* why) const {
      if (!(std::isfinite(lipschitz) && lipschitz > 0.0)) {
        if (why != nullptr) *why = "Lipschitz constant L must be finite and positive";
        return false;
      }
      if (gain_set == GainSet::kUser) return ValidGains(user_gains, Order, why);
      if (Order > MaxOrder(gain_set)) {
        if (why != nullptr) {
          *why = std::string("gain set ") + std::string(ToString(gain_set)) +
                 " does not reach order " + std::to_string(Order);
        }
        return false;
      }
      return true;
    }
  };

  /// Throws std::invalid_argument when !options.IsValid.
  explicit LevantDifferentiator(const Options& options = Options()) : options_(options) {
    std::string why;
    if (!options.IsValid(&why)) throw std::invalid_argument(why);
    const std::vector<double> g =
        internal::ResolveGains(options.gain_set, options.user_gains, Order);
    for (int i = 0; i <= Order; ++i) gains_[i] = g[i];
    set_lipschitz(options.lipschitz);
    z_.setZero();
  }

  /// Eq. 21: k_i = λ̃_{n−i} L^{(i+1)/(n+1)} multiplies the correction of equation i.
  void set_lipschitz(double lipschitz) {
    options_.lipschitz = lipschitz;
    for (int i = 0; i <= Order; ++i) {
      scaled_gains_[i] = gains_[Order - i] * std::pow(lipschitz, (i + 1.0) / (Order + 1.0));
    }
  }
  double lipschitz() const { return options_.lipschitz; }
  Discretization discretization() const { return options_.discretization; }
  /// The non-recursive gains λ̃0 … λ̃n for L = 1.
  const std::array<double, Order + 1>& gains() const { return gains_; }

  /// z0 = f0, all derivative estimates zero.
  void Reset(double f0) {
    z_.setZero();
    z_[0] = f0;
  }
  void Reset(const StateVector& z) { z_ = z; }

  /// z(k) → z(k+1) from the sample f_k = f(t_k) and the step τ_k = t_{k+1} − t_k, s.
  void Update(double f, double step_s) { Step(f, step_s, scaled_gains_); }

  /// The same step with this sample's own L_k > 0 (a time-varying L(t), Levant & Livne,
  /// "Globally convergent differentiators with variable gains", Int. J. Control 2018):
  /// k_i = λ̃_{n−i} L_k^{(i+1)/(n+1)}, formed from one root l = L_k^{1/(n+1)} and products
  /// l^{i+1}; lipschitz() and the constant gains are untouched. The condition on L(t) is
  /// the one of that paper: L(t) ≥ |f^(n+1)(t)| with a bounded logarithmic derivative
  /// |L̇/L| ≤ M. In the homogeneous error coordinates a change of L enters as a term
  /// linear in the errors (degree 0), which the degree −1 differentiator field dominates
  /// near the origin: a converged differentiator stays converged when L falls slowly
  /// (rising is always safe: larger gains). The rule that makes L(t) fall slowly enough
  /// is AutomaticLipschitzProfile (core/lipschitz_selection.h). With L_k ≡ lipschitz() the
  /// result equals Update's to round-off (the gains differ by the last bits of pow).
  void UpdateWithLipschitz(double f, double step_s, double lipschitz) {
    Step(f, step_s, internal::GainsForLipschitz<Order>(gains_, lipschitz));
  }

  const StateVector& state() const { return z_; }
  /// z_i, the estimate of f^(i) at the current sample.
  double derivative(int i) const { return z_[i]; }

 private:
  // One step with the correction gains k_i of equation i (Eq. 21); inlined into both
  // Update forms, so the constant-L path is the same code as before.
  void Step(double f, double step_s, const std::array<double, Order + 1>& gains) {
    const double e = z_[0] - f;
    const double sign = internal::Sign(e);
    const double root = internal::RootOfMagnitude<Order + 1>(std::abs(e));
    // powers[j] = |e|^{j/(n+1)}.
    std::array<double, Order + 1> powers;
    powers[0] = 1.0;
    for (int j = 1; j <= Order; ++j) powers[j] = powers[j - 1] * root;
    const double tau_sign = step_s * sign;
    if (options_.discretization == Discretization::kTaylor) {
      // taylor[j] = τ^j / j!.
      std::array<double, Order + 1> taylor;
      taylor[0] = 1.0;
      for (int j = 1; j <= Order; ++j) taylor[j] = taylor[j - 1] * step_s * kInverse[j];
      // Ascending i: z_{i+j}, j ≥ 1, are still the old values.
      for (int i = 0; i < Order; ++i) {
        double drift = 0.0;
        for (int j = 1; j <= Order - i; ++j) drift += taylor[j] * z_[i + j];
        z_[i] += drift - tau_sign * gains[i] * powers[Order - i];
      }
    } else {
      for (int i = 0; i < Order; ++i) {
        z_[i] += step_s * z_[i + 1] - tau_sign * gains[i] * powers[Order - i];
      }
    }
    z_[Order] -= tau_sign * gains[Order];
  }

  static constexpr std::array<double, 9> kInverse = {0.0,       1.0,       1.0 / 2.0,
                                                     1.0 / 3.0, 1.0 / 4.0, 1.0 / 5.0,
                                                     1.0 / 6.0, 1.0 / 7.0, 1.0 / 8.0};
  Options options_;
  std::array<double, Order + 1> gains_{};         // λ̃0 … λ̃n, for L = 1
  std::array<double, Order + 1> scaled_gains_{};  // k_i of equation i (Eq. 21)
  StateVector z_;
};

/// The first-order differentiator (super-twisting, n = 1).
using SuperTwistingDifferentiator = LevantDifferentiator<1>;

}  // namespace hosmid

#endif  // HOSMID_CORE_LEVANT_DIFFERENTIATOR_H_
