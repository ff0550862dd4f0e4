#include "core/rts_smoother_differentiator.h"

#include <algorithm>
#include <utility>

#include <fmt/format.h>

#include "core/kalman_tuning.h"
#include "core/rts_smoother.h"

namespace hosmid {

std::string RtsSmootherDifferentiator::Describe() const {
  if (tuned_ && causal_) {
    return "kalman tuned (model order 3 or 4 and bandwidth closest to the record's "
           "RTS-smoothed derivatives)";
  }
  if (tuned_) {
    return "rts-smoother tuned (model order 3 or 4 and bandwidth by the held-out residual)";
  }
  const char* model = model_order_ == 3 ? " (constant jerk)"
                      : model_order_ == 4 ? " (constant snap)"
                                          : "";
  return fmt::format("{} model order {}{}{}", name(), model_order_, model,
                     process_noise_factor_ == 1.0
                         ? std::string()
                         : fmt::format(" process noise x{:g}", process_noise_factor_));
}

std::size_t RtsSmootherDifferentiator::MinimumSamples() const {
  return tuned_ ? KalmanTuningMinimumSamples() : RtsSmootherMinimumSamples(model_order_);
}

DerivativeEstimates RtsSmootherDifferentiator::DoDifferentiate(std::span<const double> f,
                                                               double tau) const {
  DerivativeEstimates out;
  if (tuned_) {
    RtsSmootherResult r;
    if (causal_) {
      const KalmanTuning tuning = TuneKalmanFilter(f, tau, &r);
      out.valid_begin = std::min(
          KalmanFilterCausalBegin(std::max(tuning.first.model_order, tuning.second.model_order)),
          f.size());
      out.setting = tuning.Describe();
    } else {
      out.setting = TuneRtsSmoother(f, tau, &r).Describe();
    }
    out.value = std::move(r.value);
    out.first = std::move(r.first);
    out.second = std::move(r.second);
    out.valid_end = f.size();
    return out;
  }
  RtsSmootherResult r =
      causal_ ? KalmanFilterEstimate(f, tau, model_order_, process_noise_factor_)
              : RtsSmooth(f, tau, model_order_, process_noise_factor_);
  out.value = std::move(r.value);
  out.first = std::move(r.first);
  out.second = std::move(r.second);
  out.valid_begin = causal_ ? std::min(KalmanFilterCausalBegin(model_order_), f.size()) : 0;
  out.valid_end = f.size();
  return out;
}

}  // namespace hosmid
