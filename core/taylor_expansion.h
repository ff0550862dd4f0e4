#ifndef HOSMID_CORE_TAYLOR_EXPANSION_H_
#define HOSMID_CORE_TAYLOR_EXPANSION_H_

// Taylor expansion in time of the solution of the nonlinear model of docs/conventions.md §1 under a
// constant (zero-order-held) torque, by automatic Taylor differentiation:
//
//   x(t_k + s) = Σ_{j=0..Q} x_j s^j + O(s^{Q+1}),   x_0 = x(t_k),
//   x_{j+1} = [f(x(·), u)]_j / (j + 1),
//
// where [g]_j is the j-th Taylor coefficient of g(x(t_k + s)). Every intermediate of
// the right-hand side (sin θ, cos θ, the products and the division by
// Jz − D sin²θ) is propagated as a truncated series with the usual recurrences
//
//   (a b)_j = Σ_{i=0..j} a_i b_{j−i}
//   (a / b)_j = (a_j − Σ_{i=1..j} b_i (a/b)_{j−i}) / b_0
//   sin θ, cos θ:  S_j = (1/j) Σ_{i=1..j} i θ_i C_{j−i},  C_j = −(1/j) Σ_{i=1..j} i θ_i S_{j−i}
//
// so the cost is O(Q²) and the coefficients are exact up to round-off. The simulator
// (solvers/simulator.h) integrates only the deviation x − Σ x_j s^j with CVODE; see
// there. Templated on the scalar so that it can be differentiated.

#include <array>
#include <cmath>

#include "core/dynamics.h"

namespace hosmid {

/// Highest supported expansion order Q.
inline constexpr int kMaxTaylorOrder = 16;

template <typename T>
struct TaylorExpansion {
  // coefficients[c][j]: coefficient of s^j of state component c (x = [θ, θ̇, ψ, ψ̇]).
  std::array<std::array<T, kMaxTaylorOrder + 1>, 4> coefficients{};
  int order = 0;  // Q

  /// Σ_j x_j s^j and its time derivative Σ_j j x_j s^{j−1} (Horner), s in s.
  void Evaluate(const T& s, State<T>* value, State<T>* derivative) const {
    for (int c = 0; c < 4; ++c) {
      T v = coefficients[c][order];
      T d = T(order) * coefficients[c][order];
      for (int j = order - 1; j >= 0; --j) {
        v = v * s + coefficients[c][j];
        if (j > 0) d = d * s + T(j) * coefficients[c][j];
      }
      if (order == 0) d = T(0.0);
      (*value)[c] = v;
      (*derivative)[c] = d;
    }
  }
};

/// The order-`order` Taylor expansion of x(t_k + s) from x(t_k) = x0 under the constant
/// torques tau1, tau2 (N·m). Requires 0 ≤ order ≤ kMaxTaylorOrder (checked by callers).
template <typename T>
TaylorExpansion<T> ExpandSolution(const State<T>& x0, const T& tau1, const T& tau2,
                                  const ModelParameters<T>& p, int order) {
  using std::cos;
  using std::sin;
  using Series = std::array<T, kMaxTaylorOrder + 1>;
  TaylorExpansion<T> out;
  out.order = order;
  Series& theta = out.coefficients[0];
  Series& theta_d = out.coefficients[1];
  Series& psi = out.coefficients[2];
  Series& psi_d = out.coefficients[3];
  for (int c = 0; c < 4; ++c) out.coefficients[c][0] = x0[c];

  // Intermediates of the right-hand side (names as in core/dynamics.h).
  Series s{}, c{}, psi_d_c{}, psi_d2{}, sc{}, psi_d2_sc{}, theta_d_c{}, theta_d_psi_d{},
      sc_theta_d_psi_d{}, s2{}, psi_dd{};
  auto product = [](const Series& a, const Series& b, int j) {
    T sum = a[0] * b[j];
    for (int i = 1; i <= j; ++i) sum += a[i] * b[j - i];
    return sum;
  };
  for (int j = 0; j < order; ++j) {
    if (j == 0) {
      s[0] = sin(theta[0]);
      c[0] = cos(theta[0]);
    } else {
      T sum_s = T(0.0), sum_c = T(0.0);
      for (int i = 1; i <= j; ++i) {
        sum_s += T(i) * theta[i] * c[j - i];
        sum_c += T(i) * theta[i] * s[j - i];
      }
      s[j] = sum_s / T(j);
      c[j] = -sum_c / T(j);
    }
    psi_d_c[j] = product(psi_d, c, j);
    psi_d2[j] = product(psi_d, psi_d, j);
    sc[j] = product(s, c, j);
    psi_d2_sc[j] = product(psi_d2, sc, j);
    theta_d_c[j] = product(theta_d, c, j);
    theta_d_psi_d[j] = product(theta_d, psi_d, j);
    sc_theta_d_psi_d[j] = product(sc, theta_d_psi_d, j);
    s2[j] = product(s, s, j);
    // Pitch: Jy θ̈ = τ1 − k1 θ − k2 θ̇ − h ψ̇ cos θ − D ψ̇² sin θ cos θ.
    T pitch = -p.k1 * theta[j] - p.k2 * theta_d[j] - p.h * psi_d_c[j] - p.D * psi_d2_sc[j];
    // Yaw: (Jz − D sin²θ) ψ̈ = τ2 − k3 ψ − k4 ψ̇ + h θ̇ cos θ + 2 D sin θ cos θ θ̇ ψ̇.
    T yaw = -p.k3 * psi[j] - p.k4 * psi_d[j] + p.h * theta_d_c[j] +
            T(2.0) * p.D * sc_theta_d_psi_d[j];
    if (j == 0) {
      pitch += tau1;
      yaw += tau2;
    }
    // Division by the series M = Jz − D sin²θ (M_0 = Jz − D s2_0, M_i = −D s2_i).
    for (int i = 1; i <= j; ++i) yaw += p.D * s2[i] * psi_dd[j - i];
    psi_dd[j] = yaw / (p.Jz - p.D * s2[0]);
    const T next = T(j + 1);
    theta[j + 1] = theta_d[j] / next;
    theta_d[j + 1] = pitch / p.Jy / next;
    psi[j + 1] = psi_d[j] / next;
    psi_d[j + 1] = psi_dd[j] / next;
  }
  return out;
}

}  // namespace hosmid

#endif  // HOSMID_CORE_TAYLOR_EXPANSION_H_
