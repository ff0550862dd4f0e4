#ifndef HOSMID_ESTIMATORS_ESTIMATOR_H_
#define HOSMID_ESTIMATORS_ESTIMATOR_H_

// One interface, many strategies (docs/conventions.md §7, Drake's non-virtual interface). Every
// estimator consumes a span of DifferentiatedDatasets — one record, or several records
// of one gyroscope (docs/architecture.md, "Several records") — and returns one Summary;
// numerical outcomes (no convergence, singular regressors, no excitation) are Summary
// statuses, never exceptions.

#include <any>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <span>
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
  // A multiple-shooting fit's: where each segment after the first starts, and its x there.
  std::vector<SegmentStart> segment_starts;
  // A process noise model's disturbance intensities q1, q2 (core/predictor.h): its
  // residuals are the predictor's innovations. nullopt = output error.
  std::optional<Eigen::Vector2d> disturbance;
  // Standard errors and CRLB of the estimated extension parameters (and D), by name.
  std::map<std::string, double> extension_standard_errors;
  std::map<std::string, double> extension_crlb;
};

/// Receives a strategy's figures for the result document's "diagnostics" (key, SI value;
/// a value that is not finite is written as null).
using FigureVisitor = std::function<void(std::string_view key, double value)>;

/// What a strategy alone reports, typed (Drake's get_solver_details<T>()): the Summary
/// holds one value of the strategy's own details type, e.g. OutputErrorDetails
/// (estimators/output_error_details.h); callers ask for that type, never for a string key.
/// A details type T is copyable and has `void VisitFigures(const FigureVisitor&) const`,
/// which lists its scalar figures for the result document.
class StrategyDetails {
 public:
  template <typename T>
  void Set(T value) {
    value_ = std::move(value);
    visit_ = [](const std::any& a, const FigureVisitor& v) { std::any_cast<const T&>(a).VisitFigures(v); };
  }
  /// The details if they are a T, else null.
  template <typename T>
  const T* Get() const {
    return std::any_cast<T>(&value_);
  }
  template <typename T>
  T* GetMutable() {
    return std::any_cast<T>(&value_);
  }
  bool empty() const { return !value_.has_value(); }
  /// The figures of whatever details are held (none when empty).
  void VisitFigures(const FigureVisitor& v) const {
    if (visit_ != nullptr) visit_(value_, v);
  }

 private:
  std::any value_;
  void (*visit_)(const std::any&, const FigureVisitor&) = nullptr;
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
  // RMS of the angles' residual y − ỹ of a strategy that simulates the model, rad.
  double residual_rms_rad = std::numeric_limits<double>::quiet_NaN();
  double noise_sigma_rad = std::numeric_limits<double>::quiet_NaN();   // estimated noise 1σ, rad
  double condition_number = std::numeric_limits<double>::quiet_NaN();  // of the regressor
  double wall_time_s = -1.0;           // filled by Estimator::Estimate
  std::size_t samples_used = 0;        // samples entering the estimate
  // Every stage's estimate in order, e.g. {"law-of-gyroscope", …}, {"separated", …}.
  std::vector<std::pair<std::string, Estimate>> stages;
  // The model extension groups the estimate includes ([] = the nominal model), and the
  // groups of the nominal model it removed ({"springs"}: k1 = k3 = 0).
  std::vector<std::string> model_extensions;
  std::vector<std::string> model_removed;
  // What the strategy alone reports, typed: Details<OutputErrorDetails>() for output-error,
  // Details<EquationErrorDetails>() for the equation-error strategies.
  StrategyDetails details;

  /// The strategy's details if they are a T, else null.
  template <typename T>
  const T* Details() const {
    return details.Get<T>();
  }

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

/// What a strategy does with its input, for the callers that adapt to it (experiments
/// chaining estimators, benchmarks): they ask this, never the strategy's name.
struct EstimatorTraits {
  // It refines a start estimate (Estimate's `start`; given none it makes its own, e.g.
  // output-error from its start estimator): a pipeline may chain it after another.
  bool refines_start = false;
  // It takes several records in one call; false: more than one is refused
  // (kInvalidData naming why).
  bool several_records = true;
  // It holds parameters at given values and within bounds (the request's fixed and
  // bounds); false: a request with them is refused (the equation-error strategies
  // solve for every parameter).
  bool holds_fixed = false;
};

class Estimator {
 public:
  virtual ~Estimator() = default;
  Estimator() = default;
  Estimator(const Estimator&) = delete;
  Estimator& operator=(const Estimator&) = delete;

  /// Validates the records (an invalid one, none, or several for a strategy without
  /// traits().several_records yield kInvalidData naming the record, not an exception),
  /// times the call, fills the common Summary fields. Several records are records of one
  /// gyroscope: they share its physical parameters; records of one log
  /// (DifferentiatedDataset::log) share its sensor offsets. `start`, if given, is an
  /// estimate to start from (e.g. output-error refining an equation-error estimate).
  Summary Estimate(std::span<const DifferentiatedDataset> records,
                   const hosmid::Estimate* start = nullptr) const;
  /// One record: Estimate of a span of one.
  Summary Estimate(const DifferentiatedDataset& record, const hosmid::Estimate* start = nullptr) const {
    return Estimate(std::span<const DifferentiatedDataset>(&record, 1), start);
  }

  /// Registry name, e.g. "separated".
  virtual std::string_view name() const = 0;
  /// What the strategy does with its input (defaults: no start refinement, several
  /// records accepted).
  virtual EstimatorTraits traits() const { return {}; }

 private:
  // `records` is non-empty, every record valid and finite, and has one record unless
  // traits().several_records.
  virtual Summary DoEstimate(std::span<const DifferentiatedDataset> records,
                             const hosmid::Estimate* start) const = 0;
};

}  // namespace hosmid

#endif  // HOSMID_ESTIMATORS_ESTIMATOR_H_
