#ifndef HOSMID_ESTIMATORS_JOINT_REGRESSION_H_
#define HOSMID_ESTIMATORS_JOINT_REGRESSION_H_

// The exact-model joint regression (beyond the paper; registry name "joint").
//
// With D = Jy the nonlinear model of docs/conventions.md §1 is LINEAR in all seven parameters
// p = [h, Jy, Jz, k1, k2, k3, k4] once the torques stand on the right (c = cos θ,
// s = sin θ):
//   pitch:  h (ψ̇ c) + Jy (θ̈ + ψ̇² s c)                    + k1 θ + k2 θ̇ = τ1
//   yaw:    h (−θ̇ c) + Jy (−s² ψ̈ − 2 s c θ̇ ψ̇) + Jz ψ̈  + k3 ψ + k4 ψ̇ = τ2
// Both channels are stacked into one least-squares problem Φ p = τ over the valid
// window. Sharing h between the channels is what removes the near-collinearity the
// paper fights with Eqs. 28–34 (τ1 and ψ̇ are ≈0.9999 correlated, so within one channel
// 1/Jy and h/Jy cannot be told apart; across both, h is pinned by the yaw channel too).
// The columns are scaled to unit norm (their units differ by orders of magnitude) and
// each channel's rows are optionally re-weighted by the inverse of its first-pass
// residual RMS (two-step feasible weighted least squares). With D free it gains an
// eighth column (D: ψ̇² s c in pitch, −s² ψ̈ − 2 s c θ̇ ψ̇ in yaw, Jy then only θ̈).
// The linear form drops the large-angle terms (c = 1, s = 0): Eq. 7 in torque units.

#include <limits>
#include <string>

#include "estimators/equation_error_data.h"
#include "estimators/estimator.h"
#include "estimators/strategy_options.h"

namespace hosmid {

class JointRegression final : public Estimator {
 public:
  enum class Regressors {
    kExact,   // cos θ, sin θ and the D terms of docs/conventions.md §1 (default)
    kLinear,  // Eq. 7 (small angles)
  };
  /// The regression's own options; also the joint stage of eq9, eq11 and separated,
  /// which run it on their own valid window.
  struct RegressionOptions {
    Regressors regressors = Regressors::kExact;  // docs/conventions.md §1 or Eq. 7 regressors
    // Re-weight each channel by 1 / (its first-pass residual RMS), N·m⁻¹; on by default.
    bool reweight_channels = true;
    // Estimate D as an eighth parameter (docs/conventions.md §1); otherwise D = Jy.
    bool estimate_D = false;
    // Cutoff of the zero-phase low-pass applied to every column of Φ and to τ, Hz;
    // 0 = none. Exact for any cutoff (the equation is linear in p); it removes derivative
    // noise above the excitation band. Must stay below the Nyquist frequency.
    double prefilter_cutoff_hz = 0.0;
    // Larger column-scaled condition numbers of Φ count as singular (1).
    double max_condition_number = 1e12;
    bool IsValid(std::string* why) const;
  };
  /// The estimator "joint": the regression on its own valid window.
  struct Options : RegressionOptions {
    // Torque paired with the derivatives at t_k (equation_error_data.h): automatic =
    // held τ_k for true derivatives, ½ (τ_{k−1} + τ_k) for differentiated ones.
    TorqueAlignment torque_alignment = TorqueAlignment::kAutomatic;
  };

  struct Result {
    // kSuccess (parameters may be used: succeeded()), or why the regression gives no
    // estimate; never kNotConverged (a direct solve).
    Status status;
    Parameters parameters;   // D set only when estimate_D
    double condition_number = std::numeric_limits<double>::quiet_NaN();  // of Φ, scaled
    double residual_rms_pitch = std::numeric_limits<double>::quiet_NaN();  // N·m
    double residual_rms_yaw = std::numeric_limits<double>::quiet_NaN();    // N·m
  };

  JointRegression() : JointRegression(Options()) {}
  /// Throws std::invalid_argument if !options.IsValid.
  explicit JointRegression(const Options& options) : options_(ValidatedOptions(options)) {}
  std::string_view name() const override { return "joint"; }

  /// The regression alone on `window` (also a stage of eq9, eq11 and separated).
  static Result Solve(const EquationErrorData& window, const RegressionOptions& options);

 private:
  Summary DoEstimate(std::span<const DifferentiatedDataset> records, const hosmid::Estimate* start) const override;
  Options options_;
};

/// The JSON keys of the options (estimators/strategy_options.h).
void Fields(OptionsVisitor& v, JointRegression::RegressionOptions& o);
void Fields(OptionsVisitor& v, JointRegression::Options& o);
/// The key "torque_alignment", shared by every equation-error strategy's Fields.
void TorqueAlignmentField(OptionsVisitor& v, TorqueAlignment& alignment);

}  // namespace hosmid

#endif  // HOSMID_ESTIMATORS_JOINT_REGRESSION_H_
