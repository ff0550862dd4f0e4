#ifndef HOSMID_CORE_FILTERING_DIFFERENTIATOR_H_
#define HOSMID_CORE_FILTERING_DIFFERENTIATOR_H_

// Levant & Livne's filtering differentiator ("Robust exact filtering differentiators",
// Eur. J. Control 2020) of differentiation order n and filtering order n_f, for noisy
// records. With N = n + n_f, the non-recursive gains λ̃0 … λ̃N of order N, and
// ⌈w⌋^p = |w|^p sign(w):
//
//   ẇ_j = −λ̃_{N−j+1} L^{j/(N+1)} ⌈w_1⌋^{(N−j+1)/(N+1)} + w_{j+1},  j = 1 … n_f,
//         with w_{n_f+1} ≡ z_0 − f
//   ż_i = −λ̃_{n−i} L^{(n_f+i+1)/(N+1)} ⌈w_1⌋^{(n−i)/(N+1)} + z_{i+1},  i = 0 … n−1
//   ż_n = −λ̃_0 L sign(w_1)
//
// It is the order-N differentiator of the n_f-fold integral of f (w_1 is its output
// error), so L still bounds |f^(n+1)|; the integrals are never formed. Sensitivity to
// noise of mean zero falls as the filtering order rises (the noise enters integrated).
//
// Discretization (Levant & Livne): the w_j by explicit Euler, the z_i by Euler or with
// the Livne–Levant Taylor terms Σ_{j=1}^{n−i} τ^j/j! z_{i+j} (default), as in
// core/levant_differentiator.h. The output at sample k is z(k), from f(t_0) … f(t_{k−1}).

#include <array>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/differentiator_gains.h"
#include "core/levant_differentiator.h"

namespace hosmid {

template <int Order, int FilteringOrder>
class FilteringDifferentiator {
  static constexpr int kTotal = Order + FilteringOrder;
  static_assert(Order >= 1 && FilteringOrder >= 1 && kTotal <= kMaxDifferentiatorOrder,
                "filtering differentiator needs n ≥ 1, n_f ≥ 1, n + n_f ≤ 7");

 public:
  static constexpr int kOrder = Order;
  static constexpr int kFilteringOrder = FilteringOrder;
  /// z = [z0, …, zn]: estimates of f, f', …, f^(n).
  using StateVector = Eigen::Matrix<double, Order + 1, 1>;

  struct Options {
    // L ≥ sup |f^(n+1)|, (unit of f)/s^(n+1); scales the gains (Eq. 21).
    double lipschitz = 1.0;
    // Taylor terms on the z_i (default) or explicit Euler; the w_j are always Euler.
    Discretization discretization = Discretization::kTaylor;
    // Published gains of order n + n_f for L = 1 (docs/conventions.md §3), or kUser.
    GainSet gain_set = GainSet::kLevantYu2018;
    // Non-recursive λ̃0 … λ̃_{n+n_f} when gain_set == kUser.
    std::vector<double> user_gains;

    bool IsValid(std::string* why) const {
      typename LevantDifferentiator<kTotal>::Options equivalent;
      equivalent.lipschitz = lipschitz;
      equivalent.gain_set = gain_set;
      equivalent.user_gains = user_gains;
      return equivalent.IsValid(why);
    }
  };

  explicit FilteringDifferentiator(const Options& options = Options()) : options_(options) {
    std::string why;
    if (!options.IsValid(&why)) throw std::invalid_argument(why);
    const std::vector<double> g =
        internal::ResolveGains(options.gain_set, options.user_gains, kTotal);
    for (int i = 0; i <= kTotal; ++i) gains_[i] = g[i];
    set_lipschitz(options.lipschitz);
    Reset(0.0);
  }

  /// Gain of extended equation m (m < n_f: w_{m+1}; m ≥ n_f: z_{m−n_f}):
  /// k_m = λ̃_{N−m} L^{(m+1)/(N+1)}.
  void set_lipschitz(double lipschitz) {
    options_.lipschitz = lipschitz;
    for (int m = 0; m <= kTotal; ++m) {
      scaled_gains_[m] = gains_[kTotal - m] * std::pow(lipschitz, (m + 1.0) / (kTotal + 1.0));
    }
  }
  double lipschitz() const { return options_.lipschitz; }

  /// w = 0, z0 = f0, derivative estimates zero.
  void Reset(double f0) {
    w_.fill(0.0);
    z_.setZero();
    z_[0] = f0;
  }

  /// One step from the sample f_k and the step τ_k, s.
  void Update(double f, double step_s) { Step(f, step_s, scaled_gains_); }

  /// The same step with this sample's own L_k > 0 (time-varying L(t), as
  /// LevantDifferentiator::UpdateWithLipschitz): k_m = λ̃_{N−m} L_k^{(m+1)/(N+1)}.
  void UpdateWithLipschitz(double f, double step_s, double lipschitz) {
    Step(f, step_s, internal::GainsForLipschitz<kTotal>(gains_, lipschitz));
  }

  const StateVector& state() const { return z_; }
  double derivative(int i) const { return z_[i]; }
  /// w_1, the output error of the extended differentiator (zero when converged, noiseless).
  double filter_error() const { return w_[0]; }

 private:
  // One step with the gains k_m of the extended equations.
  void Step(double f, double step_s, const std::array<double, kTotal + 1>& gains) {
    const double e = w_[0];
    const double sign = internal::Sign(e);
    const double root = internal::RootOfMagnitude<kTotal + 1>(std::abs(e));
    std::array<double, kTotal + 1> powers;  // |w_1|^{j/(N+1)}
    powers[0] = 1.0;
    for (int j = 1; j <= kTotal; ++j) powers[j] = powers[j - 1] * root;
    const double tau_sign = step_s * sign;
    // w_j, ascending, from old values (w_{j+1}, z_0 not yet updated).
    for (int m = 0; m < FilteringOrder; ++m) {
      const double next = m + 1 < FilteringOrder ? w_[m + 1] : z_[0] - f;
      w_[m] += step_s * next - tau_sign * gains[m] * powers[kTotal - m];
    }
    if (options_.discretization == Discretization::kTaylor) {
      std::array<double, Order + 1> taylor;  // τ^j / j!
      taylor[0] = 1.0;
      for (int j = 1; j <= Order; ++j) taylor[j] = taylor[j - 1] * step_s / j;
      for (int i = 0; i < Order; ++i) {
        double drift = 0.0;
        for (int j = 1; j <= Order - i; ++j) drift += taylor[j] * z_[i + j];
        const int m = FilteringOrder + i;
        z_[i] += drift - tau_sign * gains[m] * powers[kTotal - m];
      }
    } else {
      for (int i = 0; i < Order; ++i) {
        const int m = FilteringOrder + i;
        z_[i] += step_s * z_[i + 1] - tau_sign * gains[m] * powers[kTotal - m];
      }
    }
    z_[Order] -= tau_sign * gains[kTotal];
  }

  Options options_;
  std::array<double, kTotal + 1> gains_{};
  std::array<double, kTotal + 1> scaled_gains_{};
  std::array<double, FilteringOrder> w_{};
  StateVector z_;
};

}  // namespace hosmid

#endif  // HOSMID_CORE_FILTERING_DIFFERENTIATOR_H_
