#include "core/savitzky_golay_differentiator.h"

#include <utility>

#include <fmt/format.h>

#include "core/savitzky_golay.h"

namespace hosmid {

std::string SavitzkyGolayDifferentiator::Describe() const {
  return window_ == 0 ? fmt::format("savitzky-golay order {} window auto", polynomial_order_)
                      : fmt::format("savitzky-golay order {} window {}", polynomial_order_,
                                    window_);
}

std::size_t SavitzkyGolayDifferentiator::MinimumSamples() const {
  if (window_ > 0) return static_cast<std::size_t>(window_);
  // The automatic window bounds a derivative of order q ≤ p + 2 (its bias term), and
  // EstimateDerivativeBound of order q needs 4 (q + 4) samples; one more than that.
  constexpr int kBiasExtraOrders = 2;       // q ≤ p + 2
  constexpr int kBoundSamplesPerOrder = 4;  // 4 (q + 4)
  constexpr int kBoundExtraOrders = 4;
  return static_cast<std::size_t>(
      kBoundSamplesPerOrder * (polynomial_order_ + kBiasExtraOrders + kBoundExtraOrders) + 1);
}

DerivativeEstimates SavitzkyGolayDifferentiator::DoDifferentiate(std::span<const double> f,
                                                                 double tau) const {
  const int half = window_ > 0 ? (window_ - 1) / 2
                               : AutomaticSavitzkyGolayHalfWidth(f, tau, polynomial_order_);
  SavitzkyGolayResult r = SavitzkyGolayDifferentiate(f, tau, half, polynomial_order_);
  DerivativeEstimates out;
  out.value = std::move(r.value);
  out.first = std::move(r.first);
  out.second = std::move(r.second);
  out.half_width = half;
  out.valid_begin = static_cast<std::size_t>(half);
  out.valid_end = f.size() - static_cast<std::size_t>(half);
  return out;
}

}  // namespace hosmid
