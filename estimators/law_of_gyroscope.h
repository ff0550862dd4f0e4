#ifndef HOSMID_ESTIMATORS_LAW_OF_GYROSCOPE_H_
#define HOSMID_ESTIMATORS_LAW_OF_GYROSCOPE_H_

// Stage 1 of the paper's method: the spin momentum h from the law of the gyroscope
// (Eqs. 26–28). The gyroscopic torque dominates each channel's balance, so
//   pitch:  h ψ̇ ≈ τ1        yaw:  −h θ̇ ≈ τ2,
// and h is the average of the per-sample ratios (Eq. 28),
//   h = (1/L) Σ τ1,k / ψ̇k   (and/or  −(1/L) Σ τ2,k / θ̇k),
// over the L samples whose rate is far from zero. The least-squares form minimizes
// Σ (τ1 − h ψ̇)² + Σ (τ2 + h θ̇)² instead: h = (Σ τ1 ψ̇ − Σ τ2 θ̇) / (Σ ψ̇² + Σ θ̇²),
// which weights each sample by its rate² and needs no guard.
// Neglected: Jy θ̈, k1 θ, k2 θ̇ (pitch) and Jz ψ̈, k3 ψ, k4 ψ̇ (yaw) — a bias of the
// order of their ratio to the torque (≈1e-4…1e-3 relative for the paper's gyroscope).

#include <limits>
#include <string>

#include "core/status.h"
#include "estimators/equation_error_data.h"

namespace hosmid {

class LawOfGyroscope {
 public:
  enum class Form {
    kPerSampleAverage,  // Eq. 28, the paper's average of τ/rate ratios
    kLeastSquares,      // the least-squares form above
  };
  enum class Channels {
    kBoth,   // pitch (τ1 / ψ̇) and yaw (−τ2 / θ̇) samples pooled
    kPitch,  // Eq. 27: torque on pitch, precession in yaw
    kYaw,    // Eq. 26: torque on yaw, precession in pitch
  };
  struct Options {
    Form form = Form::kPerSampleAverage;  // Eq. 28 (paper) or least squares
    Channels channels = Channels::kBoth;  // which balance(s) of Eqs. 26–27 to use
    // Eq. 28 guard: a sample enters the average only if |rate| ≥ this fraction of the
    // channel's peak |rate| over the window (1; dimensionless, in (0, 1]); ratios near
    // the rate's zero crossings are dominated by the neglected terms.
    double min_rate_fraction = 0.5;
    // Eq. 28 guard: and only if |τ| ≥ this fraction of the channel's peak |τ| (1).
    double min_torque_fraction = 0.1;
    bool IsValid(std::string* why) const;
  };

  struct Result {
    // kSuccess (h > 0 may be used: succeeded()), else kInsufficientExcitation and why.
    Status status;
    double h = std::numeric_limits<double>::quiet_NaN();  // N·m·s
    // Spread of the per-sample ratios (standard deviation, N·m·s); NaN for least squares.
    double ratio_spread = std::numeric_limits<double>::quiet_NaN();
    long samples_used = 0;  // L of Eq. 28
  };

  explicit LawOfGyroscope(const Options& options) : options_(options) {}
  Result Run(const EquationErrorData& window) const;

 private:
  Options options_;
};

}  // namespace hosmid

#endif  // HOSMID_ESTIMATORS_LAW_OF_GYROSCOPE_H_
