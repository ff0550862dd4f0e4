#ifndef HOSMID_TESTS_SUPPORT_ESTIMATOR_REFERENCE_PROBLEMS_H_
#define HOSMID_TESTS_SUPPORT_ESTIMATOR_REFERENCE_PROBLEMS_H_

// Reference problems for the estimator tests: gyroscopes simulated with fixed seeds
// whose true parameters are known, as differentiated datasets built from the
// simulator's true states (so the estimators are tested apart from the differentiator).

#include <cstdint>
#include <string>

#include "core/differentiated_dataset.h"
#include "core/excitation.h"
#include "core/parameters.h"
#include "solvers/simulator.h"

namespace hosmid::testing {

struct ReferenceProblem {
  std::string name;
  Parameters truth;
  SimulationResult simulation;
  DifferentiatedDataset data;  // true derivatives, valid after the skip
};

/// The paper's gyroscope under the docs/conventions.md §4 multisine, `duration_s` at `rate_hz`, true
/// states, the first 2.5 s skipped. Cached per (duration, rate).
const ReferenceProblem& PaperMultisine(double duration_s = 10.0, double rate_hz = 3000.0);

/// Another gyroscope (h 0.3, Jy 1.1e-3, Jz 8e-4, k's different), pulses, 2 kHz, 6 s,
/// started in motion. Cached.
const ReferenceProblem& OtherGyroscopePulses();

/// The small-angle linear model of Eq. 7 simulated exactly: x_{k+1} = Φ x_k + Γ u_k with
/// [Φ Γ; 0 I] = exp([A B; 0 0] τ) (zero-order-held torques), and the exact derivatives
/// ẋ_k = A x_k + B u_k. The dataset is valid from the first sample; its measured angles
/// are the exact ones.
DifferentiatedDataset LinearModelDataset(const Parameters& p, const TorqueProfile& u,
                                         const Eigen::Vector4d& initial_state);

/// The same dataset with N(0, σ²) added to every θ̇, ψ̇, θ̈, ψ̈ (and θ, ψ), from a
/// std::mt19937_64 seeded with `seed`: a stand-in for differentiator error.
DifferentiatedDataset WithDerivativeNoise(const DifferentiatedDataset& data, double angle_sigma_rad,
                                          double rate_sigma_rad_s, double acceleration_sigma_rad_s2,
                                          std::uint64_t seed);

/// max_i |estimate_i − truth_i| / |truth_i| over [h, Jy, Jz, k1..k4].
double WorstRelativeError(const Parameters& estimate, const Parameters& truth);
/// "h +1.2e-05, Jy …" — per-parameter relative errors for failure messages.
std::string RelativeErrors(const Parameters& estimate, const Parameters& truth);

}  // namespace hosmid::testing

#endif  // HOSMID_TESTS_SUPPORT_ESTIMATOR_REFERENCE_PROBLEMS_H_
