#ifndef HOSMID_CORE_LIPSCHITZ_SELECTION_H_
#define HOSMID_CORE_LIPSCHITZ_SELECTION_H_

// The automatic Lipschitz constant L ≥ sup |f^(n+1)| of the HOSM differentiators
// (HosmOptions::lipschitz = NaN; docs/differentiators.md, "Automatic L" and
// "Time-varying L"): the constant L from the estimated bound of f^(n+1), the time-varying
// L(t) from its local envelope, and the refinement of either by the agreement of the
// forward and time-reversed passes.

#include <cstddef>
#include <span>
#include <vector>

#include "core/differentiator_options.h"
#include "core/hosm_pass.h"

namespace hosmid {

/// The automatic L of HosmOptions: safety_factor × EstimateDerivativeBound of
/// order n+1, rad/s^(n+1); never below a floor of 1e-12 × (peak |f| / τ^(n+1)) so that
/// a constant record still gets a positive L.
double AutomaticLipschitz(std::span<const double> samples, double sample_time_s, int order,
                          double safety_factor);

/// The time-varying automatic L(t) of HosmOptions::lipschitz_profile, one
/// value per sample, rad/s^(n+1) (docs/differentiators.md, "Time-varying L"):
///  1. |f^(n+1)| at every sample from the Savitzky–Golay filter (polynomial order n+3)
///     at the window EstimateDerivativeBound chooses for the constant bound (record ends:
///     the nearest full window's value);
///  2. its local envelope: the maximum over a sliding window of ±H samples, H = 4 × the
///     mean spacing of the estimate's sign changes (two per period of its dominant
///     content), at least 4 (n + 1);
///  3. a limit on how fast L may fall: L_k = max_j E_j · exp(−|k − j| / T), T = 4H
///     samples (each side: it falls by at most e per T samples, rising early is harmless),
///     so that a converged differentiator stays converged (|L̇/L| ≤ 1/(T τ));
///  4. × safety_factor, and never below 1e-10 × the profile's own maximum (nor the
///     smallest normal double).
/// Requires ≥ 4 (n + 5) samples (throws std::invalid_argument otherwise).
struct LipschitzProfile {
  std::vector<double> lipschitz;  // L_k at each sample, rad/s^(n+1)
  double fall_samples = 0.0;      // T: L falls by at most a factor e per T samples
};
LipschitzProfile AutomaticLipschitzProfile(std::span<const double> samples,
                                           double sample_time_s, int order,
                                           double safety_factor);

/// The fall limit of AutomaticLipschitzProfile, in place: l_k ← max_j l_j exp(−|k − j| / T),
/// T = fall_samples > 0 (so l falls by at most a factor e per T samples either way).
void LimitLipschitzFall(double fall_samples, std::vector<double>* lipschitz);

/// The L a HOSM pass runs with: scale alone (constant L), or scale × profile_k.
struct LipschitzChoice {
  double scale = 1.0;                    // constant L, or the factor on the profile
  std::vector<double> profile;           // L(t) / scale per sample; empty: constant
  std::vector<double> profile_reversed;  // the same on the time-reversed record
  double fall_samples = 0.0;             // T of LimitLipschitzFall for the profile
};

/// The automatic L of `options` at the HOSM order n = `order` for the record f (step τ, s;
/// `reversed` = f time-reversed), with `pass` = HosmPassFor(order, n_f): L0 = AutomaticLipschitz
/// and, when options.lipschitz_profile allows and (for auto) the profile's max/min exceeds 10, the
/// time-varying L(t) of AutomaticLipschitzProfile. With options.refine_lipschitz the scale of
/// either is refined over L0 · 3^j, j = 6 … −16, by the disagreement of the forward and
/// time-reversed passes (their errors are of opposite sign for lag, L too small, and independent
/// for chattering and noise, L too large, so the disagreement is a truth-free proxy of the error):
/// for the constant L over the middle half of the record, for the profile per 1/16 of the record.
/// The profile is kept only when some candidate tracked f in at least one segment; otherwise the
/// refined constant L is used.
LipschitzChoice ChooseLipschitz(const HosmOptions& options, int order, HosmPassFunction pass,
                                std::span<const double> f, std::span<const double> reversed,
                                double tau);

}  // namespace hosmid

#endif  // HOSMID_CORE_LIPSCHITZ_SELECTION_H_
