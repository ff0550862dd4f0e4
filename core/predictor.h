#ifndef HOSMID_CORE_PREDICTOR_H_
#define HOSMID_CORE_PREDICTOR_H_

// The one-step predictor of the prediction-error fit (docs/output_error.md, "The noise
// model"): the nonlinear model in innovations form,
//
//   ŷ_k     = MeasuredAngles(x̂_k)                     (the prediction of sample k)
//   e_k     = ỹ_k − ŷ_k                               (its innovation)
//   x̂_k⁺    = x̂_k + M e_k                             (the correction, M: 4 × 2)
//   x̂_{k+1} = the model's ZOH step from x̂_k⁺ under torque k,
//
// with M the steady-state Kalman gain of the model linearized at rest (the nominal
// part: h, Jy, Jz, k1..k4, D) for a white torque disturbance w_k of variances
// q1 σ², q2 σ² on the two channels, held over each sample as the torque is, and white
// angle noise of variance σ² on both angles:
//
//   x_{k+1} = A x_k + Γ w_k,   y_k = C x_k + v_k,
//   P = A P Aᵀ + Γ diag(q1, q2) Γᵀ − A P Cᵀ (C P Cᵀ + I)⁻¹ C P Aᵀ,   M = P Cᵀ (C P Cᵀ + I)⁻¹
//
// (σ² cancels). A and Γ are central differences of one ZOH step at rest; P is the
// stabilizing solution, by the structure-preserving doubling algorithm. So the
// predictor is stable for any q > 0, and the fit estimates the two disturbance
// intensities (a gain K fitted freely found slowly growing, unobserved modes on 10 s).
// q → 0 is the output-error simulation; for a linear model this is MATLAB's grey-box
// PEM with the disturbance model of a torque noise.
//
// Templated on the scalar so that ceres::Jet flows through it (the gain's dependence on
// the parameters and on q is part of the fit's Jacobian).

#include <cmath>

#include <Eigen/Core>
#include <Eigen/LU>

#include "core/dynamics.h"
#include "core/zoh_integrator.h"

