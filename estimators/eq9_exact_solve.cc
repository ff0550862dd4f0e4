#include "estimators/eq9_exact_solve.h"

#include <utility>

#include <fmt/format.h>

#include "estimators/equation_error_data.h"
#include "estimators/equation_error_details.h"
#include "estimators/paper_stages.h"
#include "estimators/state_matrix.h"

namespace hosmid {

Summary Eq9ExactSolve::DoEstimate(std::span<const DifferentiatedDataset> records,
                                  const hosmid::Estimate* start) const {
  Summary s;
  const std::optional<PaperStrategyStart> begin = StartPaperStrategy(records, options_, start, &s);
  if (!begin) return s;
  const EquationErrorData& w = begin->window;
  const LargeParameters& large = begin->large;
  const std::array<Eigen::Index, 4> samples = SelectWellConditionedSamples(w);
  const StateMatrixSolution a =
      SolveStateMatrixExact(w, InputMatrix(large.Jy, large.Jz), samples,
                            options_.max_condition_number);
  s.condition_number = a.condition_number;
  s.samples_used = 4;
  EquationErrorDetails& d = EquationErrorDetailsOf(&s);
  d.condition_number_eq9 = a.condition_number;
  d.condition_number_eq9_unscaled = a.condition_number_unscaled;
  for (std::size_t i = 0; i < 4; ++i) {
    d.eq9_samples[i] = static_cast<double>(w.first_index + static_cast<std::size_t>(samples[i]));
  }
  const std::string singular = fmt::format(
      "Eq. 9: the 4x4 state matrix X is singular (condition number {:.3g})", a.condition_number);
  return FinishStateMatrixEstimate(a, large, "eq9", "Eq. 9", singular, std::move(s));
}

}  // namespace hosmid
