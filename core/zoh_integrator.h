#ifndef HOSMID_CORE_ZOH_INTEGRATOR_H_
#define HOSMID_CORE_ZOH_INTEGRATOR_H_

// Fixed-step integration of the nonlinear model of docs/conventions.md §1 (core/dynamics.h) under
// zero-order-held torques, templated on the scalar so that ceres::Jet can flow through
// it (the output-error fit differentiates the whole trajectory this way).
//
// Torque sample k acts over [t_k, t_{k+1}) (docs/conventions.md §1). With the lag
// extension the applied torque τa(t) is the exact exponential response to that held
// command (LaggedTorque), evaluated at the RK4 stages. Each interval is split into
// `substeps` equal steps of the classical fourth-order Runge–Kutta method; the torque
// is constant inside the interval, so the right-hand side is smooth there and RK4 keeps
// its full order. No step ever straddles a torque jump.
//
// Accuracy (measured, docs/output_error.md): against the CVODE truth of
// solvers/simulator.h (rtol 1e-12), 10 s at 3 kHz of the multisine excitation, the
// worst angle error is below 1e-9 rad with 2 substeps; for the paper's gyroscope the
// global RK4 error is dominated by the phase error of the 554 rad/s nutation,
// ≈ N (ω Δt)^5 / (120 m^4) rad per rad of nutation amplitude.

#include <cstddef>
#include <vector>

#include <Eigen/Core>

#include "core/dynamics.h"
#include "core/excitation.h"
#include "core/parameters.h"

