#ifndef HOSMID_CORE_DIFFERENTIATOR_OPTIONS_H_
#define HOSMID_CORE_DIFFERENTIATOR_OPTIONS_H_

// The settings of the differentiators, in two layers (docs/differentiators.md, "Options"):
// - DifferentiatorSetting: what one differentiator of the factory table
//   (core/differentiator.h) is built from — a variant of one typed struct per kind
//   (LevantOptions … AutoOptions), everything explicit, nothing left to choose.
// - DifferentiatorOptions: what DifferentiateRecording (core/differentiate_recording.h) is
//   asked for — the kind, how its order is chosen (OrderPolicy: a fixed order, the
//   automatic order, order best), the mode (causal, forward–backward, or offline: the
//   differentiator itself chosen from the record), and the settings of every family of
//   differentiators, because order best, mode offline and auto combine several kinds
//   (mode offline's candidates are a HOSM, Savitzky–Golay and the RTS smoother whatever
//   the kind named). Its Fields() is the one field list of the JSON, the command-line
//   flags (experiments/hosmid/differentiator_flags.h) and the Python keywords.
// The front ends' defaulting rules live with the request, in estimators/differentiator_request.h.

#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "core/differentiator_gains.h"
#include "core/levant_differentiator.h"
#include "core/options_visitor.h"

namespace hosmid {

/// The registered differentiators (KnownDifferentiatorNames, core/differentiator.h), in
/// the order of DifferentiatorSetting's alternatives.
enum class DifferentiatorKind {
  kLevant,             // the Levant differentiator (Eq. 18)
  kFiltering,          // Levant's filtering differentiator
  kSavitzkyGolay,      // the Savitzky–Golay baseline
  kCentralDifference,  // the central-difference baseline
  kRtsSmoother,        // the Rauch–Tung–Striebel smoother (non-causal)
  kKalman,             // its forward Kalman filter (causal)
  kAuto,               // per channel levant at the sampling floor, else the tuned kalman
};
/// "levant" | "filtering" | "savitzky-golay" | "central-difference" | "rts-smoother" |
/// "kalman" | "auto".
std::string_view ToString(DifferentiatorKind kind);
/// The kind of a registered name; throws std::invalid_argument "unknown differentiator
/// '<name>'; known: …" otherwise.
DifferentiatorKind DifferentiatorKindFromString(std::string_view name);
/// Whether `kind` is a HOSM differentiator (levant, filtering), to which order, L, gains
/// and the forward–backward mode apply.
bool IsHosm(DifferentiatorKind kind);

/// The direction of a HOSM differentiator's passes.
enum class HosmDirection {
  kCausal,           // one pass forward in time (what runs on-line)
  kForwardBackward,  // offline: forward pass and a pass on the time-reversed record, blended
};
/// "causal" | "forward-backward".
std::string_view ToString(HosmDirection direction);

/// What DifferentiatorOptions::mode asks for.
enum class DifferentiationMode {
  kCausal,           // HOSM: one pass forward in time; the others as they are
  kForwardBackward,  // HOSM only: forward–backward passes (HosmDirection::kForwardBackward)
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

// ---- One typed struct per kind: DifferentiatorSetting. ------------------------------------

/// The HOSM settings besides the order and the direction: what levant and filtering take,
/// and auto's levant branch, order best's and mode offline's HOSM candidates.
struct HosmOptions {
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
  // variable gains; AutomaticLipschitzProfile). A record whose f^(n+1) falls by orders of
  // magnitude (a decaying nutation) needs it; auto keeps the constant L where the local
  // bound varies less than 10× (ChooseLipschitz).
  LipschitzProfileUse lipschitz_profile = LipschitzProfileUse::kAuto;
  // Gains for L = 1 (docs/conventions.md §3, Eq. 20): levant-yu2018 (default),
  // levant2003, or user.
  GainSet gain_set = GainSet::kLevantYu2018;
  // Non-recursive λ̃0 … λ̃N (N = n, or n + n_f when filtering) when gain_set is user.
  std::vector<double> user_gains;

  /// The checks that do not depend on the order: L, the profile, the safety factor,
  /// user gains only with the user gain set.
  bool IsValid(std::string* why) const;
  /// Field by field; two NaN (automatic) `lipschitz` values are equal.
  bool operator==(const HosmOptions& other) const;
};

/// levant: the Levant differentiator of order n (Eq. 18), core/hosm_differentiator.h.
struct LevantOptions {
  // n: z0 … zn estimate f … f^(n); 2 … 7 (accelerations need n ≥ 2), Eq. 18. Use n above
  // the number of derivatives needed (docs/conventions.md §3).
  int order = 5;
  // Causal, or forward–backward (non-causal, offline records; core/forward_backward.h).
  HosmDirection direction = HosmDirection::kCausal;
  HosmOptions hosm = {};  // discretization, L, gains

