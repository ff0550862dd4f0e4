#ifndef HOSMID_ESTIMATORS_REGISTRY_H_
#define HOSMID_ESTIMATORS_REGISTRY_H_

// The estimators by name, from one explicit table in registry.cc (no static
// self-registration). Adding an estimator = its file pair + one row in that table (and
// its Options field in EstimatorOptions); the conformance tests then cover it.

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "estimators/estimator.h"
#include "estimators/estimator_options.h"

namespace hosmid {

/// The estimator registered as `name`, configured by its field of `options`. Throws
/// std::invalid_argument on an unknown name (listing the known ones) or invalid options.
std::unique_ptr<Estimator> MakeEstimator(std::string_view name,
                                         const EstimatorOptions& options = {});

/// Registered names, in table order.
std::vector<std::string> KnownEstimatorNames();

/// One line describing the estimator (for `hosmid list`); throws on an unknown name.
std::string_view EstimatorDescription(std::string_view name);

/// The most accurate registered pipeline: the first of "output-error", "separated" that
/// is registered.
std::string DefaultEstimatorName();

}  // namespace hosmid

#endif  // HOSMID_ESTIMATORS_REGISTRY_H_
