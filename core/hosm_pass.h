#ifndef HOSMID_CORE_HOSM_PASS_H_
#define HOSMID_CORE_HOSM_PASS_H_

// One causal pass of a HOSM differentiator (core/levant_differentiator.h,
// core/filtering_differentiator.h) over a whole record, under a constant or time-varying
// L, and where it has converged. The building block of the runtime HOSM differentiator
// (core/hosm_differentiator.h), of its forward–backward mode (core/forward_backward.h)
// and of the automatic L (core/lipschitz_selection.h).

#include <cstddef>
#include <span>
#include <vector>

#include "core/differentiator_options.h"

namespace hosmid {

/// The estimates z0, z1, z2 at each sample of one pass and its output error e = z0 − f.
struct HosmPass {
  std::vector<double> value, first, second, error;
};

/// The L of a pass: a constant, or the time-varying L_k = scale · profile_k, rad/s^(n+1).
struct LipschitzSchedule {
  double scale = 1.0;               // the constant L, or the factor on the profile
  std::span<const double> profile;  // empty: constant L = scale
};

/// Runs one causal pass over f (step τ, s) from z = [f_0, 0, …, 0] and fills *out (resized
/// to f.size()): out->value[k] etc. are z(k), computed from f_0 … f_{k−1}.
/// `options` gives the discretization and the gains (its L is the schedule's).
using HosmPassFunction = void (*)(const HosmOptions& options, const LipschitzSchedule& schedule,
                                  std::span<const double> f, double tau, HosmPass* out);

/// The pass of the Levant differentiator of order n (filtering_order 0) or of the
/// filtering differentiator of orders n and n_f, instantiated for every valid
/// combination; nullptr for any other (settings that LevantOptions::IsValid and
/// FilteringOptions::IsValid reject).
HosmPassFunction HosmPassFor(int order, int filtering_order);

/// First sample after the convergence transient of a causal HOSM pass, from its output
/// error e_k = z0(k) − f_k: one past the last sample, before the final quarter of the
/// record, where |e_k| exceeds 4 × the largest |e| of that final quarter, plus a margin
/// of 10 % and n + 1 samples. Returns size() when the record is too short to tell
/// (fewer than 8 (n + 1) samples).
std::size_t ConvergenceIndex(std::span<const double> output_error, int order);

/// ConvergenceIndex of a pass. Under a time-varying L the output error after convergence
/// scales with L_k (Eq. 22: |z0 − f| ≤ μ0 L ρ^{n+1}), so it is judged relative to the
/// profile: e_k / profile_k.
std::size_t PassConvergenceIndex(const HosmPass& pass, const LipschitzSchedule& schedule,
                                 int order);

}  // namespace hosmid

#endif  // HOSMID_CORE_HOSM_PASS_H_
