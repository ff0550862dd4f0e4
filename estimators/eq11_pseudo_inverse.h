#ifndef HOSMID_ESTIMATORS_EQ11_PSEUDO_INVERSE_H_
#define HOSMID_ESTIMATORS_EQ11_PSEUDO_INVERSE_H_

// Registry name "eq11": the paper's Moore–Penrose solve over the whole valid window.
//   1. h from the law of the gyroscope (Eq. 28) [or, by default, h, Jy, Jz from the
//      exact-model joint regression; the paper's stages still run and are reported];
//   2. Jy, Jz by Newton–Raphson on Eq. 31 (B = InputMatrix(Jy, Jz));
//   3. A = (Ẋ − B U) Xᵀ (X Xᵀ)⁻¹ over the N valid samples (Eq. 11), every element of
//      rows 2 and 4 free (no structural zeros), via column-scaled QR;
//   4. k1 = −a21 Jy, k2 = −a22 Jy, k3 = −a43 Jz, k4 = −a44 Jz (Eq. 7).
// Row 2 of this A is the final identification of the Newton–Raphson stage. The small
// k's sit next to the large gyroscopic terms in nearly collinear regressors, which is
// why the paper's Table 1 shows 12–35 % errors even without noise.

#include <string>

#include "estimators/estimator.h"
#include "estimators/paper_stages.h"
#include "estimators/strategy_options.h"

namespace hosmid {

class Eq11PseudoInverse final : public Estimator {
 public:
  // The stages' options (paper_stages.h), then the final solve's.
  struct Options : PaperStrategyOptions {
    // X (N×4, columns scaled to unit norm) with a larger condition number is singular (1).
    double max_condition_number = 1e10;
    bool IsValid(std::string* why) const { return PaperStrategyOptionsAreValid(*this, "eq11", why); }
  };

  Eq11PseudoInverse() : Eq11PseudoInverse(Options()) {}
  /// Throws std::invalid_argument if !options.IsValid.
  explicit Eq11PseudoInverse(const Options& options) : options_(ValidatedOptions(options)) {}
  std::string_view name() const override { return "eq11"; }

 private:
  Summary DoEstimate(std::span<const DifferentiatedDataset> records, const hosmid::Estimate* start) const override;
  Options options_;
};

/// The JSON keys of the options (estimators/strategy_options.h).
inline void Fields(OptionsVisitor& v, Eq11PseudoInverse::Options& o) { PaperStrategyFields(v, o); }

}  // namespace hosmid

#endif  // HOSMID_ESTIMATORS_EQ11_PSEUDO_INVERSE_H_
