#include "core/auto_differentiator.h"

#include <algorithm>
#include <memory>
#include <vector>

#include <fmt/format.h>

#include "core/kalman_tuning.h"
#include "core/order_selection.h"

namespace hosmid {

std::string AutoDifferentiator::Describe() const {
  return "auto (per channel: the tuned kalman filter under noise, levant at the automatic "
         "order at the sampling floor)";
}

std::size_t AutoDifferentiator::MinimumSamples() const {
  // ChooseHosmOrder needs 4 (kHighestAutomaticOrder + 5) samples per channel.
  return std::max(KalmanTuningMinimumSamples(),
                  static_cast<std::size_t>(4 * (kHighestAutomaticOrder + 5)));
}

DerivativeEstimates AutoDifferentiator::DoDifferentiate(std::span<const double> f,
                                                        double tau) const {
  const OrderChoice choice = ChooseHosmOrder(std::vector<std::span<const double>>{f}, tau);
  const DifferentiatorSetting branch =
      choice.AtSamplingFloor()
          ? DifferentiatorSetting(
                LevantOptions{choice.order, HosmDirection::kCausal, options_.levant})
          : DifferentiatorSetting(KalmanOptions{});  // tuned to the channel
  const std::unique_ptr<Differentiator> d = MakeDifferentiator(branch);
  DerivativeEstimates e = d->Differentiate(f, tau);
  if (choice.AtSamplingFloor()) {
    e.setting = fmt::format("{} (noise {:.2g} rad, below order {}'s sampling floor)",
                            d->Describe(), choice.noise_sigma.front(), choice.order);
  }
  return e;
}

}  // namespace hosmid
