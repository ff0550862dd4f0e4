#ifndef HOSMID_SOLVERS_SIMULATOR_H_
#define HOSMID_SOLVERS_SIMULATOR_H_

// Truth simulation of the nonlinear model (docs/conventions.md §1) with SUNDIALS CVODE.
//
// Zero-order hold. Torque sample u_k acts over [t_k, t_{k+1}) (docs/conventions.md §1), so the
// right-hand side jumps at every sample time. Each interval is therefore integrated on
// its own with its held torque, CVODE re-initialized at t_k: no multistep history ever
// straddles a torque jump, and the ZOH is honoured exactly (up to the tolerance).
//
// Deviation (Encke-type) formulation. A CVODE restart begins at order 1 with a tiny
// step, and climbing back to order 4–5 costs ~15–20 steps per interval: integrating x
// itself took 0.3–1.3 s for 10 s at 3 kHz (bench/README.md). Instead, on each
// interval, with s = t − t_k,
//
//   x(t_k + s) = p_k(s) + e(s),   p_k(s) = Σ_{j=0..Q} x_j s^j,
//   ė = f(p_k(s) + e, u_k) − p_k'(s),   e(0) = 0,
//
// where p_k is the exact order-Q Taylor polynomial of the solution at x(t_k) under u_k
// (core/taylor_expansion.h). This is an exact change of variables, not an
// approximation: CVODE integrates the deviation e = O(s^{Q+1}) under its own error
// control, with the same error weights as for x (rtol·|x(t_k)| + atol per component).
// Because e is tiny and smooth, CVODE usually covers the interval in one step; where it
// is not, CVODE's error test takes more steps — correctness never depends on p_k, a poor
// p_k only costs steps. taylor_order = 0 reduces this to plain integration of x,
// restarted per interval. Where Δt is long against the fastest time scale
// (ω = h/√(Jy (Jz − D)) + |θ̇| + |ψ̇|) the interval is cut into m equal segments with
// ω Δt / m ≤ 0.5, each with its own polynomial (m = 1 at kHz rates, 12 at 200 Hz).
//
// Actuator extensions (delay, gain, saturation; docs/model.md): the plant is simulated
// under the torques the actuator applies — each command clipped and scaled
// (ActuatorCommand, core/dynamics.h) and acting from its row's time + the delay — on the
// union of the sample times and the switch times, and read at the sample times: every
// switch of the applied torque is an interval boundary, as the zero-order hold is.
//
// Q = 12 is the default: the most accurate, with one CVODE step per interval (Q = 8 is
// 10–20 % faster but loses accuracy on energetic motion). Measurements behind these
// choices: bench/README.md, "Simulation".

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/dynamics.h"
#include "core/excitation.h"
#include "core/parameters.h"
#include "core/recording.h"

namespace hosmid {

struct SimulationOptions {
  // CVODE relative tolerance (≤ 1e-10 is required for a truth), applied to |x(t_k)|.
  double relative_tolerance = 1e-12;
  // CVODE absolute tolerance on every state component, rad or rad/s.
  double absolute_tolerance = 1e-15;
  // Order Q of the per-interval Taylor polynomial whose deviation CVODE integrates
  // (0 … kMaxTaylorOrder; 0 = integrate x itself). See the header comment.
  int taylor_order = 12;
  // x(t_0) = [θ, θ̇, ψ, ψ̇], rad and rad/s.
  Eigen::Vector4d initial_state = Eigen::Vector4d::Zero();
  // 1σ of additive Gaussian noise on θ and ψ, rad (0 = noiseless).
  double noise_sigma_rad = 0.0;
  // Seed of the noise generator (std::mt19937_64); θ draws first, then ψ.
  std::uint64_t seed = 1;
  // Potentiometer quantization step of θ and ψ, rad (0 = none); applied after noise.
  double quantization_step_rad = 0.0;

  bool IsValid(std::string* why) const;
};

struct SimulationResult {
  // The measured record: t, θ, ψ (noisy/quantized if asked), τ1, τ2.
  Recording recording;
  // True x(t_k), one per sample.
  std::vector<State4d> states;
  // True [θ̈, ψ̈] at t_k under the torque held from t_k (the right limit).
  std::vector<Input2d> accelerations;
  // CVODE statistics summed over the sample intervals.
  std::int64_t cvode_steps = 0;
  std::int64_t rhs_evaluations = 0;
};

/// Simulates `p` under `u` from options.initial_state. Throws std::invalid_argument on
/// invalid parameters, options or torque profile (fewer than 2 samples, non-finite
/// values, non-increasing time), std::runtime_error if CVODE fails (a message with its
/// return code and the time).
SimulationResult Simulate(const Parameters& p, const TorqueProfile& u,
                          const SimulationOptions& options = {});

}  // namespace hosmid

#endif  // HOSMID_SOLVERS_SIMULATOR_H_
