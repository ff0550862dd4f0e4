#ifndef HOSMID_CORE_HOSM_DIFFERENTIATOR_H_
#define HOSMID_CORE_HOSM_DIFFERENTIATOR_H_

// The runtime HOSM differentiators of the factory table (levant, filtering): the templated
// passes of core/hosm_pass.h behind the Differentiator interface, with the automatic L of
// core/lipschitz_selection.h and the forward–backward mode of core/forward_backward.h.

#include <cstddef>
#include <span>
#include <string>
#include <string_view>

#include "core/differentiator.h"
#include "core/hosm_pass.h"

namespace hosmid {

class HosmDifferentiator final : public Differentiator {
 public:
  /// `options` must be valid (MakeDifferentiator validates them; HOSMID_CHECK: a pass is
  /// instantiated for every valid combination).
  explicit HosmDifferentiator(const LevantOptions& options);
  explicit HosmDifferentiator(const FilteringOptions& options);

  std::string_view name() const override { return filtering_order_ == 0 ? "levant" : "filtering"; }
  /// e.g. "levant order 5 taylor causal gains levant-yu2018 L auto x3 refined profile auto".
  std::string Describe() const override;
  /// max(8 (n + 1), 4 (n + 5)): ConvergenceIndex and the automatic L's bound estimate.
  std::size_t MinimumSamples() const override;

 private:
  DerivativeEstimates DoDifferentiate(std::span<const double> f, double tau) const override;

  int order_;            // n
  int filtering_order_;  // n_f; 0 for levant
  HosmDirection direction_;
  HosmOptions options_;
  HosmPassFunction pass_ = nullptr;
};

}  // namespace hosmid

#endif  // HOSMID_CORE_HOSM_DIFFERENTIATOR_H_
