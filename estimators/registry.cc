#include "estimators/registry.h"

#include <array>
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

struct Entry {
  std::string_view name;
  std::string_view description;
  std::unique_ptr<Estimator> (*make)(const EstimatorOptions& options);
};

// THE table. One row per estimator.
constexpr std::array kTable = {
    Entry{"eq9", "paper Eq. 9: h (Eq. 28), Jy/Jz (Eq. 31), A exactly from 4 well-conditioned samples",
          [](const EstimatorOptions& o) -> std::unique_ptr<Estimator> {
            return std::make_unique<Eq9ExactSolve>(o.eq9);
          }},
    Entry{"eq11", "paper Eq. 11: h (Eq. 28), Jy/Jz (Eq. 31), A by Moore-Penrose pseudo-inverse",
          [](const EstimatorOptions& o) -> std::unique_ptr<Estimator> {
            return std::make_unique<Eq11PseudoInverse>(o.eq11);
          }},
    Entry{"separated", "paper Eqs. 33-34: large parameters first, small ones regressed separately "
                       "with exact nonlinear regressors",
          [](const EstimatorOptions& o) -> std::unique_ptr<Estimator> {
            return std::make_unique<SeparatedRegression>(o.separated);
          }},
    Entry{"joint", "exact nonlinear model, linear in all seven parameters: one column-scaled "
                   "least-squares solve",
          [](const EstimatorOptions& o) -> std::unique_ptr<Estimator> {
            return std::make_unique<JointRegression>(o.joint);
          }},
    Entry{"output-error", "nonlinear model fitted to the measured angles (Ceres), started from "
                          "separated, NLopt global fallback; standard errors and Cramér–Rao bound",
          [](const EstimatorOptions& o) -> std::unique_ptr<Estimator> {
            // Validate first: the start estimator is made through this table, and
            // start_estimator = "output-error" would recurse.
            std::string why;
            if (!o.output_error.IsValid(&why)) {
              throw std::invalid_argument("output-error options: " + why);
            }
            const std::string& start = o.output_error.start_estimator;
            return std::make_unique<OutputErrorEstimator>(
                o.output_error, start.empty() ? nullptr : MakeEstimator(start, o));
          }},
};

const Entry* Find(std::string_view name) {
  for (const Entry& e : kTable) {
    if (e.name == name) return &e;
  }
  return nullptr;
}

std::invalid_argument UnknownName(std::string_view name) {
  return std::invalid_argument(fmt::format("unknown estimator '{}' (known: {})", name,
                                           fmt::join(KnownEstimatorNames(), ", ")));
}

}  // namespace

std::unique_ptr<Estimator> MakeEstimator(std::string_view name, const EstimatorOptions& options) {
  const Entry* e = Find(name);
  if (e == nullptr) throw UnknownName(name);
  return e->make(options);  // each constructor validates its options
}

std::vector<std::string> KnownEstimatorNames() {
  std::vector<std::string> names;
  for (const Entry& e : kTable) names.emplace_back(e.name);
  return names;
}

std::string_view EstimatorDescription(std::string_view name) {
  const Entry* e = Find(name);
  if (e == nullptr) throw UnknownName(name);
  return e->description;
}

std::string DefaultEstimatorName() {
  for (std::string_view preferred : {"output-error", "separated"}) {
    if (Find(preferred) != nullptr) return std::string(preferred);
  }
  return std::string(kTable.front().name);
}

}  // namespace hosmid
