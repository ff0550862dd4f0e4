#ifndef HOSMID_TESTS_SUPPORT_REGISTRY_WITH_TOY_H_
#define HOSMID_TESTS_SUPPORT_REGISTRY_WITH_TOY_H_

// The production registry plus the toy estimator of docs/estimators.md ("How to add an
// estimator"), added exactly as that page adds it to ProductionEstimatorRows(): the toy's
// file pair (tests/support/toy_linear_regression.{h,cc}) and one row. The toy is not in
// the production table; tests/estimators/toy_estimator_test.cc checks the page against
// these files, and the conformance suite runs on the toy.

#include <string>

#include "estimators/registry.h"

namespace hosmid::testing {

/// The registry name of the toy.
inline constexpr const char* kToyEstimatorName = "toy-linear";

/// ProductionEstimatorRows() followed by the toy's row. Built once.
const EstimatorRegistry& RegistryWithToyEstimator();

}  // namespace hosmid::testing

#endif  // HOSMID_TESTS_SUPPORT_REGISTRY_WITH_TOY_H_
