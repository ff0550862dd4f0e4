#ifndef HOSMID_CORE_RTS_SMOOTHER_DIFFERENTIATOR_H_
#define HOSMID_CORE_RTS_SMOOTHER_DIFFERENTIATOR_H_

// The Rauch–Tung–Striebel smoother of core/rts_smoother.h behind the Differentiator
// interface: registered name "rts-smoother", offline (non-causal) by construction; and its
// forward Kalman filter alone, registered as "kalman" (causal).

#include <cstddef>
#include <span>
#include <string>
#include <string_view>

#include "core/differentiator.h"

namespace hosmid {

/// RtsSmooth (RtsSmootherOptions, "rts-smoother") or KalmanFilterEstimate (KalmanOptions, "kalman")
/// with model order options.model_order and the record's own noise and process noise. Without a
/// model order both tune their model order and bandwidth to each channel (TuneRtsSmoother,
/// TuneKalmanFilter, core/kalman_tuning.h; DerivativeEstimates::setting says what they chose).
/// Valid window: the whole record for the smoother (its estimate at every sample uses all of it);
/// from KalmanFilterCausalBegin for the filter (the start fit uses the first 4m + 1 samples).
class RtsSmootherDifferentiator final : public Differentiator {
 public:
  explicit RtsSmootherDifferentiator(const RtsSmootherOptions& options)
      : model_order_(options.model_order.value_or(kDefaultRtsModelOrder)),
        causal_(false),
        tuned_(!options.model_order),
        process_noise_factor_(options.process_noise_factor) {}
  explicit RtsSmootherDifferentiator(const KalmanOptions& options)
      : model_order_(options.model_order.value_or(kDefaultRtsModelOrder)),
        causal_(true),
        tuned_(!options.model_order),
        process_noise_factor_(options.process_noise_factor) {}
  std::string_view name() const override { return causal_ ? "kalman" : "rts-smoother"; }
  std::string Describe() const override;
  std::size_t MinimumSamples() const override;

 private:
  DerivativeEstimates DoDifferentiate(std::span<const double> f, double tau) const override;

  int model_order_;  // m: the state is [f … f^(m)], f^(m+1) white
  bool causal_;      // the forward filter alone ("kalman")
  bool tuned_;       // no model order: TuneKalmanFilter / TuneRtsSmoother per channel
  double process_noise_factor_;  // on q = B² τ
};

}  // namespace hosmid

#endif  // HOSMID_CORE_RTS_SMOOTHER_DIFFERENTIATOR_H_
