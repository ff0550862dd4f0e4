#include "estimators/output_error.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <span>
#include <stdexcept>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "core/outlier_screening.h"
#include "core/parallel.h"
#include "core/savitzky_golay.h"
#include "estimators/equation_error_data.h"
#include "estimators/output_error_starts.h"
#include "estimators/residual_diagnostics.h"
#include "estimators/sandwich_uncertainty.h"
#include "solvers/extension_scores.h"
#include "solvers/fit_segments.h"

namespace hosmid {
namespace {

// Iteration limit of each inertia-restart prefix fit: only the basin matters there.
constexpr int kInertiaRestartMaxIterations = 15;

// The Bayesian information criterion of a fit: n ln(RSS/n) + p ln n, n residuals, p
// unknowns (free parameters and x(t_0)); nothing for an unusable fit.
std::optional<double> Bic(const OutputErrorFitResult& fit) {
  if (!fit.status.usable() || fit.residual_count == 0) return std::nullopt;
  const double n = static_cast<double>(fit.residual_count);
  const double rss = 2.0 * fit.final_cost;
  return n * std::log(std::max(rss, 1e-300) / n) + static_cast<double>(fit.free_unknowns) * std::log(n);
}

// One OutputErrorEstimator::Estimate call: the steps of DoEstimate and what they share.
class OutputErrorRun {
 public:
  using Options = OutputErrorEstimator::Options;

  OutputErrorRun(const Options& options, const DifferentiatedDataset& dataset)
      : o_(options), dataset_(dataset), data_(ToOutputErrorData(dataset)), fit_options_(options.fit) {}

  // Enough valid samples, torques and motion; else false with the status set.
  bool CheckData();
  // The start: `start`, else the start estimator's estimate; x(t_0); why it is unusable.
  void ChooseStart(const hosmid::Estimate* start, const Estimator* start_estimator);
  // The start among several estimates (the extended regression with and without its prefilters):
  // the one whose simulation fits best (before the actuator scans); then as ChooseStart.
  void ChooseStartAmong(std::span<const hosmid::Estimate> starts);
  bool StartIsUnusable() const { return !start_problem_.empty(); }
  // The global search replaces the start; false if it found no finite residual.
  bool GlobalStart();
  Summary GlobalSearchFailed();
  // A candidate structure's fit whose start is unusable: a failure (no global search).
  Summary CandidateStartFailed();
  // Levenberg–Marquardt from the start on the whole record, with a short iteration budget (from
  // a good start it converges in well under 10); whole_budget: fit.max_iterations (a continuation).
  OutputErrorFitResult DirectFit(bool whole = false) const { return DirectFit(start_parameters_, x0_, whole); }
  OutputErrorFitResult DirectFit(const Parameters& p, const State4d& x0, bool whole_budget) const;
  // A free limit that ended clipping nothing has no sensitivity (the fit could not move it):
  // refitted once from kLimitStartCeiling of its largest command, kept where the cost is lower.
  void RefitIdleLimits(OutputErrorFitResult* fit, bool whole_budget) const;
  // Refits a prefix from the start with the inertias scaled; the better whole-record fit.
  void InertiaRestarts(OutputErrorFitResult* fit);
  // A fit that ran out of iterations with its residual at the noise: continued from its
  // estimate with the whole iteration budget (kept unless its cost is higher).
  void ContinueAtTheNoise(OutputErrorFitResult* fit) const;
  // The angles' own noise level, against which the fit's residual is judged.
  void MeasureAngleNoise();
  // A fit that failed or stopped above the noise before any global search: it runs, the better kept.
  void GlobalFallback(OutputErrorFitResult* fit);
  // The Summary of `fit`: status and message.
  Summary Classify(const OutputErrorFitResult& fit);

  bool used_global_search() const { return used_global_search_; }
  Summary TakeSummary() {
    summary_.details.Set(std::move(details_));
    return std::move(summary_);
  }

