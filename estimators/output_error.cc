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
#include "estimators/output_error_run.h"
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

}  // namespace

namespace internal {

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

OutputErrorFitResult OutputErrorRun::DirectFit(const Parameters& p, const State4d& x0,
                                               std::span<const SegmentStart> segments, bool whole_budget) const {
  OutputErrorFitOptions first = fit_options_;
  if (!whole_budget) first.max_iterations = std::min(o_.fit.max_iterations, o_.direct_fit_max_iterations);
  return FitOutputError(data_, p, x0, first, segments);
}

void OutputErrorRun::RefitIdleLimits(OutputErrorFitResult* fit, bool whole_budget) const {
  const std::optional<Parameters> inside =
      fit->status.usable() ? WithIdleLimitsInside(fit->parameters, FitStartDefaults(data_), o_.fixed) : std::nullopt;
  if (!inside) return;
  const std::vector<SegmentStart> own = fit->records.empty() ? std::vector<SegmentStart>{}
                                                              : fit->records.front().segment_starts;
  OutputErrorFitResult again = DirectFit(*inside, fit->initial_state, own, whole_budget);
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
    // No standard errors either: say why (the table prints "—").
    if (o_.fit.compute_uncertainty && !fit.standard_errors && !fit.covariance_message.empty()) {
      summary_.message += "; no standard errors: " + fit.covariance_message;
    }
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

}  // namespace internal

using internal::OutputErrorRun;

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
