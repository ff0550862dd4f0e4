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
// itself took 0.3–1.3 s for 10 s at 3 kHz (the measurements below). Instead, on each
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
// Measured (Release, 10 s at 3 kHz = 30 000 intervals, paper gyroscope, rtol 1e-12,
// atol 1e-15). CPU time from bench_simulation (BM_Simulate, BM_SimulateTaylorOrder) on
// the shared 2-core machine; error = max |θ, ψ| deviation from RK4 with 48/96 substeps
// per interval and Richardson extrapolation; CVODE steps and right-hand sides per
// sample interval:
//
//   excitation        Q   CPU time  steps  rhs    error (rad)
//   multisine         0    766 ms   19.9   34.8   8e-16
//   multisine         4   1050 ms   28.0   63.0   —
//   multisine         8     44 ms    1.0    2.1   9e-16
//   multisine        12     56 ms    1.0    2.0   6e-16
//   large-deflection  0      —       6.9   12.3   5e-14
//   large-deflection 12     54 ms    1.0    2.0   7e-14   (the reference's own gap)
//   pulses            0      —      19.0   34.1   3e-14
//   pulses            8      —       2.05   4.7   1e-14
//   pulses           12     54 ms    1.0    2.0   2e-15
//   energetic record (no springs, θ̇(0) = 2, ψ̇(0) = 5 rad/s, 2 s): Q = 0: 1.6e-10 rad,
//   27 steps per interval; Q = 8: 3.6e-11 rad, 6.8 steps; Q = 12: 2.1e-14 rad, 1 step.
//
// Integrating x without the per-interval restart (CVodeSetStopTime only) was both slower
// and wrong: 1.3e-10 rad at rtol 1e-12, 2e-9 rad at rtol 1e-10, because the multistep
// history straddles the torque jumps. An initial-step hint (CVodeSetInitStep), a lower
// maximum order (CVodeSetMaxOrd 2–4) or rtol 1e-10 did not help the plain restart by more
// than ~30%: the order ramp after each restart dominates. Q = 12 is the default: the most
// accurate and, with one step per interval, the fastest; Q = 8 keeps CVODE correcting
// ~1e-14 rad per interval but loses accuracy on energetic motion.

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