  bool IsValid(std::string* why) const;
  bool operator==(const LevantOptions&) const = default;
};

/// filtering: Levant's filtering differentiator of order n and filtering order n_f
/// (core/filtering_differentiator.h).
struct FilteringOptions {
  int order = 5;            // n, 2 … 5; n + n_f ≤ the gain set's highest order (7)
  int filtering_order = 2;  // n_f ≥ 1: integrations of the output error filtered
  HosmDirection direction = HosmDirection::kCausal;  // as LevantOptions::direction
  HosmOptions hosm = {};                             // discretization, L, gains (N = n + n_f)

  bool IsValid(std::string* why) const;
  bool operator==(const FilteringOptions&) const = default;
};

/// savitzky-golay: local least-squares polynomials (core/savitzky_golay_differentiator.h).
struct SavitzkyGolayOptions {
  // Window, samples (odd, > polynomial order); 0 = automatic (AutomaticSavitzkyGolayHalfWidth).
  int window = 0;
  // Polynomial degree p, 2 … 12.
  int polynomial_order = 4;

  bool IsValid(std::string* why) const;
  bool operator==(const SavitzkyGolayOptions&) const = default;
};

/// central-difference: the 3-point stencils (core/central_difference_differentiator.h).
struct CentralDifferenceOptions {
  bool IsValid(std::string* why) const;
  bool operator==(const CentralDifferenceOptions&) const = default;
};

/// The RTS smoother's model order when it is tuned, or DifferentiatorOptions' order is
/// automatic: constant jerk.
inline constexpr int kDefaultRtsModelOrder = 3;

/// rts-smoother: the Rauch–Tung–Striebel smoother of the record's own model
/// (core/rts_smoother.h), non-causal.
struct RtsSmootherOptions {
  // m: the state is [f … f^(m)], f^(m+1) white; 2 … 5 (3 constant jerk, 4 constant snap).
  // Empty: the model order and the bandwidth tuned to each channel by the held-out
  // residual (TuneRtsSmoother, core/kalman_tuning.h).
  std::optional<int> model_order = std::nullopt;
  // Factor on the process noise density q = B² τ of the record's own model; positive.
  double process_noise_factor = 1.0;

  bool IsValid(std::string* why) const;
  bool operator==(const RtsSmootherOptions&) const = default;
};

/// kalman: the RTS smoother's forward Kalman filter alone (core/rts_smoother.h), causal.
struct KalmanOptions {
  // m as RtsSmootherOptions::model_order; empty: the model order and the bandwidth per
  // derivative tuned to each channel (TuneKalmanFilter, core/kalman_tuning.h).
  std::optional<int> model_order = std::nullopt;
  // Factor on q = B² τ, positive; tuned (empty model order), the filter sets its own (1).
  double process_noise_factor = 1.0;

  bool IsValid(std::string* why) const;
  bool operator==(const KalmanOptions&) const = default;
};

/// auto: per channel the Levant differentiator at its automatic order where the noise is
/// below that order's sampling floor, the tuned Kalman filter otherwise
/// (core/auto_differentiator.h). Causal.
struct AutoOptions {
  HosmOptions levant = {};  // the levant branch's settings (its order is chosen per channel)

