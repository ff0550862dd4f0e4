#ifndef HOSMID_CORE_DIFFERENTIATED_DATASET_H_
#define HOSMID_CORE_DIFFERENTIATED_DATASET_H_

// The differentiated dataset: built once from a recording with a chosen differentiator
// (or from the simulator's true states), it is the single input every estimator
// consumes. Sample k holds the estimates at t_k and the torque held over
// [t_k, t_{k+1}) (docs/conventions.md §1).

#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/dynamics.h"
#include "core/recording.h"

namespace hosmid {

struct DifferentiatedDataset {
  std::vector<double> t;                // sample times, s (uniform)
  std::vector<State4d> x;               // x̂ = [θ, θ̇, ψ, ψ̇], rad and rad/s
  std::vector<Eigen::Vector2d> acceleration;  // [θ̈, ψ̈], rad/s²
  std::vector<Eigen::Vector2d> torque;  // [τ1, τ2] held from t_k, N·m
  std::vector<double> theta_measured;   // the recorded θ, rad (output-error fits these)
  std::vector<double> psi_measured;     // the recorded ψ, rad
  // [valid_begin, valid_end): samples where the derivative estimates have converged
  // (and, for non-causal modes, are away from the end transient). Equation-error
  // estimators use only these.
  std::size_t valid_begin = 0;
  std::size_t valid_end = 0;
  std::string differentiator;  // how the derivatives were made, for reports
  // What a self-tuning differentiator (auto, kalman at the automatic order) chose for θ and
  // for ψ (DerivativeEstimates::setting); empty for the others.
  std::string theta_setting, psi_setting;
  // Samples whose measured angles are glitches (core/outlier_screening.h), nonzero =
  // excluded from the output-error fit; empty = none. The derivatives around them were
  // made from the screened angles.
  std::vector<unsigned char> excluded;
  // The log the record came from (its file, or a name): several records of one log — the
  // pieces of a log split at a gap — share that log's sensor offsets in a fit over
  // several records (docs/architecture.md, "Several records"). Empty: a log of its own.
  std::string log;

  std::size_t size() const { return t.size(); }
  std::size_t valid_size() const { return valid_end > valid_begin ? valid_end - valid_begin : 0; }
  double sample_time_s() const;
  /// Equal lengths, ≥ 2 samples, valid window inside the record. Throws
  /// std::invalid_argument with the problem.
  void Validate() const;
};

/// A dataset whose derivatives are the given true states and accelerations (e.g. the
/// simulator's), valid from the first sample at or after t_0 + skip_s to the end. The
/// measured angles are the recording's (possibly noisy) θ and ψ.
DifferentiatedDataset DatasetFromStates(const Recording& recording,
                                        const std::vector<State4d>& states,
                                        const std::vector<Eigen::Vector2d>& accelerations,
                                        double skip_s = 0.0);

/// Index of the first sample at or after t_0 + skip_s (clamped to the size).
std::size_t FirstIndexAfter(const std::vector<double>& t, double skip_s);

}  // namespace hosmid

#endif  // HOSMID_CORE_DIFFERENTIATED_DATASET_H_
