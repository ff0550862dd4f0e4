#ifndef HOSMID_CORE_EXCITATION_H_
#define HOSMID_CORE_EXCITATION_H_

// Control-torque excitations sampled on a time grid. Sample k is zero-order held over
// [t_k, t_{k+1}) (docs/conventions.md §1): the simulator, the output-error fit and the regressions all
// read torques this way.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/parameters.h"
#include "core/recording.h"

namespace hosmid {

/// Torque samples [τ1, τ2] (N·m) at the times t (s).
struct TorqueProfile {
  std::vector<double> t;
  std::vector<double> tau1;
  std::vector<double> tau2;
  std::size_t size() const { return t.size(); }
};

/// The torques applied under an unmeasured white torque disturbance (docs/output_error.md,
/// "The noise model"): `logged` with AddRelativeWhiteNoise(fraction) (core/noise.h) on each
/// channel, τ1 first, from a generator seeded with `seed` (`hosmid simulate --disturbance`
/// uses its --seed + 2). The record keeps `logged`.
TorqueProfile WithWhiteTorqueDisturbance(const TorqueProfile& logged, double fraction, std::uint64_t seed);

/// t_k = start_s + k / rate_hz, k = 0 … round(duration_s · rate_hz) (both ends included).
/// Throws std::invalid_argument on a non-positive duration or rate.
std::vector<double> UniformTimeGrid(double duration_s, double rate_hz, double start_s = 0.0);

/// docs/conventions.md §4 default: three sines per channel, faded in over 0.5 s with a raised cosine
/// (measured from the first sample time).
TorqueProfile MultisineExcitation(const std::vector<double>& t);

/// Rectangular torque pulses and a step on each channel, staggered in time (about
/// 5 mN·m, well inside the small-angle range for the paper's gyroscope).
TorqueProfile PulseExcitation(const std::vector<double>& t);

/// The large-deflection manoeuvre of the paper's Figs. 4–5: pitch to +20° and yaw to
/// −20° along smooth (quintic) paths within 1.5 s from the first sample, then held.
/// Torques are the inverse dynamics of the nonlinear model for `p` along that path, so
/// a gyroscope with these parameters follows it closely.
TorqueProfile LargeDeflectionExcitation(const std::vector<double>& t, const Parameters& p);

/// The torques and time grid of a recording.
TorqueProfile ExcitationFromRecording(const Recording& recording);

/// Names accepted by MakeExcitation: multisine, pulses, large-deflection.
std::vector<std::string> KnownExcitationNames();

/// By name; `p` is used by large-deflection. Throws std::invalid_argument on an unknown
/// name, listing the known ones.
TorqueProfile MakeExcitation(std::string_view name, const std::vector<double>& t,
                             const Parameters& p);

}  // namespace hosmid

#endif  // HOSMID_CORE_EXCITATION_H_
