#ifndef HOSMID_ESTIMATORS_RESULT_JSON_H_
#define HOSMID_ESTIMATORS_RESULT_JSON_H_

// The result JSON of `hosmid identify` (docs/conventions.md §5), written from a Summary and
// read back into an Estimate — one module for both directions, below the CLI. Layout:
//
//   { "estimator": …, "status": …, "message": …, "input": …, "differentiator": …,
//     "parameters": {"h": …, …, "k4": … (, "D": …)},
//     "standard_errors": {same keys, or empty}, ("crlb": {…},) ("initial_state":
//     {"theta", "theta_d", "psi", "psi_d"},)
//     "diagnostics": {"converged", "iterations", "residual_rms_rad", …, every
//                     Summary::diagnostics entry, "total_wall_time_s"},
//     "stages": [{"name": …, "parameters": …, …}, …], "estimator_options": {…},
//     "model": {"extensions": […], "candidates": [{"structure", "bic", …}, …]} }
// The parameters, standard errors and CRLB include the extension parameters of the
// model (docs/model.md); diagnostics add "outliers" (count), "outlier_samples" (the
// first 100 indices) and "residual_tests" ({theta|psi: {whiteness|input_correlation:
// {passed, worst_lag, statistic, threshold}}}).
//
// Numbers that are not finite are written as null (JSON has no NaN) and read back as NaN.
// The JSON library stays inside result_json.cc.

#include <cstddef>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "estimators/estimator.h"
#include "estimators/estimator_options.h"
#include "estimators/multi_record.h"
#include "estimators/residual_diagnostics.h"

namespace hosmid {

/// What the result records besides the Summary: the run around the estimate.
struct ResultContext {
  std::string estimator;       // the registry name asked for ("estimator")
  std::string input;           // the recording's path ("input")
  std::string differentiator;  // DifferentiatedDataset::differentiator ("differentiator")
  std::size_t samples = 0;     // rows of the recording (diagnostics.samples)
  std::size_t valid_begin = 0;  // the differentiator's valid window [begin, end)
  std::size_t valid_end = 0;    // (diagnostics.valid_window)
  double sample_time_s = std::numeric_limits<double>::quiet_NaN();  // of the recording, s
  double differentiation_wall_time_s = -1.0;  // s
  double total_wall_time_s = -1.0;            // the whole command, s
  EstimatorOptions estimator_options;         // written as "estimator_options"
  ResidualDiagnostics residual_tests;         // diagnostics.residual_tests (when available)
  // Several records (estimators/multi_record.h): "records", one entry per record —
  // input, samples, sample_time_s, initial_state, offsets, residual_rms_rad,
  // noise_sigma_rad, residual_tests, agrees, worst_parameter, worst_disagreement_std and
  // its own fit ("own": status, parameters, standard_errors, model). Empty: one record.
  struct Record {
    JointRecordReport report;
    std::size_t samples = 0;
    double sample_time_s = std::numeric_limits<double>::quiet_NaN();
  };
  std::vector<Record> records;
};

/// The result document, pretty-printed (2-space indent, keys sorted) with a final newline.
std::string ResultToJson(const Summary& summary, const ResultContext& context);

/// The estimate of a result document: "parameters" (h … k4 and D, read by
/// ParametersFromJson), "standard_errors" (absent or {} = unknown), "crlb" and
/// "initial_state" when present; null entries become NaN. Throws std::invalid_argument
/// naming the problem (no "parameters", unknown keys, non-numeric values).
Estimate EstimateFromResultJson(std::string_view json_text);

}  // namespace hosmid

#endif  // HOSMID_ESTIMATORS_RESULT_JSON_H_
