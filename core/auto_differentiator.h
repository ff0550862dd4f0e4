#ifndef HOSMID_CORE_AUTO_DIFFERENTIATOR_H_
#define HOSMID_CORE_AUTO_DIFFERENTIATOR_H_

// The differentiator that follows the noise, registered as "auto" and the default of
// `hosmid differentiate` (docs/differentiators.md, "The default: auto"): per channel, the
// Levant differentiator at its automatic order where the noise is below that order's
// sampling floor (a noiseless record: the HOSM is exact to the floor there), and the
// causal Kalman filter tuned to the channel (core/kalman_tuning.h) otherwise — under
// noise it was measured 10–35 % more accurate than every HOSM setting.

#include <cstddef>
#include <span>
#include <string>
#include <string_view>

#include "core/differentiator.h"

namespace hosmid {

/// Causal. Per channel f: ChooseHosmOrder({f}) (core/order_selection.h); at the sampling
/// floor (OrderChoice::AtSamplingFloor) levant at that order, causal, with options.levant
/// (automatic or given L, discretization, gains), otherwise kalman tuned to the channel
/// (TuneKalmanFilter). DerivativeEstimates::setting names the branch and its setting.
class AutoDifferentiator final : public Differentiator {
 public:
  explicit AutoDifferentiator(const AutoOptions& options) : options_(options) {}
  std::string_view name() const override { return "auto"; }
  std::string Describe() const override;
  std::size_t MinimumSamples() const override;

 private:
  DerivativeEstimates DoDifferentiate(std::span<const double> f, double tau) const override;

  AutoOptions options_;
};

}  // namespace hosmid

#endif  // HOSMID_CORE_AUTO_DIFFERENTIATOR_H_
