#ifndef HOSMID_SOLVERS_DIFFERENTIATOR_TUNING_H_
#define HOSMID_SOLVERS_DIFFERENTIATOR_TUNING_H_

// Tuning of the Levant differentiator's gains by simulation (the paper's §IV.C
// procedure; docs/conventions.md §4 "NLopt"): for L = 1, on a reference class of signals with
// sup |f^(n+1)| = 1 sampled every τ and corrupted by Gaussian noise, NLopt (derivative-free,
// bounded) minimizes the worst derivative error relative to the published gains:
//
//   J(λ) = max_{i ∈ {1, 2}} max_{signals} E_i(λ) / E_i(λ_published),
//   E_i = max |z_i − f^(i)| after the convergence time,
//
// so J = 1 at the published gains and J < 1 means better in every derivative. The
// search runs over the recursive gains λ0 … λn (Eq. 20) in log scale within
// [1/bound_factor, bound_factor] × the published ones; by Eq. 21 the tuned gains
// hold for any L (with the same ε/L and τ relation).

#include <cstdint>
#include <string>
#include <vector>

#include "core/levant_differentiator.h"
#include "core/status.h"

namespace hosmid {

struct DifferentiatorTuningOptions {
  // Differentiator order n, 2 … 7 (errors are scored on z1 and z2).
  int order = 3;
  // Discretization of the differentiator being tuned.
  Discretization discretization = Discretization::kTaylor;
  // The published gains that start the search and normalize the cost.
  GainSet reference_gains = GainSet::kLevantYu2018;
  // Sample time of the reference signals, s (for L = 1).
  double sample_time_s = 0.01;
  // 1σ Gaussian noise added to the reference signals, units of f (for L = 1).
  double noise_sigma = 1e-4;
  // Number of reference signals, each a random sum of 4 sines with Σ a_j ω_j^{n+1} = 1.
  int signals = 4;
  // Length of each reference signal, s; errors are scored after skip_s.
  double duration_s = 60.0;
  double skip_s = 20.0;
  // Gains searched within [1/bound_factor, bound_factor] × the published recursive gains.
  double bound_factor = 3.0;
  // NLopt budget (objective evaluations) and relative tolerance on the cost.
  int max_evaluations = 300;
  double relative_tolerance = 1e-4;
  // Seed of the signal and noise generator (std::mt19937_64).
  std::uint64_t seed = 1;

  bool IsValid(std::string* why) const;
};

struct DifferentiatorTuningResult {
  // kSuccess: NLopt stopped on its tolerance (or on round-off, with a best point);
  // kNotConverged: max_evaluations reached, the best point so far is reported;
  // kFailure: NLopt failed before any evaluation. The message gives NLopt's code or error.
  Status status;
  std::vector<double> published_recursive, published_non_recursive;  // λ, λ̃ for L = 1
  std::vector<double> tuned_recursive, tuned_non_recursive;
  // Worst max-errors of z1, z2 over the signals, units of f/s^i (L = 1).
  std::vector<double> published_errors, tuned_errors;
  double tuned_cost = -1.0;  // J at the tuned gains (1 at the published ones)
  int evaluations = 0;
};

/// Runs the tuning. Throws std::invalid_argument on invalid options.
DifferentiatorTuningResult TuneDifferentiatorGains(const DifferentiatorTuningOptions& options);

/// J and the per-derivative errors of the given non-recursive gains on the reference class
/// of `options` (the same signals as TuneDifferentiatorGains).
double EvaluateDifferentiatorGains(const DifferentiatorTuningOptions& options,
                                   const std::vector<double>& non_recursive_gains,
                                   std::vector<double>* errors);

}  // namespace hosmid

#endif  // HOSMID_SOLVERS_DIFFERENTIATOR_TUNING_H_