namespace hosmid {

// The RK4 step is the inner loop of every simulation, Jet sensitivity pass and CRLB:
// everything it calls (the model, ceres::Jet arithmetic, Eigen's fixed-size kernels) is
// inlined into it. Left to its heuristics GCC stops inlining those kernels once a
// translation unit instantiates the step for several Jet sizes (solvers/
// output_sensitivities.cc: 8, 12, 16, 20 dual parts): the Jet pass had become 4.5×
// slower (bench_simulation BM_OutputTrajectory/jacobian:1, 32 → 143 ms; 39 ms flattened,
// and the double-precision ZohIntegrator 12 → 7 ms).
#if defined(__GNUC__)
#define HOSMID_HOT_LOOP [[gnu::flatten]]
#else
#define HOSMID_HOT_LOOP
#endif

/// One classical RK4 step of length step_s; the applied torques at the step's start,
/// middle and end are given (equal for a held torque; the lag extension's τa(t)
/// otherwise), so that RK4 keeps its order under a smooth torque too. The step length is
/// a double, or a T where it depends on a fitted parameter (the delay's pieces).
template <typename T, typename Step = double>
HOSMID_HOT_LOOP State<T> RungeKutta4Step(const State<T>& x, const Eigen::Matrix<T, 2, 1>& u_begin,
                         const Eigen::Matrix<T, 2, 1>& u_middle,
                         const Eigen::Matrix<T, 2, 1>& u_end, const ModelParameters<T>& p,
                         Step step_s) {
  // Combinations with double coefficients: for T = ceres::Jet, scalar × Jet costs N
  // multiplications where Jet × Jet costs 2N.
  const Step half = 0.5 * step_s;
  const Step sixth = step_s / 6.0;
  auto axpy = [](const State<T>& base, const Step& a, const State<T>& d) {
    State<T> y;
    for (int i = 0; i < 4; ++i) y[i] = base[i] + a * d[i];
    return y;
  };
  const State<T> k1 = StateDerivative(x, u_begin[0], u_begin[1], p);
  const State<T> k2 = StateDerivative(axpy(x, half, k1), u_middle[0], u_middle[1], p);
  const State<T> k3 = StateDerivative(axpy(x, half, k2), u_middle[0], u_middle[1], p);
  const State<T> k4 = StateDerivative(axpy(x, step_s, k3), u_end[0], u_end[1], p);
  State<T> y;
  for (int i = 0; i < 4; ++i) y[i] = x[i] + sixth * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
  return y;
}

/// One classical RK4 step of length step_s under constant torques [τ1, τ2].
template <typename T>
HOSMID_HOT_LOOP State<T> RungeKutta4Step(const State<T>& x, const T& tau1, const T& tau2,
                                         const ModelParameters<T>& p, double step_s) {
  const Eigen::Matrix<T, 2, 1> u(tau1, tau2);
  return RungeKutta4Step(x, u, u, u, p, step_s);
}

/// The lag extension's applied torque s seconds into a held interval:
///   τa(s) = u + (τa(0) − u) e^{−s/T_a}
/// (the exact solution of T_a dτa/dt = u − τa under the held command u).
template <typename T, typename Time = double>
Eigen::Matrix<T, 2, 1> LaggedTorque(const Eigen::Matrix<T, 2, 1>& applied_at_start,
                                    const Eigen::Matrix<T, 2, 1>& command, Time s,
                                    const ModelParameters<T>& p) {
  using std::exp;
  const T decay = exp(T(-s) / p.actuator_lag);
  return command + (applied_at_start - command) * decay;
}

/// x(t + interval) from x(t) with the actuator's command held over the interval,
/// `substeps` RK4 steps of interval / substeps each.
template <typename T, typename Length = double>
State<T> PropagateHeldInterval(const State<T>& x, const Eigen::Matrix<T, 2, 1>& command,
                               const ModelParameters<T>& p, Length interval_s, int substeps) {
  const Length step_s = interval_s / static_cast<double>(substeps);
  State<T> y = x;
  for (int i = 0; i < substeps; ++i) y = RungeKutta4Step(y, command, command, command, p, step_s);
  return y;
}

/// The same with the lag extension: `applied` holds τa at the interval's start on entry
/// and at its end on return; the command is held over the interval.
template <typename T, typename Length = double>
State<T> PropagateLaggedInterval(const State<T>& x, Eigen::Matrix<T, 2, 1>* applied,
                                 const Eigen::Matrix<T, 2, 1>& command, const ModelParameters<T>& p,
                                 Length interval_s, int substeps) {
  const Length step_s = interval_s / static_cast<double>(substeps);
  const Eigen::Matrix<T, 2, 1> start = *applied;
  State<T> y = x;
  Eigen::Matrix<T, 2, 1> begin = start;
  for (int i = 0; i < substeps; ++i) {
    const Length s = step_s * static_cast<double>(i);
    const Eigen::Matrix<T, 2, 1> middle = LaggedTorque(start, command, s + 0.5 * step_s, p);
    const Eigen::Matrix<T, 2, 1> end = LaggedTorque(start, command, s + step_s, p);
    y = RungeKutta4Step(y, begin, middle, end, p, step_s);
    begin = end;
  }
  *applied = begin;
  return y;
}

/// One stretch with one command acting: held, or lagged (p.has_lag).
template <typename T, typename Length>
State<T> PropagateCommand(const State<T>& x, Eigen::Matrix<T, 2, 1>* applied,
                          const Eigen::Matrix<T, 2, 1>& command, const ModelParameters<T>& p,
                          Length interval_s, int substeps) {
  return p.has_lag ? PropagateLaggedInterval(x, applied, command, p, interval_s, substeps)
                   : PropagateHeldInterval(x, command, p, interval_s, substeps);
}

/// The delay extension (the command of row j acts from t_j + d, docs/model.md): the
/// record integrated from x(t_0) = x0 as IntegrateHeldTorques does, each interval
/// [t_k, t_{k+1}) cut at the switch times t_j + d inside it, every piece with `substeps`
/// RK4 steps. The pieces' lengths depend on d (a T: the Jet pass differentiates through
/// the switch times). Before the first command acts (d > 0) the first command holds.
template <typename T, typename Visitor, typename FiniteTest>
bool IntegrateDelayed(const ModelParameters<T>& p, const State<T>& x0, const std::vector<double>& t,
                      const std::vector<Eigen::Vector2d>& torque, int substeps, Visitor&& visit,
                      FiniteTest&& is_finite) {
  const std::size_t n = t.size();
  if (n == 0) return true;
  auto command = [&](std::size_t j) { return ActuatorCommand(torque[j][0], torque[j][1], p); };
  State<T> x = x0;
  Eigen::Matrix<T, 2, 1> applied = command(0);
  // m: the row whose command acts at the current time, the largest j with t_j + d ≤ t.
  std::size_t m = 0;
  while (m + 1 < n && T(t[m + 1]) + p.input_delay <= t[0]) ++m;
  Eigen::Matrix<T, 2, 1> acting = command(m);
  for (std::size_t k = 0; k < n; ++k) {
    visit(k, x);
    if (!is_finite(x)) return false;
    if (k + 1 == n) break;
    T now(t[k]);
    while (m + 1 < n) {
      const T switch_time = T(t[m + 1]) + p.input_delay;
      if (!(switch_time < t[k + 1])) break;
      x = PropagateCommand(x, &applied, acting, p, T(switch_time - now), substeps);
      now = switch_time;
      acting = command(++m);
    }
    x = PropagateCommand(x, &applied, acting, p, T(T(t[k + 1]) - now), substeps);
  }
  return true;
}

/// Integrates from x(t_0) = x0 over the grid t (N samples) with torque[k] held over
/// [t_k, t_{k+1}) as the actuator applies it (ActuatorCommand: saturation, gain; the lag
/// and the delay extensions); calls visit(k, x(t_k)) for k = 0 … N−1 in order. With the
/// lag extension (p.has_lag) the applied torque starts at the first command. Stops early
/// (and returns false) as soon as a state is not finite, after visiting it; true
/// otherwise. `is_finite(const State<T>&)` decides finiteness for the scalar type.
template <typename T, typename Visitor, typename FiniteTest>
bool IntegrateHeldTorques(const ModelParameters<T>& p, const State<T>& x0,
                          const std::vector<double>& t,
                          const std::vector<Eigen::Vector2d>& torque, int substeps,
                          Visitor&& visit, FiniteTest&& is_finite) {
  if (p.has_delay) return IntegrateDelayed(p, x0, t, torque, substeps, visit, is_finite);
  State<T> x = x0;
  const std::size_t n = t.size();
  Eigen::Matrix<T, 2, 1> applied;
  if (p.has_lag && n > 0) applied = ActuatorCommand(torque[0][0], torque[0][1], p);
  for (std::size_t k = 0; k < n; ++k) {
    visit(k, x);
    if (!is_finite(x)) return false;
    if (k + 1 == n) break;
    const Eigen::Matrix<T, 2, 1> command = ActuatorCommand(torque[k][0], torque[k][1], p);
    x = PropagateCommand(x, &applied, command, p, t[k + 1] - t[k], substeps);
  }
  return true;
}

/// Largest nutation phase advance per RK4 step, ω_n Δt / m, rad, that AutomaticSubsteps
/// allows: the paper's gyroscope at 3 kHz (ω_n Δt = 0.185) gets the 3 substeps that
/// keep it within 1e-9 rad of the CVODE truth over 10 s, also when started in motion.
inline constexpr double kMaxNutationPhasePerStepRad = 1.0 / 16.0;

/// Largest decay of the gimbal rates per RK4 step, λ Δt / m, that the automatic substeps
/// allow, λ the damping rate (DampingRate). RK4 is stable on the negative real axis to
/// 2.79; at 2 a step still damps (its factor 1/3, the exact one e⁻² = 0.14). Beyond 2.79
/// the pass is unstable where a rate crosses zero under Coulomb friction: the rate chatters
/// within a few v_s — the angles hardly notice — but its sensitivities grow by orders of
/// magnitude every step (a 50 Hz record with c/(v_s J) = 1400 s⁻¹ at one step per sample:
/// gradients of 1e19 and a fit that stalls).
inline constexpr double kMaxDampingPerStep = 2.0;

/// The fastest decay rate of a gimbal rate, s⁻¹: max over the channels of
/// (k_viscous + c / v_s) / J, the Coulomb torque's slope at rest c/v_s, J the smallest
/// inertia the channel reaches (Jy; Jz − max(D, 0) for yaw). 0 without damping.
double DampingRate(const Parameters& p);

/// The fewest RK4 steps per interval of length sample_time_s keeping
/// DampingRate(p) · sample_time_s / m ≤ max_decay_per_step (at least 1).
int DampingSubsteps(const Parameters& p, double sample_time_s, double max_decay_per_step = kMaxDampingPerStep);

/// Substeps per ZOH interval of length sample_time_s for a model with parameters p:
/// ⌈ω_n Δt / kMaxNutationPhasePerStepRad⌉ (at least 1), ω_n = h/√(Jy Jz), so that the
/// RK4 phase error of the nutation, the fastest oscillation, stays at the level measured
/// for the paper's record whatever the gyroscope or the sample rate — and at least
/// DampingSubsteps, so that the fastest decay stays within RK4's stability (at most 64). Throws
/// std::invalid_argument on invalid parameters or a non-positive sample time.
int AutomaticSubsteps(const Parameters& p, double sample_time_s);

/// The global RK4 error AccurateSubsteps allows over a record, rad: far below any
/// record's noise (docs/conventions.md §4: the integrator within 1e-9 rad of the truth).
inline constexpr double kIntegratorToleranceRad = 1e-9;

/// The fewest substeps m = AutomaticSubsteps(p, τ̄) · 2^j (τ̄ the mean step; at most 64)
/// whose measured angles over the record (x(t_0) = x0, the held torques) differ from those
/// at 2m by at most tolerance_rad — RK4's global error at m is about 16/15 of that
/// difference. AutomaticSubsteps bounds the nutation's phase error per step; this bounds
/// what it accumulates over the record, which a strongly excited slow nutation needs (a
/// spring-free gyroscope at 50 Hz: 2e-6 rad with 4 substeps over 60 s, 3e-11 with 64).
/// A model that diverges keeps the automatic count. Throws std::invalid_argument as
/// AutomaticSubsteps does.
int AccurateSubsteps(const Parameters& p, const State4d& x0, const std::vector<double>& t,
                     const std::vector<Eigen::Vector2d>& torque, double tolerance_rad = kIntegratorToleranceRad);

/// The measured angles [θ_0, ψ_0, θ_1, …] of the model `m` from x(t_0) = x0 on the grid t
/// under the held torques, RK4 with `substeps` steps per interval; empty if it diverges.
/// The last two answers are remembered (keyed bit for bit by the model, x0, the substeps
/// and a hash of t and the torques): AccurateSubsteps asks through it, so the residuals
/// of an estimate whose substeps it has just checked cost no further pass.
std::vector<double> ModelAngles(const ModelParameters<double>& m, const State4d& x0, const std::vector<double>& t,
                                const std::vector<Eigen::Vector2d>& torque, int substeps);

/// The states x(t_k) of the nonlinear model for `p` under the zero-order-held profile
/// `u` from x(t_0) = x0, in double precision. The result stops at the first non-finite
/// state (so it may be shorter than u when the model diverges). Throws
/// std::invalid_argument on invalid parameters, substeps < 1 or a malformed profile.
std::vector<State4d> IntegrateHeldTorques(const Parameters& p, const TorqueProfile& u,
                                          const State4d& x0, int substeps);

}  // namespace hosmid

#endif  // HOSMID_CORE_ZOH_INTEGRATOR_H_