 private:
  void CheckStart(const hosmid::Estimate& start);
  void CheckSimulatedStart(double rms);  // CheckStart's rest, the start simulated to `rms`
  // The start's parameters in the fit's structure (fixed values applied) and x(t_0), and
  // the residual RMS of their simulation (infinite for invalid parameters).
  double SimulateStart(const hosmid::Estimate& start, Parameters* p, State4d* x0) const;
  // The start's delay over ±1 sample and its saturation limits over fractions of the largest commands
  // (channel by channel), by the residual RMS from x0_; the best kept in start_parameters_, its RMS returned.
  double ScanActuatorStart(bool delay, bool limits, double rms);
  // The residual RMS of p from x0 as the fit will simulate it, rad: the whole record from x0, or
  // segments each from its state from the angles; a process fit's predictor's at the start's intensities.
  double MeanStep() const { return (data_.t.back() - data_.t.front()) / static_cast<double>(data_.size() - 1); }
  double StartResidualRms(const Parameters& p, const State4d& x0) const {
    std::optional<Eigen::Vector2d> disturbance;
    if (o_.fit.noise_model == NoiseModel::kProcess) {
      disturbance = o_.fit.disturbance.value_or(DefaultDisturbanceStart(ToModel(p), MeanStep()));
    }
    // The automatic substeps, not the accurate count (three passes per candidate): a start is
    // judged at residuals far above their difference (docs/output_error.md, "Starts and the global fallback").
    if (!p.IsValid(nullptr)) return std::numeric_limits<double>::infinity();
    const int substeps = o_.fit.substeps > 0 ? o_.fit.substeps : AutomaticSubsteps(p, MeanStep());
    return SegmentedResidualRms(data_, p, x0, substeps, SegmentStartsFromAngles(data_, o_.fit.segment_s, p),
                                disturbance);
  }
  // σ̂ over the level the fit's residuals have at the angles' noise: the noise itself for
  // output error, the innovations' predicted RMS for a process model.
  double NoiseRatio(const OutputErrorFitResult& r) const {
    return r.noise_sigma_rad / (noise_floor_rad_ * r.innovation_scale);
  }
  bool Misfits(const OutputErrorFitResult& r) const {
    return r.status.usable() && NoiseRatio(r) > o_.max_residual_to_noise_ratio;
  }
  void ReportFit(const OutputErrorFitResult& fit);

