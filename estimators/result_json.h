#ifndef HOSMID_ESTIMATORS_RESULT_JSON_H_
#define HOSMID_ESTIMATORS_RESULT_JSON_H_

// The result JSON of `hosmid identify` (docs/conventions.md §5), written from a Summary and
// read back into an Estimate — one module for both directions, below the CLI. Layout:
//
//   { "estimator": …, "status": …, "message": …, "input": …, "differentiator": …,
//     "parameters": {"h": …, …, "k4": … (, "D": …)},
//     "standard_errors": {same keys, or empty}, ("crlb": {…},) ("initial_state":
//     {"theta", "theta_d", "psi", "psi_d"},)
//     "diagnostics": {"converged", "iterations", "residual_rms_rad", …, every figure
//                     of the Summary's details, "total_wall_time_s"},
//     "stages": [{"name": …, "parameters": …, …}, …], "estimator_options": {…},
//     "model": {"extensions": […], "removed": [] or ["springs"], "fixed": [names],
//               "candidates": [{"structure", "bic", …}, …]} }
// The parameters, standard errors and CRLB include the extension parameters of the
// model (docs/model.md); diagnostics add "outliers" (count), "outlier_samples" (the
// first 100 indices) and "residual_tests" ({theta|psi: {whiteness|input_correlation:
// {passed, worst_lag, statistic, threshold}}}) and "zero_parameters" (the free parameters
// within 2 standard errors of zero). The diagnostics hold the Summary's
// common figures and its details' figures (StrategyDetails::VisitFigures); a fit over
// several records adds "records".
//
// Numbers that are not finite are written as null (JSON has no NaN) and read back as NaN.
// The JSON library stays inside result_json.cc.

#include <cstddef>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "estimators/estimator.h"
#include "estimators/identification.h"

namespace hosmid {

/// The result document of an identification, pretty-printed (2-space indent, keys sorted)
/// with a final newline.
std::string ResultToJson(const Identification& identification);

/// The estimate of a result document: "parameters" (h … k4 and D, read by
/// ParametersFromJson), "standard_errors" (absent or {} = unknown), "crlb" and
/// "initial_state" when present; null entries become NaN. Throws std::invalid_argument
/// naming the problem (no "parameters", unknown keys, non-numeric values).
Estimate EstimateFromResultJson(std::string_view json_text);

}  // namespace hosmid

#endif  // HOSMID_ESTIMATORS_RESULT_JSON_H_
