#include "core/central_difference_differentiator.h"

namespace hosmid {

DerivativeEstimates CentralDifferenceDifferentiator::DoDifferentiate(std::span<const double> f,
                                                                     double tau) const {
  const std::size_t n = f.size();
  DerivativeEstimates out;
  out.value.assign(f.begin(), f.end());
  out.first.resize(n);
  out.second.resize(n);
  for (std::size_t k = 1; k + 1 < n; ++k) {
    out.first[k] = (f[k + 1] - f[k - 1]) / (2.0 * tau);
    out.second[k] = (f[k + 1] - 2.0 * f[k] + f[k - 1]) / (tau * tau);
  }
  // One-sided second-order stencils: f'_0 ≈ (−3f_0 + 4f_1 − f_2) / 2τ,
  // f''_0 ≈ (2f_0 − 5f_1 + 4f_2 − f_3) / τ² (mirrored at the last sample).
  out.first[0] = (-3.0 * f[0] + 4.0 * f[1] - f[2]) / (2.0 * tau);
  out.first[n - 1] = (3.0 * f[n - 1] - 4.0 * f[n - 2] + f[n - 3]) / (2.0 * tau);
  out.second[0] = (2.0 * f[0] - 5.0 * f[1] + 4.0 * f[2] - f[3]) / (tau * tau);
  out.second[n - 1] = (2.0 * f[n - 1] - 5.0 * f[n - 2] + 4.0 * f[n - 3] - f[n - 4]) / (tau * tau);
  out.valid_begin = 1;
  out.valid_end = n - 1;
  return out;
}

}  // namespace hosmid
