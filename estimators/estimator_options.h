#ifndef HOSMID_ESTIMATORS_ESTIMATOR_OPTIONS_H_
#define HOSMID_ESTIMATORS_ESTIMATOR_OPTIONS_H_

// The options of every registered strategy in one struct, one field per registry row.
// MakeEstimator(name, options) hands each strategy its own field. Loading from JSON
// (`hosmid identify --config FILE.json`) accepts any subset of the fields, nested as
// here, and rejects unknown keys:
//   {"separated": {"regressors": "linear", "newton_raphson": {"max_iterations": 10}},
//    "eq11": {"law_of_gyroscope": {"form": "least-squares"}}}

#include <filesystem>
#include <string>
#include <string_view>

#include "estimators/eq11_pseudo_inverse.h"
#include "estimators/eq9_exact_solve.h"
#include "estimators/joint_regression.h"
#include "estimators/output_error.h"
#include "estimators/separated_regression.h"

namespace hosmid {

struct EstimatorOptions {
  Eq9ExactSolve::Options eq9;              // "eq9": Eq. 9, exact solve on 4 samples
  Eq11PseudoInverse::Options eq11;         // "eq11": Eq. 11, Moore–Penrose over the window
  SeparatedRegression::Options separated;  // "separated": Eqs. 33–34
  JointRegression::Options joint;          // "joint": exact model, all seven at once
  OutputErrorEstimator::Options output_error;  // "output-error": nonlinear fit (docs/conventions.md §4)
  // A strategy added to the registry adds its Options here, plus one Fields() overload
  // in estimator_options.cc.

  /// Every strategy's options valid; `why` names the first bad field.
  bool IsValid(std::string* why) const;
};

/// Parses a JSON object whose keys are the fields above (each optional, missing fields
/// keep their defaults). Throws std::invalid_argument on malformed JSON, an unknown key
/// (naming its path, e.g. "separated.regresors", and the known keys), a value of the
/// wrong type or an unknown enumerator, and on options that are not IsValid.
EstimatorOptions EstimatorOptionsFromJson(std::string_view json_text);
/// The same from a file; the file name is prefixed to any error.
EstimatorOptions ReadEstimatorOptionsJson(const std::filesystem::path& path);
/// Every field, as accepted by EstimatorOptionsFromJson (round trip).
std::string EstimatorOptionsToJson(const EstimatorOptions& options);

}  // namespace hosmid

#endif  // HOSMID_ESTIMATORS_ESTIMATOR_OPTIONS_H_
