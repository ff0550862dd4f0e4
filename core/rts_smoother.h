#ifndef HOSMID_CORE_RTS_SMOOTHER_H_
#define HOSMID_CORE_RTS_SMOOTHER_H_

// Rauch–Tung–Striebel fixed-interval smoother on a polynomial state model per channel
// (Rauch, Tung & Striebel, AIAA J. 3(8), 1965; Bar-Shalom, Li & Kirubarajan, "Estimation
// with Applications to Tracking and Navigation", 2001, §6.2 for the white-noise models):
// an offline differentiator of a sampled angle, registered as "rts-smoother", and its
// forward filter alone, the causal "kalman" (core/rts_smoother_differentiator.h,
// docs/differentiators.md "RTS smoother").
//
// Model of order m = 2 … 5 (m = 3 constant jerk, m = 4 constant snap), state
// x = [f, f', …, f^(m)], f^(m+1) = w white with spectral density q; measurement
// f_k = f(t_k) + v_k, v_k ~ N(0, σ²). In the scaled coordinates y_i = τ^i f^(i) the
// discrete model has entries independent of τ:
//   F_ij = 1/(j − i)!  (j ≥ i),
//   Q_ij = q τ^{2m+1} / ((m − i)! (m − j)! (2m + 1 − i − j)),
// so the smoother depends on the one ratio r = q τ^{2m+1} / σ².

#include <span>
#include <vector>

namespace hosmid {

/// Model orders the smoother accepts (m: the state holds f … f^(m), f^(m+1) is white noise).
inline constexpr int kMinRtsModelOrder = 2;
inline constexpr int kMaxRtsModelOrder = 5;

/// What RtsSmooth estimated and assumed.
struct RtsSmootherResult {
  std::vector<double> value, first, second;  // smoothed f, f', f'' at every sample
  double noise_sigma = 0.0;         // σ used (EstimateDerivativeBound's σ̂, floored), rad
  double derivative_bound = 0.0;    // B = estimated sup |f^(m+1)|, rad/s^(m+1)
  double process_noise_density = 0.0;  // q = factor · B² τ, rad²/s^(2m+1)
};

/// Smoothed f, f', f'' of f_k = f(t_0 + kτ) by the forward Kalman filter and the RTS
/// backward pass on the model of order `model_order` (2 … 5). The noise is the record's:
/// σ = EstimateDerivativeBound(samples, τ, m + 1).noise_sigma (the Δ⁶ estimate floored at
/// 1e-12 of the peak) and q = process_noise_factor · B² τ with B that bound of
/// |f^(m+1)| (then f^(m) changes by about B τ per step, which a bounded f^(m+1) allows).
/// The filter starts from the least-squares polynomial of degree m through the first
/// 4m + 1 samples, with that fit's covariance (× 4). A polynomial of degree ≤ m sampled
/// without noise is reproduced exactly (to round-off) at every sample, whatever q and σ:
/// the start is exact and every innovation is zero. r is capped at 1e12 (beyond, the
/// smoother interpolates the samples already). O(N) time; once the Kalman gain is steady
/// (changes < 1e-13 relative for 3 steps) the covariances are no longer propagated, so
/// the rest costs O(m) per sample for the filter and O(m²) for the smoother; memory O(N m)
/// for the filtered means and O(m²) per sample of the transient for the backward gains. Throws
/// std::invalid_argument for a model order outside 2 … 5, a factor that is not
/// positive and finite, or fewer than RtsSmootherMinimumSamples(m) samples.
RtsSmootherResult RtsSmooth(std::span<const double> samples, double sample_time_s,
                            int model_order, double process_noise_factor = 1.0);

/// The forward Kalman filter of RtsSmooth alone (the same model, noise and start): the
/// causal estimates x_k|k from f_0 … f_k, registered as the differentiator "kalman". The
/// first 4m + 1 samples also set the start (a least-squares fit through them), so the
/// estimates are causal from sample 4m + 1 on. Same checks and messages as RtsSmooth.
RtsSmootherResult KalmanFilterEstimate(std::span<const double> samples, double sample_time_s,
                                       int model_order, double process_noise_factor = 1.0);

/// KalmanFilterEstimate at an explicit noise ratio r = q τ^{2m+1} / σ² (capped at 1e12)
/// instead of the record's σ and B: what TuneKalmanFilter (core/kalman_tuning.h) scans.
/// The filter's bandwidth is about r^{1/(2m+2)} rad per sample. The result's noise_sigma,
/// derivative_bound and process_noise_density are NaN (not estimated). Throws
/// std::invalid_argument as KalmanFilterEstimate does, and for r not positive and finite.
RtsSmootherResult KalmanFilterAtRatio(std::span<const double> samples, double sample_time_s,
                                      int model_order, double noise_ratio);

/// RtsSmooth at an explicit noise ratio r (as KalmanFilterAtRatio).
RtsSmootherResult RtsSmoothAtRatio(std::span<const double> samples, double sample_time_s,
                                   int model_order, double noise_ratio);

/// The first sample at which KalmanFilterEstimate is causal (past its start window): 4m + 1.
std::size_t KalmanFilterCausalBegin(int model_order);

/// Fewest samples RtsSmooth accepts for model order m.
std::size_t RtsSmootherMinimumSamples(int model_order);

}  // namespace hosmid

#endif  // HOSMID_CORE_RTS_SMOOTHER_H_
