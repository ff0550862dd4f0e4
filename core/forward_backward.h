#ifndef HOSMID_CORE_FORWARD_BACKWARD_H_
#define HOSMID_CORE_FORWARD_BACKWARD_H_

// The non-causal forward–backward mode of the HOSM differentiators
// (DifferentiationMode::kForwardBackward, docs/differentiators.md "Modes and baselines"):
// the blend of a forward pass and a pass on the time-reversed record.

#include <cstddef>

#include "core/differentiator.h"
#include "core/hosm_pass.h"

namespace hosmid {

/// Blends `forward` (a causal pass over f_0 … f_{N−1}) and `backward` (a causal pass over
/// the time-reversed record g_k = f_{N−1−k}, so that g^(i) = (−1)^i f^(i) at the mirrored
/// time: odd derivatives change sign), converged from forward_converged and
/// backward_converged (PassConvergenceIndex, each in its own pass's time) on:
///  - each pass enters with a raised-cosine ramp of 2 % of the record (at least n + 1
///    samples) from 1.5 × its convergence index, where the other pass covers the sample
///    (its last transient error is still above the other pass's steady state just after
///    the detected index); where both cover a sample they are averaged by the ramps'
///    weights (which also cancels Euler's ±iτ/2 shifts to first order);
///  - where only one pass has converged, that pass alone, from its convergence index on.
/// The result's valid window is the longest run of samples that a converged pass
/// covers; `order` is the HOSM order n. lipschitz, lipschitz_profile and half_width are
/// left at their defaults. Both passes must have the same size (HOSMID_CHECK).
DerivativeEstimates BlendForwardBackward(const HosmPass& forward, std::size_t forward_converged,
                                         const HosmPass& backward, std::size_t backward_converged,
                                         int order);

}  // namespace hosmid

#endif  // HOSMID_CORE_FORWARD_BACKWARD_H_
