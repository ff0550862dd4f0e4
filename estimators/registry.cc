#include "estimators/registry.h"

#include <algorithm>
#include <stdexcept>
#include <string>

#include <fmt/format.h>

#include "estimators/eq11_pseudo_inverse.h"
#include "estimators/eq9_exact_solve.h"
#include "estimators/joint_regression.h"
#include "estimators/output_error.h"
#include "estimators/separated_regression.h"

namespace hosmid {
namespace {

// The output-error fit with its start estimator made by the same registry.
std::unique_ptr<Estimator> MakeOutputError(const EstimatorOptions& o,
                                           const EstimatorRegistry& registry) {
  // Validate first: the start estimator is made through the registry, and naming this
  // row itself would recurse.
  std::string why;
  if (!o.output_error.IsValid(&why)) throw std::invalid_argument("output-error options: " + why);
  const std::string& start = o.output_error.start_estimator;
  if (start == OutputErrorEstimator::kName) {
    throw std::invalid_argument("output-error options: start_estimator cannot be output-error itself");
  }
  return std::make_unique<OutputErrorEstimator>(o.output_error,
                                                start.empty() ? nullptr : registry.Make(start, o));
}

}  // namespace

// THE table. One row per estimator.
std::vector<EstimatorRegistry::Row> ProductionEstimatorRows() {
  return {
      EstimatorRow<Eq9ExactSolve>(
          "eq9", "paper Eq. 9: h (Eq. 28), Jy/Jz (Eq. 31), A exactly from 4 well-conditioned samples",
          &EstimatorOptions::eq9),
      EstimatorRow<Eq11PseudoInverse>(
          "eq11", "paper Eq. 11: h (Eq. 28), Jy/Jz (Eq. 31), A by Moore-Penrose pseudo-inverse",
          &EstimatorOptions::eq11),
      EstimatorRow<SeparatedRegression>(
          "separated", "paper Eqs. 33-34: large parameters first, small ones regressed separately "
                       "with exact nonlinear regressors",
          &EstimatorOptions::separated),
      EstimatorRow<JointRegression>(
          "joint", "exact nonlinear model, linear in all seven parameters: one column-scaled "
                   "least-squares solve",
          &EstimatorOptions::joint),
      {"output-error", "nonlinear model fitted to the measured angles (Ceres), started from "
                       "separated, NLopt global fallback; standard errors and Cramér–Rao bound",
       FieldOptions(&EstimatorOptions::output_error), MakeOutputError},
  };
}

const EstimatorRegistry& ProductionRegistry() {
  static const EstimatorRegistry registry(ProductionEstimatorRows());
  return registry;
}

std::string OptionsKey(std::string_view name) {
  std::string key(name);
  std::replace(key.begin(), key.end(), '-', '_');
  return key;
}

EstimatorRegistry::EstimatorRegistry(std::vector<Row> rows) : rows_(std::move(rows)) {
  if (rows_.empty()) throw std::invalid_argument("an estimator registry needs at least one row");
  for (std::size_t i = 0; i < rows_.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (OptionsKey(rows_[j].name) == OptionsKey(rows_[i].name)) {
        throw std::invalid_argument(fmt::format("estimator rows '{}' and '{}' share a name or options key",
                                                rows_[j].name, rows_[i].name));
      }
    }
  }
}

const EstimatorRegistry::Row& EstimatorRegistry::Find(std::string_view name) const {
  for (const Row& row : rows_) {
    if (row.name == name) return row;
  }
  throw std::invalid_argument(fmt::format("unknown estimator '{}' (known: {})", name,
                                          fmt::join(Names(), ", ")));
}

std::unique_ptr<Estimator> EstimatorRegistry::Make(std::string_view name,
                                                   const EstimatorOptions& options) const {
  return Find(name).make(options, *this);  // each constructor validates its options
}

std::vector<std::string> EstimatorRegistry::Names() const {
  std::vector<std::string> names;
  for (const Row& row : rows_) names.push_back(row.name);
  return names;
}

std::string_view EstimatorRegistry::Description(std::string_view name) const {
  return Find(name).description;
}

EstimatorTraits EstimatorRegistry::Traits(std::string_view name) const {
  return Make(name, EstimatorOptions{})->traits();
}

std::string EstimatorRegistry::DefaultName() const {
  for (std::string_view preferred : {"output-error", "separated"}) {
    for (const Row& row : rows_) {
      if (row.name == preferred) return row.name;
    }
  }
  return rows_.front().name;
}

void EstimatorRegistry::VisitOptions(OptionsVisitor& v, EstimatorOptions& options) const {
  for (const Row& row : rows_) {
    if (!row.options.fields) continue;  // a strategy without options
    v.Nested(OptionsKey(row.name).c_str(),
             [&](OptionsVisitor& nested) { row.options.fields(nested, options); });
  }
}

bool EstimatorRegistry::OptionsAreValid(const EstimatorOptions& options, std::string* why) const {
  for (const Row& row : rows_) {
    if (row.options.is_valid && !row.options.is_valid(options, why)) return false;
  }
  return true;
}

std::unique_ptr<Estimator> MakeEstimator(std::string_view name, const EstimatorOptions& options) {
  return ProductionRegistry().Make(name, options);
}

std::vector<std::string> KnownEstimatorNames() { return ProductionRegistry().Names(); }

std::string_view EstimatorDescription(std::string_view name) {
  return ProductionRegistry().Description(name);
}

std::string DefaultEstimatorName() { return ProductionRegistry().DefaultName(); }

EstimatorTraits EstimatorTraitsOf(std::string_view name) { return ProductionRegistry().Traits(name); }

}  // namespace hosmid
