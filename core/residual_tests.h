#ifndef HOSMID_CORE_RESIDUAL_TESTS_H_
#define HOSMID_CORE_RESIDUAL_TESTS_H_

// Residual diagnostics of a fitted model (the habits of MATLAB's `resid`): a model that
// explains a record leaves residuals that look like white noise and are uncorrelated
// with the inputs.
//
//   autocorrelation   r_ee(τ) = Σ_k e_k e_{k+τ} / Σ_k e_k²,             τ = 1 … max_lag
//   cross-correlation r_eu(τ) = Σ_k e_k u_{k−τ} / √(Σ e_k² Σ u_k²),    τ = −max_lag … max_lag
//                     (u centred on its mean)
//
// Under the hypothesis (e white, independent of u) each r is ≈ N(0, 1/N), so the 99 %
// band of one lag is ±z₀.₉₉₅/√N = ±2.576/√N. A test over L lags passes when every |r|
// lies within the Bonferroni band ±z_{1−0.005/L}/√N (overall level 1 %: with L = 25 a
// white record fails one time in a hundred, not one in five as with the per-lag band).
// `statistic` is max |r|·√N, `band` the single-lag 99 % band ×√N (for plots).

#include <cstddef>
#include <span>
#include <string>
#include <vector>

namespace hosmid {

struct ResidualTestOptions {
  int max_lag = 25;            // lags of both tests
  double significance = 0.01;  // overall level of each test
  // Heteroscedasticity-robust statistics: each lag's sum normalized by its own
  // √(Σ_k e_k² e_{k+τ}²) (√(Σ e_k² u_{k−τ}²)) instead of the energies — N(0, 1) for
  // independent e of varying variance, as the residual of a quantized record conditioned
  // on its model output is (nonzero only near the quantizer's thresholds, in bursts).
  bool heteroscedastic = false;
};

struct CorrelationTest {
  bool passed = true;
  int worst_lag = 0;          // lag of the largest |r|
  double statistic = 0.0;     // max |r| √N
  double threshold = 0.0;     // the Bonferroni bound on statistic
  std::vector<int> lags;      // the lags tested
  std::vector<double> values; // r at those lags
};

/// Autocorrelation test of e (samples with weight 0 in `mask`, if given, are left out
/// as zeros and not counted in N).
CorrelationTest WhitenessTest(std::span<const double> e, const ResidualTestOptions& options = {},
                              std::span<const unsigned char> excluded = {});
/// Cross-correlation test of e with the input u.
CorrelationTest InputCorrelationTest(std::span<const double> e, std::span<const double> u,
                                     const ResidualTestOptions& options = {},
                                     std::span<const unsigned char> excluded = {});

/// z with P(|Z| > z) = two_sided_probability for a standard normal Z.
double NormalQuantileTwoSided(double two_sided_probability);

}  // namespace hosmid

#endif  // HOSMID_CORE_RESIDUAL_TESTS_H_