  bool IsValid(std::string* why) const;
  bool operator==(const AutoOptions&) const = default;
};

/// What one differentiator is built from (MakeDifferentiator). The alternatives are in
/// the order of DifferentiatorKind.
using DifferentiatorSetting =
    std::variant<LevantOptions, FilteringOptions, SavitzkyGolayOptions, CentralDifferenceOptions,
                 RtsSmootherOptions, KalmanOptions, AutoOptions>;

/// The kind of the alternative `setting` holds.
DifferentiatorKind KindOf(const DifferentiatorSetting& setting);
/// The alternative's IsValid.
bool IsValid(const DifferentiatorSetting& setting, std::string* why);
/// The HOSM order n of a levant or filtering setting, the model order m of a fixed
/// rts-smoother or kalman; empty for the others.
std::optional<int> OrderOf(const DifferentiatorSetting& setting);

// ---- The request: DifferentiatorOptions. -------------------------------------------------

/// An explicit order: n for levant and filtering (2 … 7, Eq. 18), m for rts-smoother and
/// kalman (2 … 5); savitzky-golay and central-difference have none (any policy is kept).
struct FixedOrder {
  int order = 5;
  bool operator==(const FixedOrder&) const = default;
};
/// The order chosen from the record (`--order auto`): for levant and filtering by the
/// record's noise and derivative bounds (ChooseHosmOrder, core/order_selection.h); rts-smoother
/// and kalman tune model order and bandwidth to each channel (core/kalman_tuning.h); auto
/// always chooses its own.
struct AutomaticOrder {
  bool operator==(const AutomaticOrder&) const = default;
};
/// Order best (`--order best`, levant and filtering): the HOSM order and filtering order,
/// or the tuned Kalman filter, that best match the record's smoothed derivatives
/// (ChooseHosmByReference, core/differentiate_recording.h; ~10× slower).
struct BestOrder {
  bool operator==(const BestOrder&) const = default;
};
/// How DifferentiatorOptions' order is chosen.
using OrderPolicy = std::variant<FixedOrder, AutomaticOrder, BestOrder>;
/// "5" | "auto" | "best" (the CLI's --order).
std::string ToString(const OrderPolicy& order);

struct DifferentiatorOptions {
  // The differentiator (`--differentiator`); auto is `hosmid differentiate`'s default.
  DifferentiatorKind kind = DifferentiatorKind::kLevant;
  // Its order and how it is chosen (`--order N | auto | best`). Mode offline: the order of
  // its HOSM candidate (fixed, or automatic); order best is not offline.
  OrderPolicy order = FixedOrder{};
  // Causal, forward–backward (HOSM only: HosmDirection), or offline (the differentiator
  // chosen by DifferentiateRecording among forward–backward HOSM, Savitzky–Golay and the
  // RTS smoother: ChooseOfflineDifferentiator).
  DifferentiationMode mode = DifferentiationMode::kCausal;
  // levant, filtering, auto's levant branch, and the HOSM candidates of order best and
  // mode offline.
  HosmOptions hosm;
  // n_f ≥ 1 of filtering; n + n_f ≤ 7 (also order best's candidates for filtering).
  int filtering_order = 2;
  // savitzky-golay; mode offline's Savitzky–Golay candidate takes its polynomial order.
  SavitzkyGolayOptions savitzky_golay;
  // rts-smoother and kalman at a fixed order: factor on the process noise density
  // q = B² τ of the record's own model (core/rts_smoother.h); positive. At the automatic
  // order they tune the process noise themselves (then it must stay 1).
  double process_noise_factor = 1.0;
  // Minimum time excluded from the start of the valid window, s (the convergence
  // transient is always excluded). On the docs/conventions.md §4 multisine,
  // equation-error regressions should skip the 2.5 s fade-in; that is the estimator's
  // choice, so the default is 0.
  double skip_s = 0.0;

  bool IsValid(std::string* why) const;
  /// Throws std::invalid_argument with the reason when !IsValid.
  void Validate() const;

  /// Field by field; two NaN (automatic) L are equal. Pipelines that differ in any field
  /// (user_gains included) never share a differentiated dataset.
  bool operator==(const DifferentiatorOptions&) const = default;
};

/// The setting `options` names when nothing is left to choose from a record. Validates
/// `options`; throws std::invalid_argument for a HOSM at the automatic order or order best
/// (ResolveAutomaticOrder / ChooseHosmByReference, core/differentiate_recording.h) and for
/// mode offline (ChooseOfflineDifferentiator). savitzky-golay and central-difference take
/// no order; rts-smoother and kalman at the automatic order are tuned.
DifferentiatorSetting SettingOf(const DifferentiatorOptions& options);

/// The request that runs `setting` as it is, SettingOf's inverse: its kind, its order
/// (automatic for a tuned rts-smoother or kalman, and for auto), its direction as the mode,
/// its settings; the other fields at their defaults.
DifferentiatorOptions OptionsFor(const DifferentiatorSetting& setting);

/// The fields and their JSON keys (also the Python keywords; the command-line flags are
/// "--" + key with '-' for '_', except --no-lipschitz-refinement).
void Fields(OptionsVisitor& v, HosmOptions& o);          // discretization … user_gains
void Fields(OptionsVisitor& v, SavitzkyGolayOptions& o);  // sg_window, sg_order
/// differentiator, order (integer, "auto" or "best"), mode, the HosmOptions fields,
/// filtering_order, the SavitzkyGolayOptions fields, process_noise_factor, skip (s).
void Fields(OptionsVisitor& v, DifferentiatorOptions& o);

/// Reads a JSON object of DifferentiatorOptions' fields (the keys of Fields(); lipschitz
/// null = automatic) over *options. Throws std::invalid_argument "differentiator options: …"
/// naming a key no field claims or a value of the wrong type. Returns the keys read. The
/// result is not validated.
std::vector<std::string> ReadDifferentiatorOptionsJson(std::string_view json_text,
                                                       DifferentiatorOptions* options);
/// The fields as a JSON object; ReadDifferentiatorOptionsJson reads it back to equal options.
std::string DifferentiatorOptionsToJson(const DifferentiatorOptions& options);

}  // namespace hosmid

#endif  // HOSMID_CORE_DIFFERENTIATOR_OPTIONS_H_
