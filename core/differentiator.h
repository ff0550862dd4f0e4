#ifndef HOSMID_CORE_DIFFERENTIATOR_H_
#define HOSMID_CORE_DIFFERENTIATOR_H_

// The runtime interface to every differentiator (docs/conventions.md §7: the templated hot loops of
// core/levant_differentiator.h and core/filtering_differentiator.h wrapped once), and
// the explicit factory table. Names: levant, filtering, savitzky-golay,
// central-difference.

#include <cstddef>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/differentiator_gains.h"
#include "core/levant_differentiator.h"

namespace hosmid {

enum class DifferentiationMode {
  kCausal,           // one pass forward in time (what runs on-line)
  kForwardBackward,  // offline: forward pass and a pass on the time-reversed record, blended
};
std::string_view ToString(DifferentiationMode mode);
/// "causal" | "forward-backward"; throws std::invalid_argument otherwise.
DifferentiationMode DifferentiationModeFromString(std::string_view name);

/// Whether the automatic L may vary along the record (AutomaticLipschitzProfile).
enum class LipschitzProfileUse {
  kAuto,  // L(t) when the local bound varies by more than a factor 10 along the record
          // and its refined forward/backward disagreement beats the constant L's
  kOn,    // always L(t) (automatic L only)
  kOff,   // always one constant L
};
std::string_view ToString(LipschitzProfileUse use);
/// "auto" | "on" | "off"; throws std::invalid_argument otherwise.
LipschitzProfileUse LipschitzProfileUseFromString(std::string_view name);

struct DifferentiatorOptions {
  // levant | filtering | savitzky-golay | central-difference (KnownDifferentiatorNames).
  std::string name = "levant";
  // HOSM order n: z0 … zn estimate f … f^(n); 2 … 7 (accelerations need n ≥ 2), Eq. 18.
  // Use n above the number of derivatives needed (docs/conventions.md §3).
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
  // constant L where the profile does not agree better.
  LipschitzProfileUse lipschitz_profile = LipschitzProfileUse::kAuto;
  // Causal, or forward–backward (non-causal, offline records).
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

/// Estimates at every sample of a uniformly sampled signal.
struct DerivativeEstimates {
  std::vector<double> value;   // ẑ0 ≈ f(t_k)
  std::vector<double> first;   // ẑ1 ≈ f'(t_k)
  std::vector<double> second;  // ẑ2 ≈ f''(t_k)
  // [valid_begin, valid_end): converged samples (for forward–backward: where at least
  // one converged pass covers the sample; for the baselines: full, centred windows).
  std::size_t valid_begin = 0;
  std::size_t valid_end = 0;
  // The L used, rad/s^(n+1) (NaN for the baselines); its largest value when it varies.
  double lipschitz = std::numeric_limits<double>::quiet_NaN();
  // The time-varying L_k used at each sample, rad/s^(n+1); empty for a constant L.
  std::vector<double> lipschitz_profile;
  // Savitzky–Golay half-width used, samples (0 otherwise).
  int half_width = 0;
  std::size_t size() const { return value.size(); }
};

class Differentiator {
 public:
  virtual ~Differentiator() = default;
  Differentiator() = default;
  Differentiator(const Differentiator&) = delete;
  Differentiator& operator=(const Differentiator&) = delete;

  /// Differentiates samples f_k = f(t_0 + kτ), τ = sample_time_s. Throws
  /// std::invalid_argument on a non-positive τ, non-finite samples, or too few samples
  /// (MinimumSamples).
  DerivativeEstimates Differentiate(std::span<const double> samples, double sample_time_s) const;

  /// The registered name (levant, filtering, savitzky-golay, central-difference).
  virtual std::string_view name() const = 0;
  /// One line with the settings, e.g. "levant order 5 taylor causal L auto×3".
  virtual std::string Describe() const = 0;
  /// Fewest samples Differentiate accepts.
  virtual std::size_t MinimumSamples() const = 0;

 private:
  virtual DerivativeEstimates DoDifferentiate(std::span<const double> samples,
                                              double sample_time_s) const = 0;
};

/// The explicit factory table. Validates the options; an unknown name throws
/// std::invalid_argument listing the known ones.
std::unique_ptr<Differentiator> MakeDifferentiator(const DifferentiatorOptions& options);

/// levant, filtering, savitzky-golay, central-difference.
std::vector<std::string> KnownDifferentiatorNames();

/// The automatic L of DifferentiatorOptions: safety_factor × EstimateDerivativeBound of
/// order n+1, rad/s^(n+1); never below a floor of 1e-12 × (peak |f| / τ^(n+1)) so that
/// a constant record still gets a positive L.
double AutomaticLipschitz(std::span<const double> samples, double sample_time_s, int order,
                          double safety_factor);

/// The time-varying automatic L(t) of DifferentiatorOptions::lipschitz_profile, one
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
///  4. × safety_factor, and never below AutomaticLipschitz's floor (1e-12 × peak|f| /
///     τ^(n+1)) nor 1e-6 × the profile's own maximum.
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

/// First sample after the convergence transient of a causal HOSM pass, from its output
/// error e_k = z0(k) − f_k: one past the last sample, before the final quarter of the
/// record, where |e_k| exceeds 4 × the largest |e| of that final quarter, plus a margin
/// of 10 % and n + 1 samples. Returns size() when the record is too short to tell
/// (fewer than 8 (n + 1) samples).
std::size_t ConvergenceIndex(std::span<const double> output_error, int order);

}  // namespace hosmid

#endif  // HOSMID_CORE_DIFFERENTIATOR_H_