  const Options& o_;
  const DifferentiatedDataset& dataset_;
  const OutputErrorData data_;
  OutputErrorFitOptions fit_options_;  // o_.fit, continuing from the global search's prefix
  Summary summary_;
  OutputErrorDetails details_;
  double motion_rms_rad_ = 0.0;
  double noise_floor_rad_ = 0.0;
  Summary chained_;  // the start estimator's result, if it ran
  State4d x0_ = State4d::Zero();
  Parameters start_parameters_;
  std::string start_problem_;  // why the start is unusable ("" if it is not)
  bool used_global_search_ = false;
};

bool OutputErrorRun::CheckData() {
  summary_.samples_used = data_.size();
  // The fit itself uses every sample, but a dataset whose derivative estimates never
  // converged (or that is simply too short) is rejected like everywhere else.
  if (data_.size() < kMinOutputErrorSamples || dataset_.valid_size() < kMinOutputErrorSamples) {
    summary_.status = StatusCode::kInvalidData;
    summary_.message = fmt::format("output-error needs at least {} samples ({} valid of {} given)",
                                   kMinOutputErrorSamples, dataset_.valid_size(), data_.size());
    return false;
  }
  double max_torque = 0.0;
  for (const Eigen::Vector2d& u : data_.torque) max_torque = std::max(max_torque, u.cwiseAbs().maxCoeff());
  motion_rms_rad_ = MotionRms(data_);
  if (!(max_torque > 0.0) || !(motion_rms_rad_ > 0.0)) {
    summary_.status = StatusCode::kInsufficientExcitation;
    summary_.message = max_torque > 0.0 ? "the measured angles do not move"
                                        : "the torques are zero: nothing excites the parameters";
    return false;
  }
  details_.motion_rms_rad = motion_rms_rad_;
  return true;
}

void OutputErrorRun::ChooseStart(const hosmid::Estimate* start, const Estimator* start_estimator) {
  x0_ = dataset_.x[0];
  if (start == nullptr && start_estimator != nullptr) {
    chained_ = start_estimator->Estimate(dataset_, nullptr);
    for (const auto& stage : chained_.stages) summary_.stages.push_back(stage);
    details_.start_estimator_wall_time_s = chained_.wall_time_s;
    if (chained_.IsUsable()) {
      start = &chained_.estimate;
    } else {
      start_problem_ = fmt::format("the start estimator {} failed ({}: {})", chained_.estimator,
                                   ToString(chained_.status), chained_.message);
    }
  }
  if (start == nullptr) {
    if (start_problem_.empty()) start_problem_ = "no start estimate";
    return;
  }
  if (start != &chained_.estimate) summary_.stages.emplace_back("start", *start);
  CheckStart(*start);
}

double OutputErrorRun::SimulateStart(const hosmid::Estimate& start, Parameters* p, State4d* x0) const {
  if (!start.parameters.IsValid(nullptr)) return std::numeric_limits<double>::infinity();
  *p = StartInStructure(start.parameters, o_.fit.extensions, data_, o_.fixed, o_.friction_velocity,
                        o_.fit.estimate_inertia_difference);
  if (start.initial_state && start.initial_state->allFinite()) {
    *x0 = *start.initial_state;
    return StartResidualRms(*p, *x0);
  }
  // x̂(t_0) of a causal differentiator is its initial guess, not an estimate: take the
  // better of it and "at rest at the measured angles". The true angles are the measured
  // ones less the offsets.
  *x0 = dataset_.x[0];
  (*x0)[0] -= p->theta_offset.value_or(0.0);
  (*x0)[2] -= p->psi_offset.value_or(0.0);
  const State4d at_rest(data_.theta_measured[0] - p->theta_offset.value_or(0.0), 0.0,
                        data_.psi_measured[0] - p->psi_offset.value_or(0.0), 0.0);
  double both[2];  // from x̂(t_0), at rest
  ParallelFor(2, [&](std::size_t i) { both[i] = StartResidualRms(*p, i == 0 ? *x0 : at_rest); });
  if (!(both[0] <= both[1])) {
    *x0 = at_rest;
    return both[1];
  }
  return both[0];
}

void OutputErrorRun::ChooseStartAmong(std::span<const hosmid::Estimate> starts) {
  std::size_t best = 0;
  double best_rms = std::numeric_limits<double>::infinity();
  Parameters best_parameters;
  State4d best_x0 = State4d::Zero();
  for (std::size_t i = 0; i < starts.size() && starts.size() > 1; ++i) {
    Parameters p;
    State4d x0;
    const double rms = SimulateStart(starts[i], &p, &x0);
    if (rms < best_rms) {
      best_rms = rms;
      best = i;
      best_parameters = std::move(p);
      best_x0 = x0;
    }
  }
  // One candidate, or none that simulates: ChooseStart (and its reason if unusable).
  if (!std::isfinite(best_rms)) return ChooseStart(&starts[best], nullptr);
  // The best one's simulation is not repeated.
  summary_.stages.emplace_back("start", starts[best]);
  start_parameters_ = std::move(best_parameters);
  x0_ = best_x0;
  CheckSimulatedStart(best_rms);
}

// The start is usable if its simulated response is: valid parameters, a model that does
// not diverge, a residual RMS within max_start_residual_ratio × the motion RMS.
void OutputErrorRun::CheckStart(const hosmid::Estimate& start) {
  std::string why;
  if (!start.parameters.IsValid(&why)) {
    start_problem_ = "start estimate is invalid: " + why;
    return;
  }
  CheckSimulatedStart(SimulateStart(start, &start_parameters_, &x0_));
}

void OutputErrorRun::CheckSimulatedStart(double rms) {
  // The delay does not enter the equation-error regression, and a start from another
  // structure's fit has no limits: the start's delay and limits are scanned (a scanned
  // value replaces the start's only where it simulates closer to the record).
  const bool scan_delay = o_.fit.extensions.Has(ModelExtension::kDelay) && !o_.fixed.count("input_delay");
  const bool scan_limits = o_.fit.extensions.Has(ModelExtension::kSaturation) &&
                           !(o_.fixed.count("tau1_limit") && o_.fixed.count("tau2_limit"));
  if (scan_delay || scan_limits) rms = ScanActuatorStart(scan_delay, scan_limits, rms);
  details_.start_residual_rms_rad = rms;
  details_.start_residual_ratio = rms / motion_rms_rad_;
  if (!std::isfinite(rms)) {
    start_problem_ = "the start model diverges";
  } else if (rms > o_.max_start_residual_ratio * motion_rms_rad_) {
    start_problem_ = fmt::format("the start's residual RMS {:.3g} rad exceeds {} × the motion RMS {:.3g} rad",
                                 rms, o_.max_start_residual_ratio, motion_rms_rad_);
  }
}

// The candidates of the scans: the delay in samples, the limits as fractions of the
// channel's largest command.
constexpr std::array<double, 9> kDelayScanSamples = {0.0, -0.25, 0.25, -0.5, 0.5, -0.75, 0.75, -1.0, 1.0};

double OutputErrorRun::ScanActuatorStart(bool delay, bool limits, double rms) {
  double best = std::isfinite(rms) ? rms : std::numeric_limits<double>::infinity();
  // One slot's candidates side by side (each from the same start but for the slot); the
  // first of the smallest, as one after the other would keep it.
  auto scan = [&](std::optional<double> Parameters::*slot, std::span<const double> fractions, double unit) {
    std::vector<double> r(fractions.size());
    ParallelFor(fractions.size(), [&](std::size_t i) {
      Parameters p = start_parameters_;
      p.*slot = fractions[i] * unit;
      r[i] = StartResidualRms(p, x0_);
    });
    for (std::size_t i = 0; i < fractions.size(); ++i) {
      if (r[i] < best) {
        best = r[i];
        start_parameters_.*slot = fractions[i] * unit;
      }
    }
  };
  if (delay) scan(&Parameters::input_delay, kDelayScanSamples, MeanStep());
  if (!limits) return best;
  const StructureDefaults largest = FitStartDefaults(data_);
  if (!o_.fixed.count("tau1_limit")) scan(&Parameters::tau1_limit, kLimitScanFractions, largest.tau1_limit);
  if (!o_.fixed.count("tau2_limit")) scan(&Parameters::tau2_limit, kLimitScanFractions, largest.tau2_limit);
  return best;
}

bool OutputErrorRun::GlobalStart() {
  used_global_search_ = true;
  // x(t_0) held during the search: the start check's choice if a start was examined
  // (x̂(t_0) or at rest, whichever fitted better), else x̂(t_0).
  const std::optional<Parameters> found = RunGlobalSearch(data_, x0_, o_, &details_);
  if (!found) return false;
  hosmid::Estimate e;
  e.parameters = *found;
  e.initial_state = x0_;
  summary_.stages.emplace_back("global-search", e);
  start_parameters_ = *found;
  if (o_.friction_velocity > 0.0) start_parameters_.friction_velocity = o_.friction_velocity;
  // Grow the horizon from the prefix the global search fitted.
  fit_options_.initial_horizon_s = std::max(o_.fit.initial_horizon_s, o_.global_search_duration_s);
  return true;
}

Summary OutputErrorRun::GlobalSearchFailed() {
  summary_.status = StatusCode::kFailure;
  summary_.message = fmt::format("{}; the global search found no finite residual",
                                 start_problem_.empty() ? "global search forced" : start_problem_);
  details_.used_global_search = true;
  return TakeSummary();
}

Summary OutputErrorRun::CandidateStartFailed() {
  summary_.status = StatusCode::kFailure;
  summary_.message = fmt::format("{}; a candidate structure's fit runs no global search", start_problem_);
  return TakeSummary();
}

OutputErrorFitResult OutputErrorRun::DirectFit(const Parameters& p, const State4d& x0, bool whole_budget) const {
  OutputErrorFitOptions first = fit_options_;
  if (!whole_budget) first.max_iterations = std::min(o_.fit.max_iterations, o_.direct_fit_max_iterations);
  return FitOutputError(data_, p, x0, first);
}

void OutputErrorRun::RefitIdleLimits(OutputErrorFitResult* fit, bool whole_budget) const {
  const std::optional<Parameters> inside =
      fit->status.usable() ? WithIdleLimitsInside(fit->parameters, FitStartDefaults(data_), o_.fixed) : std::nullopt;
  if (!inside) return;
  OutputErrorFitResult again = DirectFit(*inside, fit->initial_state, whole_budget);
  if (!again.status.usable() || !(again.final_cost < fit->final_cost)) return;
  again.iterations += fit->iterations;
  *fit = std::move(again);
}

// Equation-error inertias can be off by several times (the nutation they predict is then
// far from the recorded one and the whole-record fit crawls between local minima). Refit
// a short prefix from the start with Jy, Jz scaled by kInertiaRestartFactors, keep the
// best, and grow the horizon from there to the whole record.
void OutputErrorRun::InertiaRestarts(OutputErrorFitResult* fit) {
  int iterations_spent = fit->iterations;
  const double horizon = o_.inertia_restart_horizon_s;
  const OutputErrorData prefix = Prefix(data_, SamplesWithin(data_, horizon));
  OutputErrorFitOptions prefix_options = fit_options_;
  prefix_options.compute_uncertainty = false;
  prefix_options.initial_horizon_s = 0.0;
  prefix_options.max_iterations = kInertiaRestartMaxIterations;
  prefix_options.function_tolerance = std::max(fit_options_.function_tolerance, kBasinTolerance);
  prefix_options.parameter_tolerance = std::max(fit_options_.parameter_tolerance, kBasinTolerance);
  prefix_options.substeps = fit->substeps > 0 ? fit->substeps : fit_options_.substeps;
  double best_cost = std::numeric_limits<double>::infinity();
  OutputErrorFitResult best;
  for (double factor : OutputErrorEstimator::kInertiaRestartFactors) {
    Parameters p = start_parameters_;
    p.Jy *= factor;
    p.Jz *= factor;
    if (p.D) *p.D *= factor;
    const OutputErrorFitResult r = FitOutputError(prefix, p, x0_, prefix_options);
    iterations_spent += r.iterations;
    if (r.status.usable() && r.final_cost < best_cost) {
      best_cost = r.final_cost;
      best = r;
    }
  }
  details_.inertia_restarts = static_cast<int>(OutputErrorEstimator::kInertiaRestartFactors.size());
  if (std::isfinite(best_cost)) {
    OutputErrorFitOptions grow = fit_options_;
    grow.initial_horizon_s = std::max(grow.initial_horizon_s, horizon);
    const OutputErrorFitResult second = FitOutputError(data_, best.parameters, best.initial_state, grow);
    if (second.status.usable() && (!fit->status.usable() || second.final_cost < fit->final_cost)) {
      *fit = second;
    }
  }
  fit->iterations += iterations_spent;
}

void OutputErrorRun::ContinueAtTheNoise(OutputErrorFitResult* fit) const {
  if (!fit->status.usable() || fit->status.succeeded() || Misfits(*fit)) return;
  OutputErrorFitOptions whole = fit_options_;
  whole.initial_horizon_s = 0.0;
  OutputErrorFitResult again = FitOutputError(data_, fit->parameters, fit->initial_state, whole);
  if (!again.status.usable() || again.final_cost > fit->final_cost) return;
  again.iterations += fit->iterations;
  *fit = std::move(again);
}

// The residual of the maximum-likelihood fit is the noise: one well above the noise of
// the angles themselves means a local minimum (or a model that does not fit).
void OutputErrorRun::MeasureAngleNoise() {
  // A quantized record's noise is at least the quantization's q/√12, also where the
  // angles move too slowly for the 6th differences to see it.
  noise_floor_rad_ = std::max({AngleNoiseSigma(data_.theta_measured), AngleNoiseSigma(data_.psi_measured),
                               OutputErrorEstimator::kMinAngleNoiseRad});
  details_.angle_noise_sigma_rad = noise_floor_rad_;
}

void OutputErrorRun::GlobalFallback(OutputErrorFitResult* fit) {
  if (used_global_search_ || (fit->status.usable() && !Misfits(*fit))) return;
  start_problem_ = fit->status.usable()
                       ? fmt::format("the fit from the start stopped at a residual of {:.3g} rad, "
                                     "{:.3g} × the angles' noise {:.3g} rad",
                                     fit->noise_sigma_rad, NoiseRatio(*fit), noise_floor_rad_)
                       : "the fit from the start failed (" + fit->status.message + ")";
  if (!GlobalStart()) return;
  OutputErrorFitResult global = FitOutputError(data_, start_parameters_, x0_, fit_options_);
  if (global.status.usable() && (!fit->status.usable() || global.final_cost < fit->final_cost)) {
    *fit = std::move(global);
  }
}

// The fit's figures into the diagnostics; its estimate, if it has one, into the Summary.
void OutputErrorRun::ReportFit(const OutputErrorFitResult& fit) {
  details_.used_global_search = used_global_search_;
  ReportFitFigures(fit, &summary_, &details_);
  if (!fit.status.usable()) return;
  summary_.residual_rms_rad = fit.residual_rms_rad;
  summary_.noise_sigma_rad = fit.noise_sigma_rad;
  summary_.estimate = EstimateOfFit(fit, o_.fixed);
  const hosmid::Estimate& e = summary_.estimate;
  summary_.model_extensions = o_.fit.extensions.Names();
  summary_.model_removed = o_.fit.extensions.Removed();
  details_.bic = Bic(fit);
  details_.unidentified_parameters = fit.unidentified;
  details_.inertia_difference_standard_error = fit.inertia_difference_standard_error;
  details_.initial_state_standard_errors = fit.initial_state_standard_errors;
  if (std::isfinite(fit.crlb_reciprocal_condition)) details_.crlb_reciprocal_condition = fit.crlb_reciprocal_condition;
  summary_.stages.emplace_back(std::string(OutputErrorEstimator::kName), e);
  details_.residual_to_noise_ratio = NoiseRatio(fit);
}

// kSuccess / kNotConverged as the fit's; then, in this order, kNotConverged for a
// residual above the noise, kIllConditioned without standard errors,
// kInsufficientExcitation for a standard error above max_relative_standard_error.
Summary OutputErrorRun::Classify(const OutputErrorFitResult& fit) {
  ReportFit(fit);
  const std::string how =
      used_global_search_
          ? fmt::format("global search ({}), then ", start_problem_.empty() ? "forced" : start_problem_)
          : std::string();
  if (!fit.status.usable()) {
    summary_.status = StatusCode::kFailure;
    summary_.message = fmt::format("{}Levenberg–Marquardt failed: {} ({})", how, fit.termination,
                                   fit.status.message);
    return TakeSummary();
  }
  summary_.status = fit.status.succeeded() ? StatusCode::kSuccess : StatusCode::kNotConverged;
  summary_.message = fmt::format("{}Levenberg–Marquardt: {}", how, fit.status.message);
  if (Misfits(fit)) {
    summary_.status = StatusCode::kNotConverged;
    summary_.message = fmt::format(
        "{}; the fit's residual {:.3g} rad is {:.3g} × {} {:.3g} rad (limit {}): a "
        "local minimum, or a model that does not fit these data",
        summary_.message, fit.noise_sigma_rad, NoiseRatio(fit),
        fit.noise_model == NoiseModel::kProcess ? "the innovations' level at the angles' noise" : "the angles' noise",
        noise_floor_rad_ * fit.innovation_scale, o_.max_residual_to_noise_ratio);
    return TakeSummary();
  }
  if (!o_.fit.compute_uncertainty || !(fit.noise_sigma_rad > 0.0)) return TakeSummary();
  if (!fit.standard_errors) {
    summary_.status = StatusCode::kIllConditioned;
    summary_.message = fmt::format("{}; {}", summary_.message, fit.covariance_message);
    return TakeSummary();
  }
  const ParameterVector value = ToVector(fit.parameters);
  // A parameter that may be zero and is within kZeroStandardErrors of it is reported so
  // (a spring-free gyroscope's k1, k3), not as one the data do not identify.
  for (const ParameterInfo& info : kParameterTable) {
    const auto se = fit.standard_errors_by_name.find(std::string(info.name));
    if (info.sign == ParameterSign::kPositive || se == fit.standard_errors_by_name.end()) continue;
    const std::optional<double> v = FindParameter(fit.parameters, info.name);
    if (v && IsIndistinguishableFromZero(*v, se->second)) details_.zero_parameters.emplace_back(info.name);
  }
  for (int i = 0; i < 7; ++i) {
    const std::string name(kParameterNames[i]);
    if (o_.fixed.count(name) || !fit.standard_errors_by_name.count(name)) continue;
    if (std::ranges::find(details_.zero_parameters, name) != details_.zero_parameters.end()) continue;
    const double relative = (*fit.standard_errors)[i] / std::abs(value[i]);
    if (!(relative <= o_.max_relative_standard_error)) {
      summary_.status = StatusCode::kInsufficientExcitation;
      summary_.message = fmt::format("{} is not identified by these data: standard error {:.3g} is {:.3g} × its value",
                                     kParameterNames[i], (*fit.standard_errors)[i], relative);
      return TakeSummary();
    }
  }
  return TakeSummary();
}

}  // namespace

OutputErrorEstimator::OutputErrorEstimator(const Options& options, std::unique_ptr<Estimator> start_estimator)
    : options_(options), start_estimator_(std::move(start_estimator)) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("output-error options: " + why);
}

