#ifndef HOSMID_CORE_DIFFERENTIATE_RECORDING_H_
#define HOSMID_CORE_DIFFERENTIATE_RECORDING_H_

// Builds the shared DifferentiatedDataset (core/differentiated_dataset.h) from a
// recording: θ and ψ each differentiated by the chosen differentiator (SPEC §2 step 2).

#include "core/differentiated_dataset.h"
#include "core/differentiator.h"
#include "core/recording.h"

namespace hosmid {

/// x̂ = [ẑ0, ẑ1] of θ and of ψ, [θ̈, ψ̈] = ẑ2, the torques and the measured angles.
/// The valid window is the intersection of both channels' windows (after convergence,
/// and for forward–backward where a converged pass covers the sample), starting no
/// earlier than t_0 + options.skip_s; it may be empty for a record too short to
/// converge. `differentiator` holds Describe() and the L used per channel.
/// Throws std::invalid_argument on an invalid recording or invalid options.
DifferentiatedDataset DifferentiateRecording(const Recording& recording,
                                             const DifferentiatorOptions& options);

}  // namespace hosmid

#endif  // HOSMID_CORE_DIFFERENTIATE_RECORDING_H_
