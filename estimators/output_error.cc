#include "estimators/output_error.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>

#include "core/savitzky_golay.h"
#include "solvers/global_search.h"
#include "solvers/output_error_fit.h"

namespace hosmid {
namespace {

OutputErrorData FitData(const DifferentiatedDataset& data) {
  OutputErrorData d;
  d.t = data.t;
  d.torque = data.torque;
  d.theta_measured = data.theta_measured;
  d.psi_measured = data.psi_measured;
  return d;
}

// RMS of the angles about their first sample, rad: the residual of a model that
// predicts no motion at all.
double MotionRms(const OutputErrorData& d) {
  double sum = 0.0;
  for (std::size_t k = 0; k < d.size(); ++k) {
    const double a = d.theta_measured[k] - d.theta_measured[0];
    const double b = d.psi_measured[k] - d.psi_measured[0];
    sum += a * a + b * b;
  }
  return std::sqrt(sum / static_cast<double>(2 * d.size()));
}

struct GlobalStart {
  bool found = false;
  Parameters parameters;
  std::string message;
};

// Global search on z = log q, q = [h, Jy, Jz, k1..k4], minimizing log RMS(y(q) − ỹ)
// over the first global_search_duration_s seconds with x(t_0) held at x0.
GlobalStart RunGlobalSearch(const OutputErrorData& data, const State4d& x0,
                            const OutputErrorEstimator::Options& o, Summary* summary) {
  std::size_t samples = 0;
  while (samples < data.size() && data.t[samples] - data.t[0] <= o.global_search_duration_s) ++samples;
  samples = std::max<std::size_t>(samples, std::min<std::size_t>(data.size(), 16));
  const ParameterVector lower = ToVector(o.global_lower).array().log();
  const ParameterVector upper = ToVector(o.global_upper).array().log();
  // Models whose nutation the sampling cannot resolve (ω_n τ > kMaxResolvedNutationPhaseRad)
  // can follow the noise with an aliased nutation, and the fit rejects them: pushed back
  // by a penalty that is continuous at the limit.
  const double sample_time_s = (data.t.back() - data.t.front()) / static_cast<double>(data.size() - 1);
  const GlobalObjective objective = [&](const Eigen::VectorXd& z) {
    const Parameters p = FromVector(ParameterVector(z.array().exp()));
    const double log_rms = std::log(OutputErrorResidualRms(data, p, x0, o.global_search_substeps, samples));
    const double phase = NutationFrequency(p) * sample_time_s;
    return phase > kMaxResolvedNutationPhaseRad
               ? log_rms + 20.0 * std::log(phase / kMaxResolvedNutationPhaseRad)
               : log_rms;
  };
  GlobalSearchOptions go;
  go.starts = o.global_search_starts;
  go.evaluations_per_start = o.global_search_evaluations_per_start;
  go.seed = static_cast<std::uint64_t>(o.global_search_seed);
  go.non_finite_value = 1e3;  // log-RMS: far above any real residual
  const GlobalSearchResult g = MinimizeGlobally(objective, lower, upper, go);
  summary->diagnostics["global_search_evaluations"] = g.evaluations;
  summary->diagnostics["global_search_samples"] = static_cast<double>(samples);
  summary->diagnostics["global_search_best_start"] = g.best_start;
  GlobalStart result;
  result.found = g.found;
  result.message = g.status;
  if (!g.found) return result;
  summary->diagnostics["global_search_residual_rms_rad"] = std::exp(g.value);
  result.parameters = FromVector(ParameterVector(g.x.array().exp()));
  return result;
}

}  // namespace

bool OutputErrorEstimator::Options::IsValid(std::string* why) const {
  auto fail = [why](const std::string& m) {
    if (why != nullptr) *why = m;
    return false;
  };
  OutputErrorFitOptions fit;
  fit.substeps = substeps;
  fit.max_iterations = max_iterations;
  fit.function_tolerance = function_tolerance;
  fit.parameter_tolerance = parameter_tolerance;
  fit.initial_horizon_s = initial_horizon_s;
  fit.horizon_growth = horizon_growth;
  if (!fit.IsValid(why)) return false;
  if (direct_fit_max_iterations < 1) {
    return fail(fmt::format("direct_fit_max_iterations must be >= 1, got {}", direct_fit_max_iterations));
  }
  if (!(inertia_restart_horizon_s > 0.0)) {
    return fail(fmt::format("inertia_restart_horizon_s must be > 0, got {}", inertia_restart_horizon_s));
  }
  if (!(max_start_residual_ratio > 0.0)) {
    return fail(fmt::format("max_start_residual_ratio must be > 0, got {}", max_start_residual_ratio));
  }
  if (!(max_residual_to_noise_ratio > 1.0)) {
    return fail(fmt::format("max_residual_to_noise_ratio must be > 1, got {}",
                            max_residual_to_noise_ratio));
  }
  if (!(max_relative_standard_error > 0.0)) {
    return fail(fmt::format("max_relative_standard_error must be > 0, got {}",
                            max_relative_standard_error));
  }
  const ParameterVector lo = ToVector(global_lower);
  const ParameterVector hi = ToVector(global_upper);
  for (int i = 0; i < 7; ++i) {
    if (!(lo[i] > 0.0 && hi[i] > lo[i] && std::isfinite(hi[i]))) {
      return fail(fmt::format("global search bounds of {} must satisfy 0 < lower < upper < inf, got [{}, {}]",
                              kParameterNames[i], lo[i], hi[i]));
    }
  }
  if (!(global_search_duration_s > 0.0)) {
    return fail(fmt::format("global_search_duration_s must be > 0, got {}", global_search_duration_s));
  }
  if (global_search_substeps < 1 || global_search_substeps > 64) {
    return fail(fmt::format("global_search_substeps must be in [1, 64], got {}", global_search_substeps));
  }
  if (global_search_seed < 0) {
    return fail(fmt::format("global_search_seed must be >= 0, got {}", global_search_seed));
  }
  if (start_estimator == "output-error") {
    return fail("start_estimator cannot be output-error itself");
  }
  GlobalSearchOptions global;
  global.starts = global_search_starts;
  global.evaluations_per_start = global_search_evaluations_per_start;
  return global.IsValid(why);
}

OutputErrorEstimator::OutputErrorEstimator(const Options& options,
                                           std::unique_ptr<Estimator> start_estimator)
    : options_(options), start_estimator_(std::move(start_estimator)) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("output-error options: " + why);
}

