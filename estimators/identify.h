#ifndef HOSMID_ESTIMATORS_IDENTIFY_H_
#define HOSMID_ESTIMATORS_IDENTIFY_H_

// The identification pipeline of `hosmid identify` as a library call, shared by the CLI,
// the Python module and the experiments (docs/architecture.md walks it file by file):
//
//   IdentifyRequest (what the front end asked) → Identifier (validated once, the
//   estimator made) → per record: checks (length, torques that excite) → glitch
//   screening (core/outlier_screening.h) → differentiation (core/differentiate_recording.h)
//   → the estimator on all records at once (estimators/estimator.h: a span) → residual
//   tests (estimators/residual_diagnostics.h) → Identification (estimators/identification.h),
//   written by estimators/result_json.h.
//
// Several records of one gyroscope go to the estimator together: output-error shares the
// physical parameters and gives each record its own initial state and each log its
// offsets; the equation-error strategies stack their rows; eq9 refuses them.
//
// Bad input (a record too short, torques zero in every row, bad options) throws
// std::invalid_argument naming the record and the problem; a numerical outcome (no
// convergence, an unusable estimate) is the Summary's status, never an exception.

#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/differentiate_recording.h"
#include "core/differentiator_options.h"
#include "core/recording.h"
#include "estimators/differentiator_request.h"
#include "estimators/estimator.h"
#include "estimators/estimator_options.h"
#include "estimators/identification.h"
#include "solvers/output_error_fit.h"

namespace hosmid {

/// What a front end asks of `hosmid identify` (the CLI's flags, Python's keywords), built
/// once. Defaulting policy lives here: Resolve() says what runs.
struct IdentifyRequest {
  // Registry name of the estimator; "" = the registry's default (output-error).
  std::string estimator;
  // The estimators' options (`--config OPTIONS.json`).
  EstimatorOptions estimator_options;
  // `--model`: "auto", "nominal" or groups "offsets,bias,…"; "" = the options' own.
  std::string model;
  // `--segments`: "auto", "off" or a length in seconds (multiple shooting); "" = the
  // options' own.
  std::string segments;
  // `--noise-model`: "auto", "output" or "process"; "" = the options' own.
  std::string noise_model;
  // `--friction-velocity`: v_s of the Coulomb friction, rad/s (> 0); 0 = the options' own.
  double friction_velocity = 0.0;
  // `--fix NAME=VALUE`, `--bound NAME=LO:HI` (SI units; kAllParameterNames): added to
  // the options' output_error.fixed and .bounds.
  std::map<std::string, double> fixed;
  std::map<std::string, ParameterBound> bounds;
  // The differentiator of the equation-error stages: identify's default (mode offline:
  // the held-out choice among forward–backward Levant, Savitzky–Golay and the RTS
  // smoother) with the front end's differentiator flags applied.
  DifferentiatorOptions differentiator = DefaultIdentifyDifferentiatorOptions();
  // Whether the front end named a differentiator or an order, and a mode: naming one
  // without a mode asks for that differentiator itself, so the default mode offline
  // gives way (WithExplicitDifferentiatorChoice).
  bool differentiator_named = false;
  bool differentiator_mode_given = false;

  /// Every part valid: a known estimator, options that validate, a model that parses,
  /// fixed and bounded parameters that exist, a differentiator that validates. `why`
  /// names the first problem.
  bool IsValid(std::string* why) const;
};

/// A request made ready to run: validated once, its estimator made.
class Identifier {
 public:
  /// Throws std::invalid_argument with IsValid's reason.
  explicit Identifier(const IdentifyRequest& request);
  ~Identifier();
  Identifier(const Identifier&) = delete;
  Identifier& operator=(const Identifier&) = delete;

  /// Identifies the gyroscope from `records` (names[i] names records[i] in messages and
  /// in the result; names may be empty, then "record 1", …; records with the same name
  /// are one log and share its sensor offsets). Throws std::invalid_argument on bad input.
  Identification Run(std::span<const Recording> records, std::span<const std::string> names) const;

  /// The registry name that runs, and the options it runs with.
  const std::string& estimator() const { return estimator_name_; }
  const EstimatorOptions& estimator_options() const { return options_; }
  const DifferentiatorOptions& differentiator() const { return differentiator_; }

 private:
  std::string estimator_name_;
  EstimatorOptions options_;
  DifferentiatorOptions differentiator_;
  std::unique_ptr<Estimator> estimator_;
};

/// Identifier(request).Run(records, names).
Identification Identify(std::span<const Recording> records, std::span<const std::string> names,
                        const IdentifyRequest& request = {});

}  // namespace hosmid

#endif  // HOSMID_ESTIMATORS_IDENTIFY_H_
