#ifndef HOSMID_CORE_RTS_SMOOTHER_DIFFERENTIATOR_H_
#define HOSMID_CORE_RTS_SMOOTHER_DIFFERENTIATOR_H_

// The Rauch–Tung–Striebel smoother of core/rts_smoother.h behind the Differentiator
// interface: registered name "rts-smoother", offline (non-causal) by construction.

#include <cstddef>
#include <span>
#include <string>
#include <string_view>

#include "core/differentiator.h"

namespace hosmid {

/// RtsSmooth with model order options.order (kAutomaticOrder = kDefaultRtsModelOrder,
/// constant jerk) and the record's own noise and process noise. Valid window: the whole
/// record (the smoother's estimate at every sample uses all of it).
class RtsSmootherDifferentiator final : public Differentiator {
 public:
  explicit RtsSmootherDifferentiator(const DifferentiatorOptions& options)
      : model_order_(options.order == kAutomaticOrder ? kDefaultRtsModelOrder : options.order) {}
  std::string_view name() const override { return "rts-smoother"; }
  std::string Describe() const override;
  std::size_t MinimumSamples() const override;

 private:
  DerivativeEstimates DoDifferentiate(std::span<const double> f, double tau) const override;

  int model_order_;  // m: the state is [f … f^(m)], f^(m+1) white
};

}  // namespace hosmid

#endif  // HOSMID_CORE_RTS_SMOOTHER_DIFFERENTIATOR_H_
