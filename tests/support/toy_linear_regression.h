#ifndef HOSMID_TESTS_SUPPORT_TOY_LINEAR_REGRESSION_H_
#define HOSMID_TESTS_SUPPORT_TOY_LINEAR_REGRESSION_H_

// Registry name "toy-linear": the small-angle model of Eq. 7 in torque units, linear in
// p = [h, Jy, Jz, k1, k2, k3, k4], both channels in one least-squares solve:
//   pitch:   h ψ̇ + Jy θ̈ + k1 θ + k2 θ̇ = τ1
//   yaw:    −h θ̇ + Jz ψ̈ + k3 ψ + k4 ψ̇ = τ2
// (the joint regression's linear form, without its channel weights). The worked example
// of docs/estimators.md, "How to add an estimator".

#include <string>
#include <string_view>

#include "estimators/estimator.h"
#include "estimators/strategy_options.h"

namespace hosmid {

class ToyLinearRegression final : public Estimator {
 public:
  struct Options {
    // A regressor (columns scaled to unit norm) with a larger condition number is singular (1).
    double max_condition_number = 1e12;
    bool IsValid(std::string* why) const;
  };

  /// Throws std::invalid_argument if !options.IsValid.
  explicit ToyLinearRegression(const Options& options) : options_(ValidatedOptions(options)) {}
  std::string_view name() const override { return "toy-linear"; }

 private:
  Summary DoEstimate(std::span<const DifferentiatedDataset> records, const hosmid::Estimate* start) const override;
  Options options_;
};

/// The JSON keys of the options: {"toy_linear": {"max_condition_number": 1e12}}.
void Fields(OptionsVisitor& v, ToyLinearRegression::Options& o);

}  // namespace hosmid

#endif  // HOSMID_TESTS_SUPPORT_TOY_LINEAR_REGRESSION_H_
