#ifndef HOSMID_CORE_CENTRAL_DIFFERENCE_DIFFERENTIATOR_H_
#define HOSMID_CORE_CENTRAL_DIFFERENCE_DIFFERENTIATOR_H_

// The central-difference baseline of the factory table (docs/conventions.md §3).

#include <cstddef>
#include <span>
#include <string>
#include <string_view>

#include "core/differentiator.h"

namespace hosmid {

/// f'_k ≈ (f_{k+1} − f_{k−1}) / 2τ, f''_k ≈ (f_{k+1} − 2f_k + f_{k−1}) / τ²; the end
/// samples use the one-sided second-order stencils. Valid window [1, N − 1).
class CentralDifferenceDifferentiator final : public Differentiator {
 public:
  std::string_view name() const override { return "central-difference"; }
  std::string Describe() const override { return "central-difference 3-point"; }
  /// The one-sided second-derivative stencil at the ends spans 4 samples.
  std::size_t MinimumSamples() const override { return 4; }

 private:
  DerivativeEstimates DoDifferentiate(std::span<const double> f, double tau) const override;
};

}  // namespace hosmid

#endif  // HOSMID_CORE_CENTRAL_DIFFERENCE_DIFFERENTIATOR_H_
