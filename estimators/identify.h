#ifndef HOSMID_ESTIMATORS_IDENTIFY_H_
#define HOSMID_ESTIMATORS_IDENTIFY_H_

// The identification pipeline of `hosmid identify` as a library call, shared by the CLI,
// the Python module and the experiments (docs/conventions.md §5):
//
//   recording(s) → checks (length, torques that excite) → glitch screening
//   (core/outlier_screening.h) → differentiation (core/differentiate_recording.h) →
//   the estimator from the registry → residual tests of the fit on its record
//   (estimators/residual_diagnostics.h) → the result document (estimators/result_json.h).
//
// Several records of one gyroscope are fitted together by output-error
// (estimators/multi_record.h): one set of physical parameters, each record its own
// initial state and sensor offsets.
//
// Bad input (a record too short, torques zero in every row, bad options) throws
// std::invalid_argument naming the record and the problem; a numerical outcome (no
// convergence, an unusable estimate) is the Summary's status, never an exception.

#include <span>
#include <string>
#include <vector>

#include "core/differentiate_recording.h"
#include "core/differentiator_options.h"
#include "core/outlier_screening.h"
#include "core/recording.h"
#include "estimators/differentiator_request.h"
#include "estimators/estimator.h"
#include "estimators/estimator_options.h"
#include "estimators/result_json.h"

namespace hosmid {

struct IdentifyOptions {
  // Registry name of the estimator; "" = DefaultEstimatorName() (output-error).
  std::string estimator;
  // The estimators' options (the config JSON of `hosmid identify --config`).
  EstimatorOptions estimator_options;
  // The differentiator of the equation-error stages (core/differentiate_recording.h;
  // default mode offline: the held-out choice among forward–backward Levant, Savitzky–Golay
  // and the RTS smoother; WithExplicitDifferentiatorChoice for the user's flags).
  DifferentiatorOptions differentiator = DefaultIdentifyDifferentiatorOptions();
};

/// One record of an identification: the differentiated record and what was screened.
struct IdentifiedRecord {
  std::string input;             // its name (the CSV's path for the CLI)
  DifferentiatedDataset data;    // the record, differentiated, glitches marked
  OutlierReport glitches;        // where the screen found glitches
  std::size_t samples = 0;       // rows of the recording
  double sample_time_s = 0.0;    // s
  double differentiation_wall_time_s = -1.0;
};

struct Identification {
  std::string estimator;            // the registry name used
  Summary summary;                  // the estimate (joint, for several records)
  std::vector<IdentifiedRecord> records;
  ResultContext context;            // what the result document records besides the Summary

  bool usable() const { return summary.IsUsable() && summary.estimate.parameters.IsValid(nullptr); }
  /// "<input>: <estimator> <status>: <message>" for an estimate that is not usable.
  std::string FailureMessage() const;
  /// The result document (estimators/result_json.h), as `hosmid identify` writes it.
  std::string ToJson() const { return ResultToJson(summary, context); }
  /// The human summary `hosmid identify` prints: status, the parameter table with
  /// standard errors, the model, glitches, the residual tests' line, notes.
  std::string Report() const;
};

/// identify's model flags (docs/conventions.md §5) — --model (empty = keep the options'
/// own), --fix NAME=VALUE… and --bound NAME=LO:HI… — into options->output_error (the
/// syntax of the config JSON's output_error.model, .fixed and .bounds, which they
/// extend); shared by the CLI, its fuzzer and the Python module. Throws
/// std::invalid_argument naming an unknown group or parameter, a malformed entry or
/// options that are not valid.
void ApplyModelFlags(const std::string& model, const std::vector<std::string>& fix,
                     const std::vector<std::string>& bound, EstimatorOptions* options);

/// Identifies the gyroscope from `records` (names[i] names records[i] in messages and in
/// the result; names may be empty, then "record 1", …). Throws std::invalid_argument on
/// bad input or options.
Identification Identify(std::span<const Recording> records, std::span<const std::string> names,
                        const IdentifyOptions& options = {});

}  // namespace hosmid

#endif  // HOSMID_ESTIMATORS_IDENTIFY_H_
