#include "tests/support/registry_with_toy.h"

#include <utility>
#include <vector>

#include "tests/support/toy_linear_regression.h"

namespace hosmid::testing {

const EstimatorRegistry& RegistryWithToyEstimator() {
  static const EstimatorRegistry registry = [] {
    std::vector<EstimatorRegistry::Row> rows = ProductionEstimatorRows();
    rows.insert(rows.end(), {
        // docs/estimators.md row: begin
        EstimatorRow<ToyLinearRegression>(
            "toy-linear", "toy: Eq. 7 in torque units, both channels in one least-squares solve"),
        // docs/estimators.md row: end
    });
    return EstimatorRegistry(std::move(rows));
  }();
  return registry;
}

}  // namespace hosmid::testing
