#ifndef HOSMID_CORE_DYNAMICS_H_
#define HOSMID_CORE_DYNAMICS_H_

// The nonlinear gimbaled-gyroscope model of docs/conventions.md §1 (the role of the paper's
// Eqs. 1–6), templated on the scalar so that Ceres can differentiate through it, and
// its small-angle linearization (Eq. 7).
//
//   Jy θ̈ + h ψ̇ cos θ + D ψ̇² sin θ cos θ = τ1 − k1 θ − k2 θ̇
//   (Jz − D sin²θ) ψ̈ − h θ̇ cos θ − 2 D sin θ cos θ θ̇ ψ̇ = τ2 − k3 ψ − k4 ψ̇
//
// State x = [θ, θ̇, ψ, ψ̇] (rad, rad/s), input u = [τ1, τ2] (N·m).

#include <cmath>

#include <Eigen/Core>

#include "core/parameters.h"

namespace hosmid {

/// Model parameters in a scalar type T (double or ceres::Jet), D explicit.
template <typename T>
struct ModelParameters {
  T h, Jy, Jz, k1, k2, k3, k4, D;
};

template <typename T>
using State = Eigen::Matrix<T, 4, 1>;
using State4d = State<double>;
using Input2d = Eigen::Vector2d;

/// D = Jy unless p.D is set.
inline ModelParameters<double> ToModel(const Parameters& p) {
  return {p.h, p.Jy, p.Jz, p.k1, p.k2, p.k3, p.k4, p.inertia_difference()};
}

/// [θ̈, ψ̈] of the nonlinear model at state x under torques τ1, τ2.
template <typename T>
Eigen::Matrix<T, 2, 1> Accelerations(const State<T>& x, const T& tau1, const T& tau2,
                                     const ModelParameters<T>& p) {
  using std::cos;
  using std::sin;
  const T& theta = x[0];
  const T& theta_d = x[1];
  const T& psi = x[2];
  const T& psi_d = x[3];
  const T c = cos(theta);
  const T s = sin(theta);
  Eigen::Matrix<T, 2, 1> acc;
  acc[0] = (tau1 - p.k1 * theta - p.k2 * theta_d - p.h * psi_d * c - p.D * psi_d * psi_d * s * c) /
           p.Jy;
  acc[1] = (tau2 - p.k3 * psi - p.k4 * psi_d + p.h * theta_d * c +
            T(2.0) * p.D * s * c * theta_d * psi_d) /
           (p.Jz - p.D * s * s);
  return acc;
}

/// ẋ = f(x, u) of the nonlinear model.
template <typename T>
State<T> StateDerivative(const State<T>& x, const T& tau1, const T& tau2,
                         const ModelParameters<T>& p) {
  const Eigen::Matrix<T, 2, 1> acc = Accelerations(x, tau1, tau2, p);
  State<T> xdot;
  xdot << x[1], acc[0], x[3], acc[1];
  return xdot;
}

/// ẋ = A x + B u, the small-angle linearization (Eq. 7).
struct LinearModel {
  Eigen::Matrix4d A;
  Eigen::Matrix<double, 4, 2> B;
};

/// A, B of Eq. 7 at rest (D plays no role at first order).
LinearModel Linearize(const Parameters& p);

/// Nutation frequency h / √(Jy Jz), rad/s (≈ 554 rad/s for the paper's gyroscope).
double NutationFrequency(const Parameters& p);

/// ½ Jy θ̇² + ½ (Jz − D sin²θ) ψ̇², J; conserved with no springs, friction or torque.
double KineticEnergy(const State4d& x, const Parameters& p);

}  // namespace hosmid

#endif  // HOSMID_CORE_DYNAMICS_H_
