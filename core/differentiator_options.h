#ifndef HOSMID_CORE_DIFFERENTIATOR_OPTIONS_H_
#define HOSMID_CORE_DIFFERENTIATOR_OPTIONS_H_

// The settings of every differentiator (core/differentiator.h, the factory table), and
// the modes they name.

#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "core/differentiator_gains.h"
#include "core/levant_differentiator.h"
#include "core/order_selection.h"

namespace hosmid {

enum class DifferentiationMode {
  kCausal,           // one pass forward in time (what runs on-line)
  kForwardBackward,  // offline: forward pass and a pass on the time-reversed record, blended
  kOffline,          // the best of forward-backward HOSM, Savitzky-Golay and the RTS smoother
                     // for the record, chosen without the truth (ChooseOfflineDifferentiator)
};
std::string_view ToString(DifferentiationMode mode);
/// "causal" | "forward-backward" | "offline"; throws std::invalid_argument otherwise.
DifferentiationMode DifferentiationModeFromString(std::string_view name);

/// Whether the automatic L may vary along the record (AutomaticLipschitzProfile,
/// core/lipschitz_selection.h).
enum class LipschitzProfileUse {
  kAuto,  // L(t) when the local bound varies by more than a factor 10 along the record
          // (and, refined, when some scale of it tracks f: ChooseLipschitz)
  kOn,    // always L(t) (automatic L only)
  kOff,   // always one constant L
};
std::string_view ToString(LipschitzProfileUse use);
/// "auto" | "on" | "off"; throws std::invalid_argument otherwise.
LipschitzProfileUse LipschitzProfileUseFromString(std::string_view name);

struct DifferentiatorOptions {
  // levant | filtering | savitzky-golay | central-difference | rts-smoother | kalman | auto
  // (KnownDifferentiatorNames; auto is the default of `hosmid differentiate`,
  // core/auto_differentiator.h).
  std::string name = "levant";
  // HOSM order n: z0 … zn estimate f … f^(n); 2 … 7 (accelerations need n ≥ 2), Eq. 18.
  // Use n above the number of derivatives needed (docs/conventions.md §3). kAutomaticOrder
  // (0) = chosen from the record's noise and derivative bounds by DifferentiateRecording
  // (ChooseHosmOrder, core/order_selection.h; `--order auto`).
  // kBestOrder (−1) = the HOSM order and filtering order, or the tuned Kalman filter, that
  // best match the record's smoothed derivatives (ChooseHosmByReference,
  // core/differentiate_recording.h; ~10× slower).
  // For rts-smoother and kalman the order m of its state model x = [f … f^(m)], 2 … 5 (3 constant
  // jerk, 4 constant snap; kAutomaticOrder = tuned per channel, core/kalman_tuning.h),
  // core/rts_smoother.h. auto needs kAutomaticOrder.
  int order = 5;
  // Livne–Levant Taylor terms (default) or the paper's explicit Euler (docs/conventions.md §3).
  Discretization discretization = Discretization::kTaylor;
  // L ≥ sup |f^(n+1)|, rad/s^(n+1) (Eq. 21). NaN = automatic: lipschitz_safety_factor ×
  // the bound estimated from the record (EstimateDerivativeBound), per channel.
  double lipschitz = std::numeric_limits<double>::quiet_NaN();
  // Factor on the estimated sup |f^(n+1)| for the automatic L; about 3 is best under
  // noise, below 0.3 does not converge (docs/conventions.md §4).
  double lipschitz_safety_factor = 3.0;
  // Automatic L only: refine L0 = factor × bound over L0 · 3^j, j = 6 … −16, by the
  // agreement of the forward and time-reversed passes (docs/differentiators.md). The
  // bound of a record's f^(n+1) is often set by content the estimates do not need
  // (lightly excited nutation, integrator or quantization noise), so L0 alone can be
  // far too large for a noiseless record.
  bool refine_lipschitz = true;
  // Automatic L only: a time-varying L(t), rad/s^(n+1) per sample (Levant & Livne 2018
  // variable gains; AutomaticLipschitzProfile), auto | on | off. A record whose f^(n+1)
  // falls by orders of magnitude (a decaying nutation) needs it; "auto" keeps the
  // constant L where the local bound varies less than 10× (ChooseLipschitz).
  LipschitzProfileUse lipschitz_profile = LipschitzProfileUse::kAuto;
  // Causal, forward–backward (non-causal, offline records), or offline (chosen by
  // DifferentiateRecording among forward–backward HOSM, Savitzky–Golay and the RTS smoother).
  DifferentiationMode mode = DifferentiationMode::kCausal;
  // Filtering order n_f ≥ 1 of the filtering differentiator; n + n_f ≤ 7.
  int filtering_order = 2;
  // Gains for L = 1 (docs/conventions.md §3): levant-yu2018 (default), levant2003, or user.
  GainSet gain_set = GainSet::kLevantYu2018;
  // Non-recursive λ̃0 … λ̃N (N = n, or n + n_f when filtering) when gain_set is user.
  std::vector<double> user_gains;
  // Savitzky–Golay window, samples (odd, > polynomial order); 0 = automatic
  // (AutomaticSavitzkyGolayHalfWidth).
  int savitzky_golay_window = 0;
  // Savitzky–Golay polynomial degree, ≥ 2.
  int savitzky_golay_polynomial_order = 4;
  // rts-smoother and kalman at an explicit model order: factor on the process noise
  // density q = B² τ of the record's own model (core/rts_smoother.h); positive. At the
  // automatic order they tune the process noise themselves (then it must stay 1).
  double process_noise_factor = 1.0;
  // Minimum time excluded from the start of the valid window, s (the convergence
  // transient is always excluded). On the docs/conventions.md §4 multisine, equation-error regressions
  // should skip the 2.5 s fade-in; that is the estimator's choice, so the default is 0.
  double skip_s = 0.0;

  bool IsValid(std::string* why) const;
  /// Throws std::invalid_argument with the reason when !IsValid.
  void Validate() const;

  /// Field by field; two NaN (automatic) `lipschitz` values are equal. Pipelines that
  /// differ in any field (user_gains included) never share a differentiated dataset.
  bool operator==(const DifferentiatorOptions& other) const;
};

/// The RTS smoother's model order for DifferentiatorOptions::order = kAutomaticOrder:
/// constant jerk.
inline constexpr int kDefaultRtsModelOrder = 3;

/// Whether DifferentiatorOptions::name is a HOSM differentiator (levant, filtering), to
/// which order, L, gains and mode apply.
bool IsHosmDifferentiator(std::string_view name);

}  // namespace hosmid

#endif  // HOSMID_CORE_DIFFERENTIATOR_OPTIONS_H_
