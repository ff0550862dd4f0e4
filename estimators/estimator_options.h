#ifndef HOSMID_ESTIMATORS_ESTIMATOR_OPTIONS_H_
#define HOSMID_ESTIMATORS_ESTIMATOR_OPTIONS_H_

// The options of every registered strategy in one struct. MakeEstimator(name, options)
// hands each strategy its own part, as its registry row says (estimators/registry.h).
// Loading from JSON (`hosmid identify --config FILE.json`) accepts any subset of the
// rows' options, one top-level key per row, nested as in the Options structs, and
// rejects unknown keys:
//   {"separated": {"regressors": "linear", "newton_raphson": {"max_iterations": 10}},
//    "eq11": {"law_of_gyroscope": {"form": "least-squares"}}}

#include <any>
#include <filesystem>
#include <functional>
#include <map>
#include <stdexcept>
#include <string>
#include <string_view>

#include "estimators/eq11_pseudo_inverse.h"
#include "estimators/eq9_exact_solve.h"
#include "estimators/joint_regression.h"
#include "estimators/output_error.h"
#include "estimators/separated_regression.h"
#include "estimators/strategy_options.h"

namespace hosmid {

class EstimatorRegistry;

struct EstimatorOptions {
  Eq9ExactSolve::Options eq9;              // "eq9": Eq. 9, exact solve on 4 samples
  Eq11PseudoInverse::Options eq11;         // "eq11": Eq. 11, Moore–Penrose over the window
  SeparatedRegression::Options separated;  // "separated": Eqs. 33–34
  JointRegression::Options joint;          // "joint": exact model, all seven at once
  OutputErrorEstimator::Options output_error;  // "output-error": nonlinear fit (docs/conventions.md §4)
  // The options of registry rows without a field above (EstimatorRow<Strategy>(name, …)
  // in registry.h), by registry name; a missing entry holds that strategy's defaults.
  std::map<std::string, std::any, std::less<>> extra;
  // "columns": the column map of the records identify reads (core/column_map.h, the
  // syntax of --columns, which wins over it); "" = the columns by their header names.
  // Not an estimator's option: identify's config file is where a log's layout is kept.
  std::string columns;

  /// The `extra` options of row `name`, inserted with T's defaults if missing. Throws
  /// std::invalid_argument if they are not a T.
  template <typename T>
  T& Extra(std::string_view name);
  /// The same, read-only: T's defaults if missing.
  template <typename T>
  T Extra(std::string_view name) const;

  /// The options of every row of the production registry valid
  /// (EstimatorRegistry::OptionsAreValid); `why` names the first bad field.
  bool IsValid(std::string* why) const;
};

/// Parses a JSON object with one key per registry row (registry.h: the row's name with
/// '-' as '_', e.g. "output_error"), each optional (missing ones keep their defaults),
/// and the key "columns" (a column map, checked by ColumnMap::Parse).
/// Throws std::invalid_argument on malformed JSON, an unknown key (naming its path, e.g.
/// "separated.regresors", and the known keys), a value of the wrong type or an unknown
/// enumerator, and on options that are not valid. Without `registry`, the production one.
EstimatorOptions EstimatorOptionsFromJson(std::string_view json_text);
EstimatorOptions EstimatorOptionsFromJson(std::string_view json_text,
                                          const EstimatorRegistry& registry);
/// The same from a file; the file name is prefixed to any error.
EstimatorOptions ReadEstimatorOptionsJson(const std::filesystem::path& path);
/// Every row's options, as accepted by EstimatorOptionsFromJson (round trip).
std::string EstimatorOptionsToJson(const EstimatorOptions& options);
std::string EstimatorOptionsToJson(const EstimatorOptions& options,
                                   const EstimatorRegistry& registry);

/// The JSON keys of the output-error options (strategy_options.h).
void Fields(OptionsVisitor& v, OutputErrorEstimator::Options& o);

// ---- Implementation -----------------------------------------------------------------

namespace internal {
// `value` as a T (std::any or const std::any), else std::invalid_argument naming the row.
template <typename T, typename Any>
auto& ExtraAs(Any& value, std::string_view name) {
  auto* options = std::any_cast<T>(&value);
  if (options == nullptr) {
    throw std::invalid_argument("estimator options '" + std::string(name) + "' are of another type");
  }
  return *options;
}
}  // namespace internal

template <typename T>
T& EstimatorOptions::Extra(std::string_view name) {
  auto it = extra.find(name);
  if (it == extra.end()) it = extra.emplace(std::string(name), T{}).first;
  return internal::ExtraAs<T>(it->second, name);
}

template <typename T>
T EstimatorOptions::Extra(std::string_view name) const {
  const auto it = extra.find(name);
  return it == extra.end() ? T{} : internal::ExtraAs<T>(it->second, name);
}

}  // namespace hosmid

#endif  // HOSMID_ESTIMATORS_ESTIMATOR_OPTIONS_H_
