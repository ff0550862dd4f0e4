#ifndef HOSMID_CORE_DIFFERENTIATE_RECORDING_H_
#define HOSMID_CORE_DIFFERENTIATE_RECORDING_H_

// Builds the shared DifferentiatedDataset (core/differentiated_dataset.h) from a
// recording: θ and ψ each differentiated by the chosen differentiator (docs/conventions.md §2 step 2).

#include "core/differentiated_dataset.h"
#include "core/differentiator.h"
#include "core/recording.h"

namespace hosmid {

/// x̂ = [ẑ0, ẑ1] of θ and of ψ, [θ̈, ψ̈] = ẑ2, the torques and the measured angles.
/// The valid window is the intersection of both channels' windows (after convergence,
/// and for forward–backward where a converged pass covers the sample), starting no
/// earlier than t_0 + options.skip_s; it may be empty for a record too short to
/// converge. `differentiator` holds Describe() and the L used per channel.
/// With lipschitz_profile = auto and step torques (HasTorqueSteps) the time-varying L is
/// not used: `differentiator` then ends with "(profile off: step torques)".
/// Throws std::invalid_argument on an invalid recording or invalid options.
DifferentiatedDataset DifferentiateRecording(const Recording& recording,
                                             const DifferentiatorOptions& options);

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

/// The differentiator `hosmid identify` uses unless told otherwise: complete records are
/// differentiated offline with the setting measured best for the equation-error stages
/// (docs/estimators.md): Levant order 4, Taylor, forward–backward, automatic L.
DifferentiatorOptions DefaultIdentifyDifferentiatorOptions();

}  // namespace hosmid

#endif  // HOSMID_CORE_DIFFERENTIATE_RECORDING_H_