// The steps, in order: the data; the start (given, or the start estimator's); the global
// search if the start is unusable (or forced); the direct fit (again where a limit ended
// idle); the inertia restarts if that did not converge; the continuation of a fit out of
// iterations at the noise; the global fallback if the fit failed or stopped above the
// noise; the status.
Summary OutputErrorEstimator::FitStructureOnce(const DifferentiatedDataset& dataset, const hosmid::Estimate* start,
                                               const ModelStructure& structure, const FitPlan& plan,
                                               Effort effort) const {
  Options o = options_;
  o.fit.extensions = structure;
  o.fit.segment_s = plan.segment_s;
  o.fit.noise_model = plan.noise;
  o.fit.fixed.clear();
  // A fixed or bounded parameter applies when the structure fits it: the seven always, D
  // when estimated, an extension's when its group is on.
  auto fitted = [&](const std::string& name) {
    const ParameterInfo& info = ParameterInfoOf(name);
    switch (info.kind) {
      case ParameterKind::kCore: return true;
      case ParameterKind::kInertiaDifference: return o.fit.estimate_inertia_difference;
      case ParameterKind::kExtension: return structure.Has(info.extension);
    }
    return false;
  };
  for (const auto& [name, value] : options_.fixed) {
    if (fitted(name)) o.fit.fixed.push_back(name);
  }
  for (auto it = o.fit.bounds.begin(); it != o.fit.bounds.end();) {
    const bool bounded = ParameterInfoOf(it->first).kind == ParameterKind::kInertiaDifference || fitted(it->first);
    it = bounded ? std::next(it) : o.fit.bounds.erase(it);
  }
  // An extended structure starts from the extended equation-error regression when it
  // solves (the nominal start knows nothing of the extensions), else from `start`: the
  // one of ExtendedRegressionStarts that simulates closest to the record
  // (docs/output_error.md, "Starts and the global fallback").
  std::vector<hosmid::Estimate> extended;
  const bool extended_start = !structure.IsNominal() || !structure.springs;
  if (extended_start && (start == nullptr || !start->initial_state)) {
    const EquationErrorData window = ExtractValidWindow(dataset, TorqueAlignment::kAutomatic);
    if (window.size() >= static_cast<Eigen::Index>(kMinEquationErrorSamples)) {
      const double v_s = options_.friction_velocity > 0.0 ? options_.friction_velocity
                         : start != nullptr              ? start->parameters.friction_velocity
                                                         : Parameters::kDefaultFrictionVelocity;
      for (Parameters& p : ExtendedRegressionStarts(window, structure, v_s, options_.fixed)) {
        extended.emplace_back();
        extended.back().parameters = std::move(p);
      }
    }
  }
  OutputErrorRun first(o, dataset);
  if (!first.CheckData()) return first.TakeSummary();
  if (extended.empty()) {
    first.ChooseStart(start, start == nullptr ? start_estimator_.get() : nullptr);
  } else {
    first.ChooseStartAmong(extended);
  }
  // The extended regression's start can diverge (a gain or a limit far off, Quanser R002):
  // the given or nominal start with the extensions' neutral values before a global search.
  std::optional<OutputErrorRun> retry;
  auto retry_start = [&] {
    retry.emplace(o, dataset);
    retry->CheckData();
    retry->ChooseStart(start, start == nullptr ? start_estimator_.get() : nullptr);
    if (retry->StartIsUnusable()) retry.reset();
    return retry.has_value();
  };
  if (first.StartIsUnusable() && !extended.empty()) retry_start();
  OutputErrorRun* run = retry ? &*retry : &first;
  // A candidate of model selection is one of several structures tried from one start: a
  // global search for it would cost more than the whole selection (it fails instead).
  if (run->StartIsUnusable() && effort == Effort::kCandidate && !o.force_global_search) {
    return run->CandidateStartFailed();
  }
  if (run->StartIsUnusable() || o.force_global_search) {
    if (!run->GlobalStart()) return run->GlobalSearchFailed();
  }
  // Segments: the whole budget at once (but a candidate's: where a selection's time goes) — the
  // inertia restarts and the global fallback fit a prefix shorter than a segment.
  const bool segmented = o.fit.segment_s > 0.0;
  const bool whole = effort == Effort::kContinuation || (segmented && effort != Effort::kCandidate);
  OutputErrorFitResult fit = run->DirectFit(whole);
  // A usable start whose every step is non-finite (Quanser NR002 with its rotor column, the
  // extended regression's start at 0.21 rad RMS): the other start then, as for an unusable one.
  if (!fit.status.usable() && run == &first && !extended.empty() && !run->used_global_search() && retry_start()) {
    OutputErrorFitResult again = retry->DirectFit(whole);
    if (again.status.usable()) {
      run = &*retry;
      fit = std::move(again);
    }
  }
  run->RefitIdleLimits(&fit, whole);
  if ((effort == Effort::kBase || effort == Effort::kFull) && !run->used_global_search() && !fit.status.succeeded() &&
      o.inertia_restarts && !segmented) {
    run->InertiaRestarts(&fit);
  }
  run->MeasureAngleNoise();
  // (Segments had the whole budget already.)
  if ((effort == Effort::kBase || effort == Effort::kFull) && !segmented) run->ContinueAtTheNoise(&fit);
  if (effort == Effort::kFull && !segmented) run->GlobalFallback(&fit);
  Summary s = run->Classify(fit);
  if (s.status == StatusCode::kIllConditioned && structure.Has(ModelExtension::kOffsets) &&
      structure.Has(ModelExtension::kBias)) {
    // b ≈ k·offset at small angles (docs/model.md, "Model extensions"): say so.
    s.message += "; sensor offsets and torque biases cannot be told apart at these deflections (b ≈ k·offset): "
                 "fit one of the two (--model offsets or --model bias), or record larger deflections";
  }
  return s;
}

