#ifndef HOSMID_CORE_SAVITZKY_GOLAY_DIFFERENTIATOR_H_
#define HOSMID_CORE_SAVITZKY_GOLAY_DIFFERENTIATOR_H_

// The Savitzky–Golay baseline of the factory table (docs/conventions.md §3): the
// smoothing differentiation of core/savitzky_golay.h behind the Differentiator interface.

#include <cstddef>
#include <span>
#include <string>
#include <string_view>

#include "core/differentiator.h"

namespace hosmid {

/// Local least-squares polynomials of degree options.polynomial_order over a window of
/// options.window samples, or the automatic half-width
/// (AutomaticSavitzkyGolayHalfWidth) when it is 0. The first and last M samples use the
/// end window off-centre; valid window [M, N − M) (full, centred windows).
class SavitzkyGolayDifferentiator final : public Differentiator {
 public:
  explicit SavitzkyGolayDifferentiator(const SavitzkyGolayOptions& options)
      : window_(options.window), polynomial_order_(options.polynomial_order) {}
  std::string_view name() const override { return "savitzky-golay"; }
  std::string Describe() const override;
  /// The window, or for the automatic window what its bound estimate needs.
  std::size_t MinimumSamples() const override;

 private:
  DerivativeEstimates DoDifferentiate(std::span<const double> f, double tau) const override;

  int window_;            // samples, odd; 0 = automatic
  int polynomial_order_;  // degree p ≥ 2
};

}  // namespace hosmid

#endif  // HOSMID_CORE_SAVITZKY_GOLAY_DIFFERENTIATOR_H_
