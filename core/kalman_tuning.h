#ifndef HOSMID_CORE_KALMAN_TUNING_H_
#define HOSMID_CORE_KALMAN_TUNING_H_

// The filters of core/rts_smoother.h tuned to the record, without the truth
// (docs/differentiators.md, "Tuned Kalman filter and RTS smoother"):
// - the RTS smoother's model order and bandwidth by the held-out residual (run on the even
//   samples, predict the odd ones): `--differentiator rts-smoother` at the automatic order,
//   mode offline's smoother candidate, and the reference of the filter's tuning;
// - the causal Kalman filter's, per derivative, by the distance of its derivatives to that
//   tuned smoother's: `--differentiator kalman` at the automatic order, and the causal
//   branch of the default differentiator "auto".

#include <cstddef>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "core/rts_smoother.h"

namespace hosmid {

/// One setting of the filter: model order and bandwidth.
struct KalmanSetting {
  int model_order = 0;     // m: the state is [f … f^(m)], f^(m+1) white
  double bandwidth = 0.0;  // b = r^{1/(2m+2)}, rad per sample (r = q τ^{2m+1} / σ²)
  double NoiseRatio() const;  // r
};

/// One setting TuneKalmanFilter tried, and its distances d_i = RMS(z_i − r_i) / RMS(r_i)
/// to the reference over the middle 80 % of the record, i = 1 (rate), 2 (acceleration).
struct KalmanCandidate {
  KalmanSetting setting;
  double first_distance = 0.0;
  double second_distance = 0.0;
};

/// What TuneKalmanFilter chose — one setting for the value and first derivative, one for
/// the second (each the closest to the reference for that derivative) — and every
/// candidate, in the order tried.
struct KalmanTuning {
  KalmanSetting first;   // z0, z1 from this setting
  KalmanSetting second;  // z2 from this one
  double first_distance = 0.0, second_distance = 0.0;  // the winners' d1, d2
  std::vector<KalmanCandidate> candidates;
  /// "kalman rates: model order 3 bandwidth 0.031, accelerations: model order 4 bandwidth
  /// 0.022 rad/sample (reference distances 0.0041, 0.052)".
  std::string Describe() const;
};

/// Model orders and bandwidths the tunings scan: m = 3 (constant jerk) and 4 (constant
/// snap) at b = 2^-1 … 2^-kKalmanTuningOctaves rad per sample — every octave for the filter,
/// then its winners' neighbours at 2^±1/2 and 2^±1/4; every other octave for the smoother
/// (each of its passes costs several of the filter's), then both model orders at 2^±1,
/// 2^±1/2, 2^±1/4 around its winner.
inline constexpr int kKalmanTuningOctaves = 10;

/// RMS of the held-out prediction of the odd samples of f from estimates (value, first,
/// second derivative) made on its even samples alone (step 2τ): f_{2j+1} ≈ ½(z0 + τ z1 +
/// τ²/2 z2)(2j) + ½(z0 − τ z1 + τ²/2 z2)(2j+2), over even indices j in [begin, end). It is
/// σ² + the prediction's own error: the estimate that fits the angles best between samples
/// has the smallest. ∞ when no odd sample is predicted.
double HeldOutResidual(std::span<const double> f, double sample_time_s,
                       const std::vector<double>& value, const std::vector<double>& first,
                       const std::vector<double>& second, std::size_t begin, std::size_t end);

/// What TuneRtsSmoother chose, and the held-out residual (rad) of every candidate tried.
struct RtsTuning {
  KalmanSetting setting;
  double residual = 0.0;
  std::vector<std::pair<KalmanSetting, double>> candidates;
  /// "rts-smoother model order 4 bandwidth 0.0156 rad/sample (held-out residual 1.04e-06 rad)".
  std::string Describe() const;
};

/// Tunes RtsSmoothAtRatio on f without the truth: each candidate smooths the even samples
/// (its bandwidth doubled: per sample of step 2τ) and predicts the odd ones
/// (HeldOutResidual over the middle 80 %); the smallest residual wins, ties to the first.
/// On the records of docs/differentiators.md it picked the setting best by the truth for
/// the rates on every channel. *estimates (when given) receives the winner smoothing the
/// whole record. 22 smoother passes over half the record and one over all of it. Throws
/// std::invalid_argument for fewer than KalmanTuningMinimumSamples() samples.
RtsTuning TuneRtsSmoother(std::span<const double> samples, double sample_time_s,
                          RtsSmootherResult* estimates = nullptr);

/// Tunes KalmanFilterAtRatio on f_k = f(t_0 + kτ) without the truth: the reference is
/// TuneRtsSmoother's smoother of f (non-causal, several times more accurate than any
/// causal estimate, and its error little correlated with theirs); d_i is the relative
/// RMS distance of a candidate's i-th derivative to the reference's over the record
/// without its first and last 10 %. The rate's setting is the candidate of smallest d1,
/// the acceleration's that of smallest d2 (ties to the first; each refined around its
/// coarse winner). *estimates (when given) receives value and first derivative of the
/// first setting and the second derivative of the second: every sample still uses f_0 …
/// f_k only. Deterministic; 28 candidates listed, at most 28 filter passes (a setting both
/// refinements name runs once) and TuneRtsSmoother, O(N) each. Throws
/// std::invalid_argument for fewer than KalmanTuningMinimumSamples() samples.
KalmanTuning TuneKalmanFilter(std::span<const double> samples, double sample_time_s,
                              RtsSmootherResult* estimates = nullptr);

/// Fewest samples TuneRtsSmoother and TuneKalmanFilter accept: twice what the smoother of
/// model order 4 needs (the held-out residual smooths the even samples).
std::size_t KalmanTuningMinimumSamples();

}  // namespace hosmid

#endif  // HOSMID_CORE_KALMAN_TUNING_H_
