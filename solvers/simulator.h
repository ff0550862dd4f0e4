#ifndef HOSMID_SOLVERS_SIMULATOR_H_
#define HOSMID_SOLVERS_SIMULATOR_H_

// Truth simulation of the nonlinear model (SPEC §1) with SUNDIALS CVODE. Each sample
// interval [t_k, t_{k+1}) is integrated with its zero-order-held torque u_k, the
// integrator restarted at every sample boundary (the torque jumps there).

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
  // CVODE relative tolerance (SPEC §4 asks ≤ 1e-10).
  double relative_tolerance = 1e-12;
  // CVODE absolute tolerance on every state component, rad or rad/s.
  double absolute_tolerance = 1e-15;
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
};

/// Simulates `p` under `u` from options.initial_state. Throws std::invalid_argument on
/// invalid parameters, options or torque profile (fewer than 2 samples, non-increasing
/// time), std::runtime_error if CVODE fails (a message with its return code).
SimulationResult Simulate(const Parameters& p, const TorqueProfile& u,
                          const SimulationOptions& options = {});

}  // namespace hosmid

#endif  // HOSMID_SOLVERS_SIMULATOR_H_
