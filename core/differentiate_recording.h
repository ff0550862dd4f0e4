#ifndef HOSMID_CORE_DIFFERENTIATE_RECORDING_H_
#define HOSMID_CORE_DIFFERENTIATE_RECORDING_H_

// Builds the shared DifferentiatedDataset (core/differentiated_dataset.h) from a
// recording: θ and ψ each differentiated by the chosen differentiator (docs/conventions.md §2 step 2).

#include <string>
#include <vector>

#include "core/differentiated_dataset.h"
#include "core/differentiator.h"
#include "core/order_selection.h"
#include "core/recording.h"

namespace hosmid {

struct OfflineChoice;    // below
struct ReferenceChoice;  // below

/// x̂ = [ẑ0, ẑ1] of θ and of ψ, [θ̈, ψ̈] = ẑ2, the torques and the measured angles.
/// The valid window is the intersection of both channels' windows (after convergence,
/// and for forward–backward where a converged pass covers the sample), starting no
/// earlier than t_0 + options.skip_s; it may be empty for a record too short to
/// converge. `differentiator` holds Describe() and the L used per channel.
/// With lipschitz_profile = auto and step torques (HasTorqueSteps) the time-varying L is
/// not used: `differentiator` then ends with "(profile off: step torques)".
/// Throws std::invalid_argument on an invalid recording or invalid options.
/// With options.order = AutomaticOrder (a HOSM differentiator) the order is chosen first
/// (ResolveAutomaticOrder); `differentiator` then ends with OrderChoice::Describe() in
/// parentheses, and *order_choice (when given) receives the choice. With options.mode =
/// offline the differentiator is ChooseOfflineDifferentiator's (its Describe() appended;
/// *offline_choice receives it when given). With options.order = BestOrder the setting is
/// ChooseHosmByReference's (its Describe() appended; *reference_choice receives it).
DifferentiatedDataset DifferentiateRecording(const Recording& recording,
                                             const DifferentiatorOptions& options,
                                             OrderChoice* order_choice = nullptr,
                                             OfflineChoice* offline_choice = nullptr,
                                             ReferenceChoice* reference_choice = nullptr);

/// What order best chose (ChooseHosmByReference).
struct ReferenceChoice {
  DifferentiatorSetting chosen;          // levant, filtering (explicit orders) or kalman
  std::vector<std::string> candidates;   // "levant 3", "filtering 3+1", "kalman tuned", …
  std::vector<DifferentiatorSetting> candidate_options;  // the same, as settings
  std::vector<double> scores;            // geometric-mean relative distance to the reference
  std::size_t chosen_index = 0;
  /// "best: filtering 3+1 chosen by the distance to the RTS-smoothed derivatives (…)".
  std::string Describe() const;
};

/// Order best: the causal setting of the record closest to its own RTS-smoothed
/// derivatives. Candidates: for levant, Levant orders 2 … 5, the filtering differentiators
/// 2+1, 3+1, 4+1, 2+2, 3+2 and (mode causal) the kalman filter tuned per channel
/// (TuneKalmanFilter, core/kalman_tuning.h); for filtering, orders 2 … 5 at
/// options.filtering_order (those the gain set supports). Each differentiates θ and ψ of
/// the whole record with the rest of `options` (mode, automatic L, …); the reference is
/// each channel's tuned RTS smoother (TuneRtsSmoother); the score of a candidate is the
/// geometric mean over θ, ψ and i = 1, 2 of RMS(z_i − r_i) / RMS(r_i) over the record
/// without its first and last 10 % (the smoother's own ends); the smallest wins, ties to
/// the first, among the candidates converged (valid window, both channels) over all of
/// those samples — the others ("(converged late)") only when none is. A record whose noise
/// is below the sampling floor of the automatic order (OrderChoice::AtSamplingFloor) keeps
/// that order (`options`' differentiator at ChooseHosmOrder's order, the only candidate;
/// levant where filtering at that order exceeds the gain set):
/// the smoother is then less accurate than the candidates it would rank. Without the
/// truth: the reference's own error is common to all candidates and, being non-causal,
/// little correlated with theirs, so the ranking is the candidates' (docs/differentiators.md,
/// "Order best"). *theta, *psi (when given) receive the winner's estimates. Throws
/// std::invalid_argument as DifferentiateRecording does.
ReferenceChoice ChooseHosmByReference(const Recording& recording,
                                      const DifferentiatorOptions& options,
                                      DerivativeEstimates* theta = nullptr,
                                      DerivativeEstimates* psi = nullptr);

/// What mode offline chose (ChooseOfflineDifferentiator).
struct OfflineChoice {
  DifferentiatorSetting chosen;            // forward–backward HOSM, savitzky-golay or rts-smoother
  std::vector<std::string> candidates;     // Describe() of each candidate, in order
  std::vector<double> residuals;           // its held-out prediction residual, rad (RMS)
  std::size_t chosen_index = 0;
  OrderChoice order_choice;  // the HOSM candidate's automatic order (when it was automatic)
  /// "offline: savitzky-golay chosen (held-out residual levant …: 1.1e-06, …)".
  std::string Describe() const;
};

/// Mode offline: the candidates are `options` as forward–backward HOSM (levant unless
/// filtering is asked; options.order: automatic, or a fixed order), savitzky-golay with the
/// automatic window (polynomial order options.savitzky_golay.polynomial_order) and the
/// rts-smoother at the automatic order (tuned by the held-out residual: TuneRtsSmoother,
/// core/kalman_tuning.h). Each
/// runs on the even samples of θ and ψ (step 2τ); the odd samples are predicted from both
/// neighbours by the Taylor step f_{2j+1} ≈ ½(z0 + τ z1 + τ²/2 z2)(2j) + ½(z0 − τ z1 +
/// τ²/2 z2)(2j+2), and the candidate with the smallest held-out residual (product of the
/// two channels' RMS residuals, over the middle 80 % of the record) wins, ties to the
/// first. Without the truth: the residual is σ² + the prediction's own error, so the
/// smoother that fits the angles best between samples wins.
OfflineChoice ChooseOfflineDifferentiator(const Recording& recording,
                                          const DifferentiatorOptions& options);

/// `options` with an automatic HOSM order (AutomaticOrder) replaced by ChooseHosmOrder's
/// FixedOrder on θ and ψ of the recording (and *choice set, when given); other options
/// unchanged (*choice then left as is). The explicit order always wins.
DifferentiatorOptions ResolveAutomaticOrder(const Recording& recording,
                                            const DifferentiatorOptions& options,
                                            OrderChoice* choice = nullptr);

/// Largest held-torque increment |τ_{k+1} − τ_k| over the RMS increment, above which a
/// torque counts as stepped: smooth excitations give 2–3 at any sample rate (multisine
/// 2.2, large-deflection 2.6), pulses 66–72, a single switch-on √N.
inline constexpr double kTorqueStepRatio = 20.0;

/// Whether either torque of the recording steps (max |Δτ| > kTorqueStepRatio × RMS |Δτ|).
/// At a step θ̈ jumps, so f^(n+1) of the angles is impulsive — outside the bounded-
/// f^(n+1) assumption of the HOSM differentiators — and the automatic time-varying L,
/// which lets L fall between the steps, was measured far worse there than one constant
/// L (rates 3.6 against 0.11 relative on the pulses record, docs/differentiators.md).
bool HasTorqueSteps(const Recording& recording);

}  // namespace hosmid

#endif  // HOSMID_CORE_DIFFERENTIATE_RECORDING_H_
