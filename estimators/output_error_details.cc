#include "estimators/output_error_details.h"

#include <fmt/format.h>

#include "estimators/output_error.h"

namespace hosmid {

OutputErrorData ToOutputErrorData(const DifferentiatedDataset& data) {
  OutputErrorData d;
  d.t = data.t;
  d.torque = data.torque;
  d.theta_measured = data.theta_measured;
  d.psi_measured = data.psi_measured;
  d.excluded = data.excluded;
  return d;
}

Estimate EstimateOfFit(const OutputErrorFitResult& fit, const std::map<std::string, double>& fixed) {
  Estimate e;
  e.parameters = fit.parameters;
  for (const auto& [name, value] : fixed) {
    if (FindParameter(e.parameters, name).has_value()) SetParameter(&e.parameters, name, value);
  }
  e.initial_state = fit.initial_state;
  if (!fit.records.empty()) e.segment_starts = fit.records.front().segment_starts;
  e.disturbance = fit.disturbance;
  e.standard_errors = fit.standard_errors;
  e.crlb_standard_deviations = fit.crlb_standard_deviations;
  for (const auto& [name, value] : fit.standard_errors_by_name) {
    if (!IsCoreParameter(name)) e.extension_standard_errors[name] = value;
  }
  for (const auto& [name, value] : fit.crlb_by_name) {
    if (!IsCoreParameter(name)) e.extension_crlb[name] = value;
  }
  return e;
}

void OutputErrorDetails::VisitFigures(const FigureVisitor& figure) const {
  auto optional = [&](const char* key, const auto& value) {
    if (value) figure(key, static_cast<double>(*value));
  };
  if (fit_ran) {
    figure("cost_initial", cost_initial);
    figure("cost_final", cost_final);
    figure("jacobian_evaluations", jacobian_evaluations);
    figure("horizon_stages", horizon_stages);
    figure("substeps", substeps);
    figure("solver_time_s", solver_time_s);
    figure("covariance_time_s", covariance_time_s);
    figure("ceres_converged", ceres_converged ? 1.0 : 0.0);
    figure("residual_count", static_cast<double>(residual_count));
    figure("free_unknowns", free_unknowns);
    figure("segments", segments);
    figure("segment_s", segment_s);
  }
  figure("used_global_search", used_global_search ? 1.0 : 0.0);
  optional("bic", bic);
  optional("inertia_difference_standard_error", inertia_difference_standard_error);
  if (initial_state_standard_errors) {
    static constexpr const char* kStateNames[4] = {"theta0", "theta_rate0", "psi0", "psi_rate0"};
    for (int i = 0; i < 4; ++i) {
      figure(fmt::format("initial_state_standard_error_{}", kStateNames[i]), (*initial_state_standard_errors)[i]);
    }
  }
  optional("crlb_reciprocal_condition", crlb_reciprocal_condition);
  optional("motion_rms_rad", motion_rms_rad);
  optional("angle_noise_sigma_rad", angle_noise_sigma_rad);
  optional("residual_to_noise_ratio", residual_to_noise_ratio);
  optional("start_residual_rms_rad", start_residual_rms_rad);
  optional("start_residual_ratio", start_residual_ratio);
  optional("start_estimator_wall_time_s", start_estimator_wall_time_s);
  optional("global_search_evaluations", global_search_evaluations);
  optional("global_search_samples", global_search_samples);
  optional("global_search_best_start", global_search_best_start);
  optional("global_search_residual_rms_rad", global_search_residual_rms_rad);
  optional("inertia_restarts", inertia_restarts);
  if (!model_candidates.empty()) figure("model_candidates_tried", static_cast<double>(model_candidates.size()));
  if (!records.empty()) figure("records", static_cast<double>(records.size()));
  optional("noise_scale_factor", noise_scale_factor);
}

void ReportFitFigures(const OutputErrorFitResult& fit, Summary* summary, OutputErrorDetails* details) {
  details->fit_ran = true;
  details->cost_initial = fit.initial_cost;
  details->cost_final = fit.final_cost;
  details->jacobian_evaluations = fit.jacobian_evaluations;
  details->horizon_stages = fit.horizon_stages;
  details->substeps = fit.substeps;
  details->solver_time_s = fit.solver_time_s;
  details->covariance_time_s = fit.covariance_time_s;
  details->ceres_converged = fit.status.succeeded();
  details->residual_count = fit.residual_count;
  details->free_unknowns = fit.free_unknowns;
  details->segments = fit.segments;
  details->segment_s = fit.segment_s;
  details->noise_model = NoiseModelName(fit.noise_model);
  details->disturbance = fit.disturbance;
  details->innovation_scale = fit.innovation_scale;
  if (fit.disturbance && fit.noise_sigma_rad > 0.0) {
    details->disturbance_torque_rms = fit.disturbance->cwiseSqrt() * (fit.noise_sigma_rad / fit.innovation_scale);
  }
  summary->iterations = fit.iterations;
}

}  // namespace hosmid
