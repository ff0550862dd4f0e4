#include "estimators/estimator_options.h"

#include <cstdint>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "core/column_map.h"
#include "core/file_checks.h"
#include "core/options_json.h"
#include "estimators/registry.h"

namespace hosmid {

// ---- The output-error field list (the other strategies' live beside their Options). --

// A box of the seven parameters (D is not part of it), SI units.
template <typename V>
void Fields(V& v, Parameters& p) {
  v.Number("h", p.h);
  v.Number("Jy", p.Jy);
  v.Number("Jz", p.Jz);
  v.Number("k1", p.k1);
  v.Number("k2", p.k2);
  v.Number("k3", p.k3);
  v.Number("k4", p.k4);
}

template <typename V>
void Fields(V& v, OutputErrorFitOptions& o) {
  v.Integer("substeps", o.substeps);
  v.Integer("jacobian_substeps", o.jacobian_substeps);
  v.Boolean("estimate_D", o.estimate_inertia_difference);
  v.Integer("max_iterations", o.max_iterations);
  v.Number("function_tolerance", o.function_tolerance);
  v.Number("parameter_tolerance", o.parameter_tolerance);
  v.Number("initial_horizon_s", o.initial_horizon_s);
  v.Number("horizon_growth", o.horizon_growth);
  v.Boolean("compute_uncertainty", o.compute_uncertainty);
}

template <typename V>
void Fields(V& v, GlobalSearchOptions& o) {
  v.Integer("starts", o.starts);
  v.Integer("evaluations_per_start", o.evaluations_per_start);
  v.Number("relative_x_tolerance", o.relative_x_tolerance);
  v.Integer("seed", o.seed);
  v.Number("non_finite_value", o.non_finite_value);
}

template <typename V>
void Fields(V& v, OutputErrorEstimator::Options& o) {
  v.Object("fit", o.fit);
  v.Object("global", o.global);
  v.Integer("direct_fit_max_iterations", o.direct_fit_max_iterations);
  v.Boolean("inertia_restarts", o.inertia_restarts);
  v.Number("inertia_restart_horizon_s", o.inertia_restart_horizon_s);
  v.Number("max_start_residual_ratio", o.max_start_residual_ratio);
  v.Number("max_relative_standard_error", o.max_relative_standard_error);
  v.Number("max_residual_to_noise_ratio", o.max_residual_to_noise_ratio);
  v.Boolean("force_global_search", o.force_global_search);
  v.Object("global_lower", o.global_lower);
  v.Object("global_upper", o.global_upper);
  v.Number("global_search_duration_s", o.global_search_duration_s);
  v.Integer("global_search_substeps", o.global_search_substeps);
  v.String("start_estimator", o.start_estimator);
  v.String("model", o.model);
  v.Number("nominal_residual_ratio", o.nominal_residual_ratio);
  v.Number("min_bic_decrease", o.min_bic_decrease);
  v.Number("outlier_threshold", o.outlier_threshold);
  v.String("segments", o.segments);
  v.String("noise_model", o.noise_model);
  v.Number("friction_velocity", o.friction_velocity);
  // The same syntax as identify's --fix and --bound, comma-separated:
  // "fixed": "Jz=9e-4,k1=4e-3", "bounds": "k1=0:1e-2".
  std::string fixed = FormatFixedParameters(o.fixed);
  v.String("fixed", fixed);
  o.fixed = ParseFixedParameters(fixed);
  std::string bounds = FormatParameterBounds(o.fit.bounds);
  v.String("bounds", bounds);
  o.fit.bounds = ParseParameterBounds(bounds);
}

void Fields(OptionsVisitor& v, OutputErrorEstimator::Options& o) { Fields<OptionsVisitor>(v, o); }

bool EstimatorOptions::IsValid(std::string* why) const {
  return ProductionRegistry().OptionsAreValid(*this, why);
}

EstimatorOptions EstimatorOptionsFromJson(std::string_view json_text) {
  return EstimatorOptionsFromJson(json_text, ProductionRegistry());
}

EstimatorOptions EstimatorOptionsFromJson(std::string_view json_text,
                                          const EstimatorRegistry& registry) {
  EstimatorOptions options;
  ReadOptionsJson(
      json_text,
      [&](OptionsVisitor& v) {
        registry.VisitOptions(v, options);
        v.String("columns", options.columns);
      },
      "estimator options");
  try {
    ColumnMap::Parse(options.columns);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(fmt::format("estimator options: 'columns': {}", e.what()));
  }
  std::string why;
  if (!registry.OptionsAreValid(options, &why)) {
    throw std::invalid_argument("invalid estimator options: " + why);
  }
  return options;
}

EstimatorOptions ReadEstimatorOptionsJson(const std::filesystem::path& path) {
  const std::string text = ReadSmallTextFile(path, "options file");
  try {
    return EstimatorOptionsFromJson(text);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(fmt::format("{}: {}", path.string(), e.what()));
  }
}

std::string EstimatorOptionsToJson(const EstimatorOptions& options) {
  return EstimatorOptionsToJson(options, ProductionRegistry());
}

std::string EstimatorOptionsToJson(const EstimatorOptions& options,
                                   const EstimatorRegistry& registry) {
  EstimatorOptions copy = options;
  return OptionsToJson([&](OptionsVisitor& v) {
    registry.VisitOptions(v, copy);
    if (!copy.columns.empty()) v.String("columns", copy.columns);
  });
}

}  // namespace hosmid
