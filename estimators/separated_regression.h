#ifndef HOSMID_ESTIMATORS_SEPARATED_REGRESSION_H_
#define HOSMID_ESTIMATORS_SEPARATED_REGRESSION_H_

// Registry name "separated": the separated regression of Eqs. 33–34.
//
// The large parameters h, Jy, Jz come first, then each channel's known terms are moved
// to the left, the structural zero enforced (a23 = 0: no ψ in the pitch row; a41 = 0:
// no θ in the yaw row) and only the small parameters regressed. The two regressor forms:
//
//   exact (default; docs/conventions.md §1, c = cos θ, s = sin θ, D = Jy):
//     τ1 − h ψ̇ c − Jy (θ̈ + ψ̇² s c)                        = k1 θ + k2 θ̇
//     τ2 + h θ̇ c − Jz ψ̈ + Jy (s² ψ̈ + 2 s c θ̇ ψ̇)           = k3 ψ + k4 ψ̇
//   linear (the paper's Eq. 34, with a24 = −h/Jy, b21 = 1/Jy, a42 = h/Jz, b42 = 1/Jz):
//     θ̈ − a24 ψ̇ − b21 τ1 = a21 θ + a22 θ̇,   ψ̈ − a42 θ̇ − b42 τ2 = a43 ψ + a44 ψ̇,
//     k1 = −a21 Jy, k2 = −a22 Jy, k3 = −a43 Jz, k4 = −a44 Jz.
//
// The small terms are ≈1 % of the torque, so any relative error in h, Jy, Jz is
// amplified about a hundredfold into the k's. Where h, Jy, Jz come from:
//   joint (default): the exact-model joint regression (joint_regression.h), accurate
//     to the derivative error; the paper's stages still run and are reported;
//   paper: the law of the gyroscope (Eq. 28) and Newton–Raphson on Eq. 31.

#include <string>

#include "estimators/estimator.h"
#include "estimators/paper_stages.h"
#include "estimators/strategy_options.h"

namespace hosmid {

class SeparatedRegression final : public Estimator {
 public:
  enum class Regressors {
    kExact,   // docs/conventions.md §1 terms with cos θ, sin θ (default)
    kLinear,  // the paper's Eq. 34
  };
  // The stages' options (paper_stages.h), then Eq. 34's.
  struct Options : PaperStrategyOptions {
    Regressors regressors = Regressors::kExact;  // form of Eq. 34
    // Cutoff of the zero-phase low-pass applied to both sides of Eq. 34, Hz; 0 = none.
    // Exact (Eq. 34 is linear in the k's); the joint stage has its own, joint.prefilter_cutoff_hz.
    double prefilter_cutoff_hz = 0.0;
    // [θ θ̇] or [ψ ψ̇] (columns scaled) with a larger condition number is singular (1).
    double max_condition_number = 1e10;
    bool IsValid(std::string* why) const;
  };

  SeparatedRegression() : SeparatedRegression(Options()) {}
  /// Throws std::invalid_argument if !options.IsValid.
  explicit SeparatedRegression(const Options& options) : options_(ValidatedOptions(options)) {}
  std::string_view name() const override { return "separated"; }

 private:
  Summary DoEstimate(std::span<const DifferentiatedDataset> records, const hosmid::Estimate* start) const override;
  Options options_;
};

/// The JSON keys of the options (estimators/strategy_options.h).
void Fields(OptionsVisitor& v, SeparatedRegression::Options& o);

}  // namespace hosmid

#endif  // HOSMID_ESTIMATORS_SEPARATED_REGRESSION_H_
