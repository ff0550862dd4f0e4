#include "core/rts_smoother.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <fmt/format.h>

#include "core/check.h"
#include "core/savitzky_golay.h"

namespace hosmid {
namespace {

// The start: the least-squares polynomial through the first 4m + 1 samples (half-width
// 2m), its covariance inflated by this factor (the fit's own bias is not in it).
constexpr int kStartHalfWidthPerOrder = 2;
constexpr double kStartCovarianceInflation = 4.0;
// Largest r = q τ^{2m+1} / σ² used: beyond it the smoother is an interpolation of the
// samples already, and the covariance update would cancel more digits than it keeps (a
// noiseless record has σ at the 1e-12-of-peak floor).
constexpr double kMaxNoiseRatio = 1e12;

double Factorial(int n) {
  double f = 1.0;
  for (int i = 2; i <= n; ++i) f *= i;
  return f;
}

// The Kalman gain counts as converged (the Riccati recursion at its fixed point) when it
// changes by at most this much, relative, for kSteadySteps steps in a row; from then on
// the covariances are constant and not propagated (the filter is then a fixed linear
// recursion: O(m) per sample instead of O(m³), and the smoother keeps one gain).
constexpr double kSteadyGainTolerance = 1e-13;
constexpr int kSteadySteps = 3;

// r = q τ^{2m+1} / σ² for factor · B²τ (RtsSmooth's q), at most kMaxNoiseRatio (σ = 0 only
// for a record of zeros).
double NoiseRatio(const DerivativeBound& bound, double tau, int order, double factor) {
  if (!(bound.noise_sigma > 0.0)) return kMaxNoiseRatio;
  const double scaled_bound = bound.bound * std::pow(tau, order + 1) / bound.noise_sigma;
  return std::min(kMaxNoiseRatio, factor * scaled_bound * scaled_bound);
}

// The filter and smoother for model order Order = D − 1 at noise ratio r, in the scaled
// coordinates y_i = τ^i f^(i) with all covariances divided by σ² (measurement variance 1).
template <int Order>
RtsSmootherResult Smooth(std::span<const double> f, double tau, double ratio, bool smooth) {
  constexpr int D = Order + 1;
  using Vector = Eigen::Matrix<double, D, 1>;
  using Matrix = Eigen::Matrix<double, D, D>;
  const std::size_t n = f.size();
  RtsSmootherResult out;

  Matrix transition = Matrix::Zero();  // F_ij = 1/(j − i)!
  Matrix process = Matrix::Zero();     // Q_ij / (q τ^{2m+1} ) · r
  for (int i = 0; i < D; ++i) {
    for (int j = 0; j < D; ++j) {
      if (j >= i) transition(i, j) = 1.0 / Factorial(j - i);
      process(i, j) = ratio / (Factorial(Order - i) * Factorial(Order - j) *
                               static_cast<double>(2 * Order + 1 - i - j));
    }
  }

  // Start: y_i(0) = Σ_j c^(i)_j f_j at offset −M, covariance Σ_j c^(i)_j c^(k)_j (× σ²).
  const int half = kStartHalfWidthPerOrder * Order;
  Vector mean;
  Eigen::Matrix<double, D, Eigen::Dynamic> start(D, 2 * half + 1);
  for (int i = 0; i < D; ++i) {
    const std::vector<double> c = SavitzkyGolayCoefficients(half, Order, i, -half);
    double s = 0.0;
    for (int j = 0; j <= 2 * half; ++j) {
      start(i, j) = c[static_cast<std::size_t>(j)];
      s += c[static_cast<std::size_t>(j)] * f[static_cast<std::size_t>(j)];
    }
    mean[i] = s;
  }
  Matrix covariance = kStartCovarianceInflation * start * start.transpose();

  // Forward pass, storing what the backward pass needs: the filtered means and the
  // smoother gains G_k = P_k|k Fᵀ P_{k+1|k}⁻¹ until the filter is steady (then one gain
  // serves every later k; the predicted means are F x_k|k).
  std::vector<Vector> filtered(n);
  std::vector<Matrix> gain;
  Vector kalman = Vector::Zero(), previous_kalman = Vector::Zero();
  bool steady = false;
  int calm_steps = 0;
  for (std::size_t k = 0; k < n; ++k) {
    if (k > 0) {
      mean = transition * filtered[k - 1];
      if (!steady) {
        const Matrix filtered_covariance = covariance;
        covariance = transition * filtered_covariance * transition.transpose() + process;
        covariance = 0.5 * (covariance + covariance.transpose());
        if (smooth) {
          const Eigen::LLT<Matrix> llt(covariance);
          HOSMID_CHECK(llt.info() == Eigen::Success);
          // G = P_f Fᵀ P_p⁻¹ = (P_p⁻¹ F P_f)ᵀ (both symmetric).
          gain.push_back(llt.solve(transition * filtered_covariance).transpose());
        }
      }
    }
    if (!steady) {
      // Update with f_k (H = e_0, R = 1), Joseph form for a covariance that stays
      // symmetric positive definite when σ is tiny against the prediction's spread.
      const double innovation_variance = covariance(0, 0) + 1.0;
      kalman = covariance.col(0) / innovation_variance;
      Matrix reduce = Matrix::Identity();
      reduce.col(0) -= kalman;
      covariance = reduce * covariance * reduce.transpose() + kalman * kalman.transpose();
      const double change = (kalman - previous_kalman).cwiseAbs().maxCoeff();
      calm_steps = k > 0 && change <= kSteadyGainTolerance * kalman.cwiseAbs().maxCoeff()
                       ? calm_steps + 1
                       : 0;
      previous_kalman = kalman;
      // The smoother's gain of this step is the steady one only once a gain exists.
      steady = calm_steps >= kSteadySteps && (!smooth || !gain.empty());
    }
    mean += kalman * (f[k] - mean[0]);
    filtered[k] = mean;
  }

  out.value.resize(n);
  out.first.resize(n);
  out.second.resize(n);
  if (!smooth) {  // the filter alone: x_k|k, from f_0 … f_k
    for (std::size_t k = 0; k < n; ++k) {
      out.value[k] = filtered[k][0];
      out.first[k] = filtered[k][1] / tau;
      out.second[k] = filtered[k][2] / (tau * tau);
    }
    return out;
  }
  // Backward pass: x_k|N = x_k|k + G_k (x_{k+1|N} − F x_k|k).
  Vector smoothed = filtered[n - 1];
  for (std::size_t k = n; k-- > 0;) {
    if (k + 1 < n) {
      const Matrix& g = k < gain.size() ? gain[k] : gain.back();
      smoothed = filtered[k] + g * (smoothed - transition * filtered[k]);
    }
    out.value[k] = smoothed[0];
    out.first[k] = smoothed[1] / tau;
    out.second[k] = smoothed[2] / (tau * tau);
  }
  return out;
}

}  // namespace

std::size_t KalmanFilterCausalBegin(int model_order) {
  return static_cast<std::size_t>(2 * kStartHalfWidthPerOrder * model_order + 1);
}

std::size_t RtsSmootherMinimumSamples(int model_order) {
  // EstimateDerivativeBound of order m + 1 needs 4 (m + 5) samples; the start 4m + 1.
  return static_cast<std::size_t>(4 * (model_order + 5));
}

namespace {

RtsSmootherResult RunAtRatio(std::span<const double> samples, double sample_time_s,
                             int model_order, double ratio, bool smooth) {
  switch (model_order) {
    case 2: return Smooth<2>(samples, sample_time_s, ratio, smooth);
    case 3: return Smooth<3>(samples, sample_time_s, ratio, smooth);
    case 4: return Smooth<4>(samples, sample_time_s, ratio, smooth);
    default: break;
  }
  return Smooth<5>(samples, sample_time_s, ratio, smooth);
}

void CheckModelOrderAndSize(std::size_t size, int model_order) {
  if (model_order < kMinRtsModelOrder || model_order > kMaxRtsModelOrder) {
    throw std::invalid_argument(fmt::format("RTS smoother model order must be {} to {}, got {}",
                                            kMinRtsModelOrder, kMaxRtsModelOrder, model_order));
  }
  if (size < RtsSmootherMinimumSamples(model_order)) {
    throw std::invalid_argument(fmt::format("RTS smoother of model order {} needs at least {} "
                                            "samples, got {}",
                                            model_order, RtsSmootherMinimumSamples(model_order),
                                            size));
  }
}

RtsSmootherResult Run(std::span<const double> samples, double sample_time_s, int model_order,
                      double process_noise_factor, bool smooth) {
  CheckModelOrderAndSize(samples.size(), model_order);
  if (!(std::isfinite(process_noise_factor) && process_noise_factor > 0.0)) {
    throw std::invalid_argument(fmt::format(
        "RTS smoother process noise factor must be positive and finite, got {}",
        process_noise_factor));
  }
  const DerivativeBound bound = EstimateDerivativeBound(samples, sample_time_s, model_order + 1);
  RtsSmootherResult out = RunAtRatio(samples, sample_time_s, model_order,
                                     NoiseRatio(bound, sample_time_s, model_order,
                                                process_noise_factor),
                                     smooth);
  out.noise_sigma = bound.noise_sigma;
  out.derivative_bound = bound.bound;
  out.process_noise_density = process_noise_factor * bound.bound * bound.bound * sample_time_s;
  return out;
}

}  // namespace

RtsSmootherResult RtsSmooth(std::span<const double> samples, double sample_time_s,
                            int model_order, double process_noise_factor) {
  return Run(samples, sample_time_s, model_order, process_noise_factor, true);
}

RtsSmootherResult KalmanFilterEstimate(std::span<const double> samples, double sample_time_s,
                                       int model_order, double process_noise_factor) {
  return Run(samples, sample_time_s, model_order, process_noise_factor, false);
}

namespace {

// KalmanFilterAtRatio / RtsSmoothAtRatio: the run at r, without the record's σ̂ and B.
RtsSmootherResult RunAtGivenRatio(std::span<const double> samples, double sample_time_s,
                                  int model_order, double noise_ratio, bool smooth) {
  CheckModelOrderAndSize(samples.size(), model_order);
  if (!(std::isfinite(noise_ratio) && noise_ratio > 0.0)) {
    throw std::invalid_argument(fmt::format(
        "{} noise ratio must be positive and finite, got {}",
        smooth ? "RTS smoother" : "Kalman filter", noise_ratio));
  }
  RtsSmootherResult out = RunAtRatio(samples, sample_time_s, model_order,
                                     std::min(noise_ratio, kMaxNoiseRatio), smooth);
  out.noise_sigma = out.derivative_bound = out.process_noise_density = std::nan("");
  return out;
}

}  // namespace

RtsSmootherResult KalmanFilterAtRatio(std::span<const double> samples, double sample_time_s,
                                      int model_order, double noise_ratio) {
  return RunAtGivenRatio(samples, sample_time_s, model_order, noise_ratio, false);
}

RtsSmootherResult RtsSmoothAtRatio(std::span<const double> samples, double sample_time_s,
                                   int model_order, double noise_ratio) {
  return RunAtGivenRatio(samples, sample_time_s, model_order, noise_ratio, true);
}

}  // namespace hosmid
