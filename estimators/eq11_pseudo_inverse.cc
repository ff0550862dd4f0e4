#include "estimators/eq11_pseudo_inverse.h"

#include <stdexcept>

#include <fmt/format.h>

#include "estimators/equation_error_data.h"
#include "estimators/paper_stages.h"
#include "estimators/state_matrix.h"

namespace hosmid {

bool Eq11PseudoInverse::Options::IsValid(std::string* why) const {
  if (!law_of_gyroscope.IsValid(why) || !newton_raphson.IsValid(why) || !joint.IsValid(why)) {
    return false;
  }
  if (!(max_condition_number > 1.0)) {
    if (why != nullptr) {
      *why = fmt::format("eq11.max_condition_number must be > 1, got {}", max_condition_number);
    }
    return false;
  }
  return true;
}

Eq11PseudoInverse::Eq11PseudoInverse() : Eq11PseudoInverse(Options()) {}

Eq11PseudoInverse::Eq11PseudoInverse(const Options& options) : options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument(why);
}

Summary Eq11PseudoInverse::DoEstimate(const DifferentiatedDataset& data,
                                      const hosmid::Estimate* start) const {
  const EquationErrorData w = ExtractValidWindow(data, options_.torque_alignment);
  if (auto problem = CheckEquationErrorData(w, kMinEquationErrorSamples)) {
    return FailedSummary(problem->status, problem->message);
  }
  Summary s;
  const LargeParameters large = IdentifyLargeParameters(
      w, options_.large_parameters, {options_.law_of_gyroscope, options_.newton_raphson},
      options_.joint, start, &s);
  if (!large.ok()) {
    s.status = large.status;
    s.message = large.message;
    return s;
  }
  const double h = large.h;
  const double Jy = large.Jy;
  const double Jz = large.Jz;
  const StateMatrixSolution a =
      SolveStateMatrixPseudoInverse(w, InputMatrix(Jy, Jz), options_.max_condition_number);
  s.condition_number = a.condition_number;
  s.samples_used = static_cast<std::size_t>(w.size());
  s.diagnostics["condition_number_eq11"] = a.condition_number;
  s.diagnostics["condition_number_eq11_unscaled"] = a.condition_number_unscaled;
  if (!a.well_conditioned) {
    s.status = a.zero_state >= 0 ? EstimatorStatus::kInsufficientExcitation
                                 : EstimatorStatus::kIllConditioned;
    s.message = fmt::format("Eq. 11: X Xᵀ is singular (condition number of X {:.3g})",
                            a.condition_number);
    return s;
  }
  s.estimate.parameters = ParametersFromStateMatrix(a.A, h, Jy, Jz);
  std::string why;
  if (!s.estimate.parameters.IsValid(&why)) {
    s.status = EstimatorStatus::kFailure;
    s.message = "Eq. 11 gives unphysical parameters: " + why;
    return s;
  }
  s.stages.emplace_back("eq11", s.estimate);
  s.status = large.status;
  s.message = large.message;
  return s;
}

}  // namespace hosmid
