#ifndef HOSMID_CORE_DIFFERENTIATOR_H_
#define HOSMID_CORE_DIFFERENTIATOR_H_

// The runtime interface to every differentiator (docs/conventions.md §7: the templated hot loops of
// core/levant_differentiator.h and core/filtering_differentiator.h wrapped once), and
// the explicit factory table. Names: levant, filtering, savitzky-golay,
// central-difference, rts-smoother, kalman, auto (DifferentiatorKind). Their settings, one
// typed struct per kind: core/differentiator_options.h. The strategies:
// core/hosm_differentiator.h (levant, filtering; the automatic L in
// core/lipschitz_selection.h, the forward–backward mode in core/forward_backward.h),
// core/savitzky_golay_differentiator.h, core/central_difference_differentiator.h.

#include <cstddef>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/differentiator_options.h"
// AutomaticLipschitz, AutomaticLipschitzProfile, LimitLipschitzFall and ConvergenceIndex,
// long declared here, for their users.
#include "core/lipschitz_selection.h"

namespace hosmid {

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
  // What a differentiator that tunes itself to the channel chose for it ("kalman model
  // order 4 bandwidth 0.031 rad/sample …" for kalman at the automatic order and auto;
  // "levant order 5 …" for auto at the sampling floor); empty for the others.
  std::string setting;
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

  /// The registered name (ToString(DifferentiatorKind)).
  virtual std::string_view name() const = 0;
  /// One line with the settings, e.g. "levant order 5 taylor causal L auto×3".
  virtual std::string Describe() const = 0;
  /// Fewest samples Differentiate accepts.
  virtual std::size_t MinimumSamples() const = 0;

 private:
  virtual DerivativeEstimates DoDifferentiate(std::span<const double> samples,
                                              double sample_time_s) const = 0;
};

/// The explicit factory table: the differentiator of the alternative `setting` holds.
/// Validates it (its IsValid), else throws std::invalid_argument with the reason.
std::unique_ptr<Differentiator> MakeDifferentiator(const DifferentiatorSetting& setting);

/// MakeDifferentiator(SettingOf(options)): throws std::invalid_argument for invalid
/// options and for what only a record can resolve (the automatic or best HOSM order,
/// mode offline).
std::unique_ptr<Differentiator> MakeDifferentiator(const DifferentiatorOptions& options);

/// levant, filtering, savitzky-golay, central-difference, rts-smoother, kalman, auto (the
/// names of DifferentiatorKind).
std::vector<std::string> KnownDifferentiatorNames();

}  // namespace hosmid

#endif  // HOSMID_CORE_DIFFERENTIATOR_H_
