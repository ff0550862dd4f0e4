#ifndef HOSMID_ESTIMATORS_ESTIMATOR_H_
#define HOSMID_ESTIMATORS_ESTIMATOR_H_

// One interface, many strategies (docs/conventions.md §7, Drake's non-virtual interface). Every
// estimator consumes a DifferentiatedDataset and returns one Summary; numerical outcomes
// (no convergence, singular regressors, no excitation) are Summary statuses, never
// exceptions.

#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/differentiated_dataset.h"
#include "core/dynamics.h"
#include "core/parameters.h"
#include "core/status.h"

namespace hosmid {

/// A parameter estimate with what is known of its uncertainty.
struct Estimate {
  Parameters parameters;
  // 1σ standard errors of [h, Jy, Jz, k1..k4], where the estimator computes them.
  std::optional<ParameterVector> standard_errors;
  // Cramér–Rao lower bound on the standard deviations of [h, Jy, Jz, k1..k4].
  std::optional<ParameterVector> crlb_standard_deviations;
  // Identified x(t_0) (output-error), rad and rad/s.
  std::optional<State4d> initial_state;
  // Standard errors and CRLB of the estimated extension parameters (and D), by name.
  std::map<std::string, double> extension_standard_errors;
  std::map<std::string, double> extension_crlb;
};

/// One model structure an estimator tried (output-error's automatic model selection).
struct ModelCandidate {
  std::string structure;  // "nominal", "offsets+friction", …
  double bic = std::numeric_limits<double>::quiet_NaN();               // n ln(RSS/n) + p ln n
  double residual_rms_rad = std::numeric_limits<double>::quiet_NaN();
  double residual_to_noise_ratio = std::numeric_limits<double>::quiet_NaN();
  std::string status;     // ToString of the fit's status
  double wall_time_s = -1.0;  // of this candidate's fit
};


/// The result of one Estimator::Estimate call (Ceres' Summary pattern).
struct Summary {
  std::string estimator;  // name() of the estimator that produced it
  // `status` and `message` are the two parts of a Status (core/status.h), kept as plain
  // fields because most callers read them directly; AsStatus() / SetStatus() join them.
  StatusCode status = StatusCode::kFailure;
  std::string message;  // one line: why it stopped, or what failed
  Estimate estimate;    // meaningful when IsUsable()

  int iterations = -1;                 // outer iterations (Newton–Raphson, Ceres, ...)
  double residual_rms_rad = std::numeric_limits<double>::quiet_NaN();  // output-error fit
  double noise_sigma_rad = std::numeric_limits<double>::quiet_NaN();   // estimated noise 1σ
  double condition_number = std::numeric_limits<double>::quiet_NaN();  // of the regressor
  double wall_time_s = -1.0;           // filled by Estimator::Estimate
  std::size_t samples_used = 0;        // samples entering the estimate
  // Further named figures (e.g. "newton_iterations_Jy", "cost_initial").
  std::map<std::string, double> diagnostics;
  // Every stage's estimate in order, e.g. {"law-of-gyroscope", …}, {"separated", …}.
  std::vector<std::pair<std::string, Estimate>> stages;
  // The model extensions the estimate includes ([] = nominal), the structures tried, and
  // the samples left out as glitches (output-error).
  std::vector<std::string> model_extensions;
  std::vector<ModelCandidate> model_candidates;
  std::vector<std::size_t> outlier_samples;

  Status AsStatus() const { return {status, message}; }
  void SetStatus(Status s) {
    status = s.code;
    message = std::move(s.message);
  }
  /// kSuccess (AsStatus().succeeded()).
  bool converged() const { return status == StatusCode::kSuccess; }
  /// Usable(status) — kSuccess or kNotConverged — with finite, valid parameters.
  bool IsUsable() const;
  /// One line for logs: name, status, iterations, wall time, the parameters.
  std::string BriefReport() const;
};

class Estimator {
 public:
  virtual ~Estimator() = default;
  Estimator() = default;
  Estimator(const Estimator&) = delete;
  Estimator& operator=(const Estimator&) = delete;

  /// Validates the dataset (an invalid one yields kInvalidData, not an exception),
  /// times the call, fills the common Summary fields. `start`, if given, is an estimate
  /// to start from (e.g. output-error refining an equation-error estimate).
  Summary Estimate(const DifferentiatedDataset& data, const hosmid::Estimate* start = nullptr) const;

  /// Registry name, e.g. "separated".
  virtual std::string_view name() const = 0;

 private:
  virtual Summary DoEstimate(const DifferentiatedDataset& data,
                             const hosmid::Estimate* start) const = 0;
};

}  // namespace hosmid

#endif  // HOSMID_ESTIMATORS_ESTIMATOR_H_
