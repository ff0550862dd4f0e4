#include "core/rts_smoother_differentiator.h"

#include <algorithm>
#include <utility>

#include <fmt/format.h>

#include "core/rts_smoother.h"

namespace hosmid {

std::string RtsSmootherDifferentiator::Describe() const {
  const char* model = model_order_ == 3 ? " (constant jerk)"
                      : model_order_ == 4 ? " (constant snap)"
                                          : "";
  return fmt::format("{} model order {}{}{}", name(), model_order_, model,
                     process_noise_factor_ == 1.0
                         ? std::string()
                         : fmt::format(" process noise x{:g}", process_noise_factor_));
}

std::size_t RtsSmootherDifferentiator::MinimumSamples() const {
  return RtsSmootherMinimumSamples(model_order_);
}

DerivativeEstimates RtsSmootherDifferentiator::DoDifferentiate(std::span<const double> f,
                                                               double tau) const {
  RtsSmootherResult r =
      causal_ ? KalmanFilterEstimate(f, tau, model_order_, process_noise_factor_)
              : RtsSmooth(f, tau, model_order_, process_noise_factor_);
  DerivativeEstimates out;
  out.value = std::move(r.value);
  out.first = std::move(r.first);
  out.second = std::move(r.second);
  out.valid_begin = causal_ ? std::min(KalmanFilterCausalBegin(model_order_), f.size()) : 0;
  out.valid_end = f.size();
  return out;
}

}  // namespace hosmid
