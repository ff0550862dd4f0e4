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
//
// Extensions (docs/model.md, "Model extensions"; each off unless its flag is set): the
// torque on each gimbal becomes τa + b − c·tanh(rate / v_s) (bias b, Coulomb friction
// c), τa the lagged command (T_a dτa/dt = τ_cmd − τa, handled by the integrators, which
// pass τa here), and the measured angles are θ + θ_off, ψ + ψ_off (MeasuredAngles).

#include <cmath>
#include <cstddef>
#include <iterator>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "core/parameters.h"
#include "core/sin_cos.h"
#include "core/tanh.h"

namespace hosmid {

/// Model parameters in a scalar type T (double or ceres::Jet), D explicit.
template <typename T>
struct ModelParameters {
  T h, Jy, Jz, k1, k2, k3, k4, D;
  // Extensions; each group is ignored unless its flag is set (the nominal model costs
  // nothing extra).
  T tau1_bias = T(0.0), tau2_bias = T(0.0);          // N·m
  T coulomb1 = T(0.0), coulomb2 = T(0.0);            // N·m
  T actuator_lag = T(0.0);                           // T_a, s (> 0 when has_lag)
  T theta_offset = T(0.0), psi_offset = T(0.0);      // rad
  T input_delay = T(0.0);                            // s (either sign)
  T tau1_gain = T(1.0), tau2_gain = T(1.0);          // dimensionless
  T tau1_limit = T(0.0), tau2_limit = T(0.0);        // N·m (> 0 when has_saturation)
  double friction_velocity = Parameters::kDefaultFrictionVelocity;  // v_s, rad/s
  bool has_bias = false;
  bool has_friction = false;
  bool has_lag = false;
  bool has_offsets = false;
  bool has_delay = false;
  bool has_gain = false;
  bool has_saturation = false;
};

template <typename T>
using State = Eigen::Matrix<T, 4, 1>;
using State4d = State<double>;
using Input2d = Eigen::Vector2d;

/// Where a shooting interval of a multiple-shooting fit starts (docs/output_error.md,
/// "Segments"): its first sample's index in the record and x there, rad, rad/s.
struct SegmentStart {
  std::size_t begin = 0;
  State4d state = State4d::Zero();
};

/// The slot of parameter-table row `row` (core/parameters.h kParameterTable order) in
/// ModelParameters<T>: every converter to the model representation goes through it.
template <typename T>
T& ModelSlot(ModelParameters<T>& m, std::size_t row) {
  using M = ModelParameters<T>;
  static constexpr T M::*kSlots[] = {&M::h,          &M::Jy,         &M::Jz,          &M::k1,
                                     &M::k2,         &M::k3,         &M::k4,          &M::D,
                                     &M::theta_offset, &M::psi_offset, &M::tau1_bias,   &M::tau2_bias,
                                     &M::coulomb1,   &M::coulomb2,   &M::actuator_lag, &M::input_delay,
                                     &M::tau1_gain,  &M::tau2_gain,  &M::tau1_limit,  &M::tau2_limit};
  static_assert(std::size(kSlots) == kParameterTable.size(), "one slot per row of the parameter table");
  return m.*kSlots[row];
}

/// Appends m's numbers (every parameter-table slot, D, v_s) and group flags to `key`:
/// what a remembered answer about the model (core/memo.h) is keyed by.
inline void AppendModelKey(const ModelParameters<double>& m, std::vector<double>* key) {
  ModelParameters<double> copy = m;
  for (std::size_t row = 0; row < kParameterTable.size(); ++row) key->push_back(ModelSlot(copy, row));
  for (bool flag : {m.has_bias, m.has_friction, m.has_lag, m.has_offsets, m.has_delay, m.has_gain,
                    m.has_saturation}) {
    key->push_back(flag ? 1.0 : 0.0);
  }
  key->push_back(m.D);
  key->push_back(m.friction_velocity);
}

/// The on-flag of an extension group in ModelParameters<T>.
template <typename T>
bool& GroupFlag(ModelParameters<T>& m, ModelExtension e) {
  switch (e) {
    case ModelExtension::kOffsets: return m.has_offsets;
    case ModelExtension::kBias: return m.has_bias;
    case ModelExtension::kFriction: return m.has_friction;
    case ModelExtension::kLag: return m.has_lag;
    case ModelExtension::kDelay: return m.has_delay;
    case ModelExtension::kGain: return m.has_gain;
    case ModelExtension::kSaturation: return m.has_saturation;
  }
  return m.has_offsets;  // not reached
}

/// D = Jy unless p.D is set; each extension group on when any of its parameters is set
/// (a lag of 0 is no lag; a missing limit is none, a missing gain 1).
inline ModelParameters<double> ToModel(const Parameters& p) {
  ModelParameters<double> m{};
  for (std::size_t row = 0; row < kParameterTable.size(); ++row) {
    const ParameterInfo& info = kParameterTable[row];
    if (info.core != nullptr) {
      ModelSlot(m, row) = p.*info.core;
    } else if (info.kind == ParameterKind::kInertiaDifference) {
      ModelSlot(m, row) = p.inertia_difference();
    } else {
      const std::optional<double>& v = p.*info.optional;
      if (v.has_value()) {
        ModelSlot(m, row) = *v;
        GroupFlag(m, info.extension) = true;
      }
    }
  }
  m.has_lag = p.actuator_lag.value_or(0.0) > 0.0;
  // A group given in part (a parameters file with tau1_limit alone): its other channel
  // neither clipped nor scaled.
  if (m.has_saturation && !p.tau1_limit) m.tau1_limit = std::numeric_limits<double>::infinity();
  if (m.has_saturation && !p.tau2_limit) m.tau2_limit = std::numeric_limits<double>::infinity();
  if (m.has_gain && !p.tau1_gain) m.tau1_gain = 1.0;
  if (m.has_gain && !p.tau2_gain) m.tau2_gain = 1.0;
  m.friction_velocity = p.friction_velocity;
  return m;
}

/// The command of a row as the actuator applies it, before the lag and the delay: the
/// saturation clips it at ±limit, then the gain scales it, τ = g · clip(u, L) per channel
/// (each group costs nothing when it is off), N·m.
template <typename T>
Eigen::Matrix<T, 2, 1> ActuatorCommand(double u1, double u2, const ModelParameters<T>& p) {
  Eigen::Matrix<T, 2, 1> c{T(u1), T(u2)};
  if (p.has_saturation) {
    const T* limits[2] = {&p.tau1_limit, &p.tau2_limit};
    const double u[2] = {u1, u2};
    for (int i = 0; i < 2; ++i) {
      if (u[i] > *limits[i]) c[i] = *limits[i];
      if (u[i] < -*limits[i]) c[i] = -*limits[i];
    }
  }
  if (p.has_gain) {
    c[0] *= p.tau1_gain;
    c[1] *= p.tau2_gain;
  }
  return c;
}

/// The model without any extension (the nominal part of p).
template <typename T>
ModelParameters<T> NominalPart(const ModelParameters<T>& p) {
  return {p.h, p.Jy, p.Jz, p.k1, p.k2, p.k3, p.k4, p.D};
}

/// [θ + θ_off, ψ + ψ_off] (the offsets only when has_offsets), rad.
template <typename T>
Eigen::Matrix<T, 2, 1> MeasuredAngles(const Eigen::Matrix<T, 4, 1>& x, const ModelParameters<T>& p) {
  Eigen::Matrix<T, 2, 1> y(x[0], x[2]);
  if (p.has_offsets) {
    y[0] += p.theta_offset;
    y[1] += p.psi_offset;
  }
  return y;
}

/// The torques acting on the gimbals besides the springs and viscous friction: the
/// applied τa plus the bias minus the Coulomb friction at the gimbal rates, N·m.
template <typename T>
Eigen::Matrix<T, 2, 1> NetTorques(const T& theta_d, const T& psi_d, const T& tau1, const T& tau2,
                                  const ModelParameters<T>& p) {
  Eigen::Matrix<T, 2, 1> u(tau1, tau2);
  if (p.has_bias) {
    u[0] += p.tau1_bias;
    u[1] += p.tau2_bias;
  }
  if (p.has_friction) {
    const double inverse_velocity = 1.0 / p.friction_velocity;
    u[0] -= p.coulomb1 * Tanh(T(theta_d * inverse_velocity));
    u[1] -= p.coulomb2 * Tanh(T(psi_d * inverse_velocity));
  }
  return u;
}

/// [θ̈, ψ̈] of the nominal model at state x under the net torques τ1, τ2 (N·m).
template <typename T>
Eigen::Matrix<T, 2, 1> NominalAccelerations(const State<T>& x, const T& tau1, const T& tau2,
                                            const ModelParameters<T>& p) {
  const T& theta = x[0];
  const T& theta_d = x[1];
  const T& psi = x[2];
  const T& psi_d = x[3];
  T s, c;
  SinCos(theta, &s, &c);  // core/sin_cos.h
  Eigen::Matrix<T, 2, 1> acc;
  acc[0] = (tau1 - p.k1 * theta - p.k2 * theta_d - p.h * psi_d * c - p.D * psi_d * psi_d * s * c) /
           p.Jy;
  acc[1] = (tau2 - p.k3 * psi - p.k4 * psi_d + p.h * theta_d * c +
            T(2.0) * p.D * s * c * theta_d * psi_d) /
           (p.Jz - p.D * s * s);
  return acc;
}

/// [θ̈, ψ̈] of the model at state x under the applied torques τ1, τ2 (with lag: τa; the
/// bias and friction extensions are added here, and cost nothing when they are off).
template <typename T>
Eigen::Matrix<T, 2, 1> Accelerations(const State<T>& x, const T& applied1, const T& applied2,
                                     const ModelParameters<T>& p) {
  if (p.has_bias || p.has_friction) {
    const Eigen::Matrix<T, 2, 1> net = NetTorques(x[1], x[3], applied1, applied2, p);
    return NominalAccelerations(x, net[0], net[1], p);
  }
  return NominalAccelerations(x, applied1, applied2, p);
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
