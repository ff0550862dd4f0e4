#ifndef HOSMID_ESTIMATORS_EQ9_EXACT_SOLVE_H_
#define HOSMID_ESTIMATORS_EQ9_EXACT_SOLVE_H_

// Registry name "eq9": the paper's exact solve.
//   1. h from the law of the gyroscope (Eq. 28) [or, by default, h, Jy, Jz from the
//      exact-model joint regression; the paper's stages still run and are reported] over the valid window;
//   2. Jy, Jz by Newton–Raphson on Eq. 31 over the valid window (B = InputMatrix(Jy, Jz));
//   3. A = (Ẋ − B U) X⁻¹ from n = 4 samples (Eq. 9), chosen by column-pivoted QR on the
//      unit-RMS-scaled states so that X is as well conditioned as the record allows;
//   4. k1 = −a21 Jy, k2 = −a22 Jy, k3 = −a43 Jz, k4 = −a44 Jz (Eq. 7).
// Four samples carry no averaging: any derivative error or large-angle term at those
// instants enters A directly. The condition number of the (scaled) 4×4 X is reported.

#include <string>

#include "estimators/estimator.h"
#include "estimators/paper_stages.h"
#include "estimators/strategy_options.h"

namespace hosmid {

class Eq9ExactSolve final : public Estimator {
 public:
  // The stages' options (paper_stages.h), then the final solve's.
  struct Options : PaperStrategyOptions {
    // A 4×4 X (rows scaled to unit norm) with a larger condition number is singular (1).
    double max_condition_number = 1e8;
    bool IsValid(std::string* why) const { return PaperStrategyOptionsAreValid(*this, "eq9", why); }
  };

  Eq9ExactSolve() : Eq9ExactSolve(Options()) {}
  /// Throws std::invalid_argument if !options.IsValid.
  explicit Eq9ExactSolve(const Options& options) : options_(ValidatedOptions(options)) {}
  std::string_view name() const override { return "eq9"; }
  // Eq. 9 solves on 4 samples of one record: several records are refused.
  EstimatorTraits traits() const override { return {.refines_start = false, .several_records = false}; }

 private:
  Summary DoEstimate(std::span<const DifferentiatedDataset> records, const hosmid::Estimate* start) const override;
  Options options_;
};

/// The JSON keys of the options (estimators/strategy_options.h).
inline void Fields(OptionsVisitor& v, Eq9ExactSolve::Options& o) { PaperStrategyFields(v, o); }

}  // namespace hosmid

#endif  // HOSMID_ESTIMATORS_EQ9_EXACT_SOLVE_H_
