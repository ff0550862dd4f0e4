#ifndef HOSMID_CORE_SAVITZKY_GOLAY_H_
#define HOSMID_CORE_SAVITZKY_GOLAY_H_

// Savitzky–Golay smoothing differentiation (local least-squares polynomials), used as a
// baseline differentiator and, with a noise estimate, to bound f^(n+1) for the automatic
// Lipschitz constant of the HOSM differentiators.

#include <cstddef>
#include <limits>
#include <span>
#include <vector>

namespace hosmid {

/// Weights c_j, j = −M … M (stored at j + M), with Σ_j c_j f(t_k + jτ) = p^(d)(t_k + x0 τ),
/// p the least-squares polynomial of degree `polynomial_order` through the 2M+1 samples
/// around t_k, x0 = evaluation_offset (−M … M). Divide by τ^d for the time derivative.
/// Throws std::invalid_argument unless 0 ≤ d ≤ polynomial_order < 2M+1, |x0| ≤ M.
std::vector<double> SavitzkyGolayCoefficients(int half_width, int polynomial_order,
                                              int derivative, int evaluation_offset = 0);

/// Robust estimate of the 1σ white-noise level of a sampled signal from its 6th
/// differences: σ̂ = 1.4826 · median|Δ⁶f| / √924 (Var Δ⁶ε = C(12,6) σ² for white ε).
/// The signal contributes τ⁶ f^(6), negligible when it is well sampled.
double EstimateNoiseSigma(std::span<const double> samples);

/// An estimate of sup |f^(m)| from a sampled signal.
struct DerivativeBound {
  double bound = 0.0;        // estimated sup |f^(m)|, (unit of f)/s^m
  int half_width = 0;        // M of the Savitzky–Golay window that was used, samples
  double noise_sigma = 0.0;  // EstimateNoiseSigma of the samples
  bool resolved = false;     // false: even the widest window left the noise dominant
};

/// sup |f^(m)| from Savitzky–Golay derivatives of polynomial order m + 2: the 99th
/// percentile of the estimated |f^(m)| over the interior (isolated kinks covering < 1 % of
/// the record are ignored: the differentiator re-converges after them), with the smallest
/// window (growing by 25 %) for which the noise in the estimate, σ̂ ‖c‖₂ / τ^m, is below
/// 1/16 of that percentile. Requires ≥ 4(m + 4) samples
/// (throws std::invalid_argument otherwise).
DerivativeBound EstimateDerivativeBound(std::span<const double> samples, double sample_time_s,
                                        int derivative);

/// How EstimateDerivativeBound samples its estimate (the overload below).
struct DerivativeBoundSampling {
  // At most about this many evaluation points per window (stride max(M/4, N/this));
  // 0 = every max(1, M/4)-th sample, the plain EstimateDerivativeBound. The percentile
  // then comes from fewer points for windows narrower than 4N/max_positions; wider
  // windows are evaluated exactly as without it.
  std::size_t max_positions = 0;
  // EstimateNoiseSigma(samples) when the caller has it already (NaN = computed here).
  double noise_sigma = std::numeric_limits<double>::quiet_NaN();
};

/// EstimateDerivativeBound with its evaluation points capped and/or the noise estimate
/// given (ChooseHosmOrder: four bounds per channel for the price of about one and a half).
DerivativeBound EstimateDerivativeBound(std::span<const double> samples, double sample_time_s,
                                        int derivative, const DerivativeBoundSampling& sampling);

/// Value, first and second derivative by Savitzky–Golay at every sample; the first and
/// last M samples use the window at the record's end evaluated off-centre.
struct SavitzkyGolayResult {
  std::vector<double> value, first, second;
  int half_width = 0;
};
SavitzkyGolayResult SavitzkyGolayDifferentiate(std::span<const double> samples,
                                               double sample_time_s, int half_width,
                                               int polynomial_order);

/// Automatic half-width for the second derivative: minimizes the estimated mean-square
/// error bias² + variance, with the variance σ̂² ‖c‖² / τ⁴ and the bias from the first
/// moment the filter does not annihilate times EstimateDerivativeBound of that order.
int AutomaticSavitzkyGolayHalfWidth(std::span<const double> samples, double sample_time_s,
                                    int polynomial_order);

}  // namespace hosmid

#endif  // HOSMID_CORE_SAVITZKY_GOLAY_H_