Summary OutputErrorEstimator::DoEstimate(const DifferentiatedDataset& dataset,
                                         const hosmid::Estimate* start) const {
  const Options& o = options_;
  Summary summary;
  const OutputErrorData data = FitData(dataset);
  summary.samples_used = data.size();
  // The fit itself uses every sample, but a dataset whose derivative estimates never
  // converged (or that is simply too short) is rejected like everywhere else.
  if (data.size() < 16 || dataset.valid_size() < 16) {
    summary.status = EstimatorStatus::kInvalidData;
    summary.message = fmt::format(
        "output-error needs at least 16 samples ({} valid of {} given)", dataset.valid_size(),
        data.size());
    return summary;
  }
  double max_torque = 0.0;
  for (const Eigen::Vector2d& u : data.torque) max_torque = std::max(max_torque, u.cwiseAbs().maxCoeff());
  const double motion_rms = MotionRms(data);
  if (!(max_torque > 0.0) || !(motion_rms > 0.0)) {
    summary.status = EstimatorStatus::kInsufficientExcitation;
    summary.message = max_torque > 0.0 ? "the measured angles do not move"
                                       : "the torques are zero: nothing excites the parameters";
    return summary;
  }
  summary.diagnostics["motion_rms_rad"] = motion_rms;

  // The start: the given estimate if its simulated response is usable.
  State4d x0 = dataset.x[0];
  Parameters start_parameters;
  std::string start_problem;
  Summary chained;  // the start estimator's result, if it ran
  if (start == nullptr && start_estimator_ != nullptr) {
    chained = start_estimator_->Estimate(dataset, nullptr);
    for (const auto& stage : chained.stages) summary.stages.push_back(stage);
    summary.diagnostics["start_estimator_wall_time_s"] = chained.wall_time_s;
    if (chained.IsUsable()) {
      start = &chained.estimate;
    } else {
      start_problem = fmt::format("the start estimator {} failed ({}: {})", chained.estimator,
                                  ToString(chained.status), chained.message);
    }
  }
  if (start == nullptr) {
    if (start_problem.empty()) start_problem = "no start estimate";
  } else {
    if (start != &chained.estimate) summary.stages.emplace_back("start", *start);
    std::string why;
    if (!start->parameters.IsValid(&why)) {
      start_problem = "start estimate is invalid: " + why;
    } else {
      start_parameters = start->parameters;
      if (!o.estimate_inertia_difference) start_parameters.D.reset();
      double rms = 0.0;
      if (start->initial_state && start->initial_state->allFinite()) {
        x0 = *start->initial_state;
        rms = OutputErrorResidualRms(data, start_parameters, x0, o.substeps);
      } else {
        // x̂(t_0) of a causal differentiator is its initial guess, not an estimate: take
        // the better of it and "at rest at the measured angles".
        const State4d at_rest(data.theta_measured[0], 0.0, data.psi_measured[0], 0.0);
        rms = OutputErrorResidualRms(data, start_parameters, x0, o.substeps);
        const double rms_rest = OutputErrorResidualRms(data, start_parameters, at_rest, o.substeps);
        if (!(rms <= rms_rest)) {
          x0 = at_rest;
          rms = rms_rest;
        }
      }
      summary.diagnostics["start_residual_rms_rad"] = rms;
      summary.diagnostics["start_residual_ratio"] = rms / motion_rms;
      if (!std::isfinite(rms)) {
        start_problem = "the start model diverges";
      } else if (rms > o.max_start_residual_ratio * motion_rms) {
        start_problem = fmt::format("the start's residual RMS {:.3g} rad exceeds {} × the motion RMS {:.3g} rad",
                                    rms, o.max_start_residual_ratio, motion_rms);
      }
    }
  }

  OutputErrorFitOptions fit_options;
  fit_options.substeps = o.substeps;
  fit_options.estimate_inertia_difference = o.estimate_inertia_difference;
  fit_options.max_iterations = o.max_iterations;
  fit_options.function_tolerance = o.function_tolerance;
  fit_options.parameter_tolerance = o.parameter_tolerance;
  fit_options.initial_horizon_s = o.initial_horizon_s;
  fit_options.horizon_growth = o.horizon_growth;
  fit_options.compute_uncertainty = o.compute_uncertainty;

  bool used_global_search = false;
  auto global_start = [&]() {
    used_global_search = true;
    // x(t_0) held during the search: the start check's choice if a start was
    // examined (x̂(t_0) or at rest, whichever fitted better), else x̂(t_0).
    const GlobalStart g = RunGlobalSearch(data, x0, o, &summary);
    if (!g.found) return false;
    hosmid::Estimate e;
    e.parameters = g.parameters;
    e.initial_state = x0;
    summary.stages.emplace_back("global-search", e);
    start_parameters = g.parameters;
    // Grow the horizon from the prefix the global search fitted.
    fit_options.initial_horizon_s = std::max(o.initial_horizon_s, o.global_search_duration_s);
    return true;
  };

  if (!start_problem.empty() || o.force_global_search) {
    if (!global_start()) {
      summary.status = EstimatorStatus::kFailure;
      summary.message = fmt::format("{}; the global search found no finite residual", 
                                    start_problem.empty() ? "global search forced" : start_problem);
      summary.diagnostics["used_global_search"] = 1.0;
      return summary;
    }
  }
  // First attempt: Levenberg–Marquardt from the start on the whole record, with a
  // short iteration budget (from a good start it converges in well under 10).
  OutputErrorFitOptions first_options = fit_options;
  first_options.max_iterations = std::min(o.max_iterations, o.direct_fit_max_iterations);
  OutputErrorFitResult fit = FitOutputError(data, start_parameters, x0, first_options);
  int iterations_spent = 0;
  if (!used_global_search && !(fit.usable && fit.converged) && o.inertia_restarts) {
    // Equation-error inertias can be off by several times (the nutation they predict
    // is then far from the recorded one and the whole-record fit crawls between local
    // minima). Refit a short prefix from the start with Jy, Jz scaled by ×/÷ 2 and 4,
    // keep the best, and grow the horizon from there to the whole record.
    iterations_spent = fit.iterations;
    const double horizon = o.inertia_restart_horizon_s;
    std::size_t samples = 0;
    while (samples < data.size() && data.t[samples] - data.t[0] <= horizon) ++samples;
    OutputErrorData prefix;
    prefix.t.assign(data.t.begin(), data.t.begin() + static_cast<std::ptrdiff_t>(samples));
    prefix.torque.assign(data.torque.begin(), data.torque.begin() + static_cast<std::ptrdiff_t>(samples));
    prefix.theta_measured.assign(data.theta_measured.begin(),
                                 data.theta_measured.begin() + static_cast<std::ptrdiff_t>(samples));
    prefix.psi_measured.assign(data.psi_measured.begin(),
                               data.psi_measured.begin() + static_cast<std::ptrdiff_t>(samples));
    OutputErrorFitOptions prefix_options = fit_options;
    prefix_options.compute_uncertainty = false;
    prefix_options.initial_horizon_s = 0.0;
    // Only the basin matters here: loose tolerances, few iterations.
    prefix_options.max_iterations = 15;
    prefix_options.function_tolerance = std::max(fit_options.function_tolerance, 1e-6);
    prefix_options.parameter_tolerance = std::max(fit_options.parameter_tolerance, 1e-6);
    prefix_options.substeps = fit.substeps > 0 ? fit.substeps : fit_options.substeps;
    double best_cost = std::numeric_limits<double>::infinity();
    OutputErrorFitResult best;
    for (double factor : {1.0, 0.5, 2.0, 0.25, 4.0}) {
      Parameters p = start_parameters;
      p.Jy *= factor;
      p.Jz *= factor;
      if (p.D) *p.D *= factor;
      const OutputErrorFitResult r = FitOutputError(prefix, p, x0, prefix_options);
      iterations_spent += r.iterations;
      if (r.usable && r.final_cost < best_cost) {
        best_cost = r.final_cost;
        best = r;
      }
    }
    summary.diagnostics["inertia_restarts"] = 5;
    if (std::isfinite(best_cost)) {
      OutputErrorFitOptions grow = fit_options;
      grow.initial_horizon_s = std::max(grow.initial_horizon_s, horizon);
      const OutputErrorFitResult second =
          FitOutputError(data, best.parameters, best.initial_state, grow);
      if (second.usable && (!fit.usable || second.final_cost < fit.final_cost)) fit = second;
    }
    fit.iterations += iterations_spent;
  }
  // The residual of the maximum-likelihood fit is the noise: one well above the noise of
  // the angles themselves means a local minimum (or a model that does not fit).
  const double noise_floor_rad = std::max(
      {EstimateNoiseSigma(data.theta_measured), EstimateNoiseSigma(data.psi_measured), 1e-9});
  summary.diagnostics["angle_noise_sigma_rad"] = noise_floor_rad;
  auto misfits = [&](const OutputErrorFitResult& r) {
    return r.usable && r.noise_sigma_rad > o.max_residual_to_noise_ratio * noise_floor_rad;
  };
  if ((!fit.usable || misfits(fit)) && !used_global_search) {
    // The local fit from the given start failed, or stopped far above the noise: fall
    // back to the global search (keeping the better of the two).
    start_problem = fit.usable ? fmt::format("the fit from the start stopped at a residual of {:.3g} rad, "
                                             "{:.3g} × the angles' noise {:.3g} rad",
                                             fit.noise_sigma_rad, fit.noise_sigma_rad / noise_floor_rad,
                                             noise_floor_rad)
                               : "the fit from the start failed (" + fit.message + ")";
    if (global_start()) {
      OutputErrorFitResult global = FitOutputError(data, start_parameters, x0, fit_options);
      if (global.usable && (!fit.usable || global.final_cost < fit.final_cost)) fit = std::move(global);
    }
  }
  summary.diagnostics["used_global_search"] = used_global_search ? 1.0 : 0.0;
  summary.diagnostics["cost_initial"] = fit.initial_cost;
  summary.diagnostics["cost_final"] = fit.final_cost;
  summary.diagnostics["jacobian_evaluations"] = fit.jacobian_evaluations;
  summary.diagnostics["horizon_stages"] = fit.horizon_stages;
  summary.diagnostics["substeps"] = fit.substeps;
  summary.diagnostics["solver_time_s"] = fit.solver_time_s;
  summary.diagnostics["covariance_time_s"] = fit.covariance_time_s;
  summary.diagnostics["ceres_converged"] = fit.converged ? 1.0 : 0.0;
  summary.iterations = fit.iterations;
  const std::string how = used_global_search
                              ? fmt::format("global search ({}), then ", start_problem.empty() ? "forced" : start_problem)
                              : std::string();
  if (!fit.usable) {
    summary.status = EstimatorStatus::kFailure;
    summary.message = fmt::format("{}Levenberg–Marquardt failed: {} ({})", how, fit.termination, fit.message);
    return summary;
  }

  summary.residual_rms_rad = fit.residual_rms_rad;
  summary.noise_sigma_rad = fit.noise_sigma_rad;
  hosmid::Estimate& e = summary.estimate;
  e.parameters = fit.parameters;
  e.initial_state = fit.initial_state;
  e.standard_errors = fit.standard_errors;
  e.crlb_standard_deviations = fit.crlb_standard_deviations;
  if (fit.inertia_difference_standard_error) {
    summary.diagnostics["inertia_difference_standard_error"] = *fit.inertia_difference_standard_error;
  }
  if (fit.initial_state_standard_errors) {
    static constexpr const char* kStateNames[4] = {"theta0", "theta_rate0", "psi0", "psi_rate0"};
    for (int i = 0; i < 4; ++i) {
      summary.diagnostics[fmt::format("initial_state_standard_error_{}", kStateNames[i])] =
          (*fit.initial_state_standard_errors)[i];
    }
  }
  if (std::isfinite(fit.crlb_reciprocal_condition)) {
    summary.diagnostics["crlb_reciprocal_condition"] = fit.crlb_reciprocal_condition;
  }
  summary.stages.emplace_back("output-error", e);

  summary.status = fit.converged ? EstimatorStatus::kSuccess : EstimatorStatus::kNotConverged;
  summary.message = fmt::format("{}Levenberg–Marquardt: {}", how, fit.message);
  summary.diagnostics["residual_to_noise_ratio"] = fit.noise_sigma_rad / noise_floor_rad;
  if (misfits(fit)) {
    summary.status = EstimatorStatus::kNotConverged;
    summary.message = fmt::format(
        "{}; the fit's residual {:.3g} rad is {:.3g} × the angles' noise {:.3g} rad (limit {}): a "
        "local minimum, or a model that does not fit these data",
        summary.message, fit.noise_sigma_rad, fit.noise_sigma_rad / noise_floor_rad,
        noise_floor_rad, o.max_residual_to_noise_ratio);
    return summary;
  }
  if (o.compute_uncertainty && fit.noise_sigma_rad > 0.0) {
    if (!fit.standard_errors) {
      summary.status = EstimatorStatus::kIllConditioned;
      summary.message = fmt::format("{}; {}", summary.message, fit.covariance_message);
      return summary;
    }
    const ParameterVector value = ToVector(fit.parameters);
    for (int i = 0; i < 7; ++i) {
      const double relative = (*fit.standard_errors)[i] / std::abs(value[i]);
      if (!(relative <= o.max_relative_standard_error)) {
        summary.status = EstimatorStatus::kInsufficientExcitation;
        summary.message = fmt::format(
            "{} is not identified by these data: standard error {:.3g} is {:.3g} × its value",
            kParameterNames[i], (*fit.standard_errors)[i], relative);
        return summary;
      }
    }
  }
  return summary;
}

}  // namespace hosmid