Summary OutputErrorEstimator::DoEstimate(std::span<const DifferentiatedDataset> records,
                                         const hosmid::Estimate* start) const {
  return records.size() == 1 ? EstimateOne(records.front(), start) : EstimateSeveral(records, start);
}

Summary OutputErrorEstimator::EstimateOne(const DifferentiatedDataset& dataset, const hosmid::Estimate* start) const {
  FitPlan plan;
  plan.segment_s = RecordSegmentLength(dataset);
  plan.noise = ParseNoiseModel(options_.noise_model).value_or(NoiseModel::kOutput);
  Summary s = options_.model != "auto"
                  ? FitGivenStructure(dataset, start, ModelStructure::Parse(options_.model), plan)
                  : SelectStructure(dataset, start, plan);
  // A fit far from the noise on a record whose commands say the actuator's torque is
  // not known: the record cannot support the model (not a local minimum to report).
  const OutputErrorDetails* d = s.Details<OutputErrorDetails>();
  const bool misses = !s.IsUsable() || (d != nullptr && d->residual_to_noise_ratio &&
                                        *d->residual_to_noise_ratio > kInsufficientDataResidualRatio);
  if (misses) {
    const std::string why = WhyTheRecordCannotSupportTheModel(ToOutputErrorData(dataset));
    if (!why.empty()) {
      s.message = fmt::format("{}; the fit {}", why,
                              s.IsUsable() ? fmt::format("stopped at {:.3g} × the angles' noise",
                                                         *d->residual_to_noise_ratio)
                                           : fmt::format("failed ({})", s.message));
      s.status = StatusCode::kInsufficientData;
    }
  }
  NoSuccessThatFollowsItself(dataset, options_.nominal_residual_ratio, &s);
  if (OutputErrorDetails* details = s.details.GetMutable<OutputErrorDetails>(); details != nullptr && s.IsUsable()) {
    details->uncertainty = ReviewUncertainty(dataset, options_.fixed, !s.model_removed.empty(),
                                             options_.fit.estimate_inertia_difference, details->substeps, &s.estimate);
    if (details->uncertainty.method == "sandwich") {
      for (auto& [stage, estimate] : s.stages) {
        if (stage == kName) estimate = s.estimate;
      }
    }
  }
  return s;
}

}  // namespace hosmid