namespace hosmid {

/// The filter gain M (4 × 2): x̂⁺ = x̂ + M (ỹ − ŷ).
template <typename T>
using PredictorGain = Eigen::Matrix<T, 4, 2>;

/// The fitted noise-model columns (after x(t_0)): q1, q2, named as the result JSON and
/// the fit's coordinates name them.
inline constexpr int kDisturbanceSize = 2;
inline constexpr const char* kDisturbanceNames[kDisturbanceSize] = {"disturbance1", "disturbance2"};

/// RK4 steps of the linearization's ZOH step.
inline constexpr int kPredictorLinearizationSubsteps = 4;
/// Doubling iterations at most (each squares the closed loop's contraction).
inline constexpr int kMaxDoublingIterations = 64;

namespace predictor_detail {
inline double ScalarOf(double v) { return v; }
template <typename J>
double ScalarOf(const J& j) {
  return j.a;
}
}  // namespace predictor_detail

/// The steady-state prior covariance P (in units of the angle-noise variance σ²) and the
/// matrices it comes from: the model's (its nominal part) linearization at rest sampled
/// every sample_time_s, for the disturbance intensities q = (q1, q2) ≥ 0 (torque variance
/// over angle-noise variance, (N·m/rad)²).
template <typename T>
Eigen::Matrix<T, 4, 4> SteadyStatePriorCovariance(const ModelParameters<T>& model, const T& q1, const T& q2,
                                                  double sample_time_s) {
  using Matrix4 = Eigen::Matrix<T, 4, 4>;
  ModelParameters<T> p{model.h, model.Jy, model.Jz, model.k1, model.k2, model.k3, model.k4, model.D};
  // A and Γ by central differences of one step at rest (the odd part of the step is
  // linear up to third-order terms: relative error ~ε²).
  constexpr double kStateStep = 1e-6;  // rad, rad/s
  const Eigen::Matrix<T, 2, 1> zero_torque(T(0.0), T(0.0));
  auto step = [&](const State<T>& x, const Eigen::Matrix<T, 2, 1>& u) {
    return PropagateHeldInterval(x, u, p, sample_time_s, kPredictorLinearizationSubsteps);
  };
  Matrix4 a;
  for (int i = 0; i < 4; ++i) {
    State<T> plus = State<T>::Constant(T(0.0)), minus = plus;
    plus[i] = T(kStateStep);
    minus[i] = T(-kStateStep);
    a.col(i) = (step(plus, zero_torque) - step(minus, zero_torque)) / T(2.0 * kStateStep);
  }
  // Γ per unit torque, from a torque step scaled to the inertia so the motion stays small.
  Eigen::Matrix<T, 4, 2> gamma;
  const State<T> rest = State<T>::Constant(T(0.0));
  for (int j = 0; j < 2; ++j) {
    const double torque_step = kStateStep * predictor_detail::ScalarOf(j == 0 ? p.Jy : p.Jz) / sample_time_s;
    Eigen::Matrix<T, 2, 1> plus = zero_torque, minus = zero_torque;
    plus[j] = T(torque_step);
    minus[j] = T(-torque_step);
    gamma.col(j) = (step(rest, plus) - step(rest, minus)) / T(2.0 * torque_step);
  }
  // The filter Riccati equation is the control one with A → Aᵀ, B → Cᵀ (R = I): doubling
  // A_{j+1} = A_j W⁻¹ A_j, G_{j+1} = G_j + A_j W⁻¹ G_j A_jᵀ, H_{j+1} = H_j + A_jᵀ H_j W⁻¹ A_j,
  // W = I + G_j H_j, from A_0 = Aᵀ, G_0 = CᵀC, H_0 = Γ diag(q) Γᵀ; H_j → P.
  Matrix4 aj = a.transpose();
  Matrix4 g = Matrix4::Constant(T(0.0));
  g(0, 0) = T(1.0);
  g(2, 2) = T(1.0);
  Eigen::Matrix<T, 2, 2> q = Eigen::Matrix<T, 2, 2>::Constant(T(0.0));
  q(0, 0) = q1;
  q(1, 1) = q2;
  Matrix4 h = gamma * q * gamma.transpose();
  const Matrix4 identity = Matrix4::Identity();
  for (int iteration = 0; iteration < kMaxDoublingIterations; ++iteration) {
    const Matrix4 w_inverse = (identity + g * h).inverse();
    const Matrix4 next_a = aj * w_inverse * aj;
    const Matrix4 next_g = g + aj * w_inverse * g * aj.transpose();
    const Matrix4 next_h = h + aj.transpose() * h * w_inverse * aj;
    aj = next_a;
    g = next_g;
    h = next_h;
    double largest = 0.0;
    for (int i = 0; i < 16; ++i) largest = std::max(largest, std::abs(predictor_detail::ScalarOf(aj.data()[i])));
    if (largest < 1e-18) break;  // the closed loop's contraction over 2^j steps: converged
  }
  return (h + h.transpose()) * T(0.5);
}

/// The innovations' covariance S = C P Cᵀ + I (units of σ²) of P above.
template <typename T>
Eigen::Matrix<T, 2, 2> InnovationCovariance(const Eigen::Matrix<T, 4, 4>& prior) {
  Eigen::Matrix<T, 2, 2> s;
  s << prior(0, 0) + T(1.0), prior(0, 2), prior(2, 0), prior(2, 2) + T(1.0);
  return s;
}

/// M = P Cᵀ S⁻¹ of the model and intensities (SteadyStatePriorCovariance).
template <typename T>
PredictorGain<T> SteadyStateKalmanGain(const ModelParameters<T>& model, const T& q1, const T& q2,
                                       double sample_time_s) {
  const Eigen::Matrix<T, 4, 4> prior = SteadyStatePriorCovariance(model, q1, q2, sample_time_s);
  Eigen::Matrix<T, 4, 2> pc;
  pc.col(0) = prior.col(0);
  pc.col(1) = prior.col(2);
  return pc * InnovationCovariance(prior).inverse();
}

/// x += M e with e = [e_θ, e_ψ].
template <typename T>
void CorrectPredictedState(State<T>* x, const PredictorGain<T>& m, const T& e_theta, const T& e_psi) {
  for (int row = 0; row < 4; ++row) (*x)[row] += m(row, 0) * e_theta + m(row, 1) * e_psi;
}

}  // namespace hosmid

#endif  // HOSMID_CORE_PREDICTOR_H_
