#include "estimators/eq11_pseudo_inverse.h"

#include <utility>

#include <fmt/format.h>

#include "estimators/equation_error_data.h"
#include "estimators/equation_error_details.h"
#include "estimators/paper_stages.h"
#include "estimators/state_matrix.h"

namespace hosmid {

Summary Eq11PseudoInverse::DoEstimate(std::span<const DifferentiatedDataset> records,
                                      const hosmid::Estimate* start) const {
  Summary s;
  const std::optional<PaperStrategyStart> begin = StartPaperStrategy(records, options_, start, &s);
  if (!begin) return s;
  const EquationErrorData& w = begin->window;
  const LargeParameters& large = begin->large;
  const StateMatrixSolution a =
      SolveStateMatrixPseudoInverse(w, InputMatrix(large.Jy, large.Jz),
                                    options_.max_condition_number);
  s.condition_number = a.condition_number;
  EquationErrorDetailsOf(&s).condition_number_eq11 = a.condition_number;
  EquationErrorDetailsOf(&s).condition_number_eq11_unscaled = a.condition_number_unscaled;
  const std::string singular = fmt::format(
      "Eq. 11: X Xᵀ is singular (condition number of X {:.3g})", a.condition_number);
  return FinishStateMatrixEstimate(a, large, "eq11", "Eq. 11", singular, std::move(s));
}

}  // namespace hosmid
