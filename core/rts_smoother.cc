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

// The filter and smoother for model order Order = D − 1, in the scaled coordinates
// y_i = τ^i f^(i) with all covariances divided by σ² (measurement variance 1).
template <int Order>
RtsSmootherResult Smooth(std::span<const double> f, double tau, double factor, bool smooth) {
  constexpr int D = Order + 1;
  using Vector = Eigen::Matrix<double, D, 1>;
  using Matrix = Eigen::Matrix<double, D, D>;
  const std::size_t n = f.size();

  RtsSmootherResult out;
  const DerivativeBound bound = EstimateDerivativeBound(f, tau, Order + 1);
  out.noise_sigma = bound.noise_sigma;
  out.derivative_bound = bound.bound;
  out.process_noise_density = factor * bound.bound * bound.bound * tau;
  // r = q τ^{2m+1} / σ² = factor (B τ^{m+1} / σ)², at most kMaxNoiseRatio (σ = 0 only
  // for a record of zeros).
  double ratio = kMaxNoiseRatio;
  if (bound.noise_sigma > 0.0) {
    const double scaled_bound = bound.bound * std::pow(tau, Order + 1) / bound.noise_sigma;
    ratio = std::min(kMaxNoiseRatio, factor * scaled_bound * scaled_bound);
  }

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

  // Forward pass, storing what the backward pass needs: the filtered means, the
  // predicted means and the smoother gains G_k = P_k|k Fᵀ P_{k+1|k}⁻¹.
  std::vector<Vector> filtered(n), predicted(smooth ? n : 0);
  std::vector<Matrix> gain(smooth ? n : 0);
  for (std::size_t k = 0; k < n; ++k) {
    if (k > 0) {
      const Matrix filtered_covariance = covariance;
      mean = transition * filtered[k - 1];
      covariance = transition * filtered_covariance * transition.transpose() + process;
      covariance = 0.5 * (covariance + covariance.transpose());
      const Eigen::LLT<Matrix> llt(covariance);
      HOSMID_CHECK(llt.info() == Eigen::Success);
      // G = P_f Fᵀ P_p⁻¹ = (P_p⁻¹ F P_f)ᵀ (both symmetric).
      if (smooth) gain[k - 1] = llt.solve(transition * filtered_covariance).transpose();
    }
    if (smooth) predicted[k] = mean;
    // Update with f_k (H = e_0, R = 1), Joseph form for a covariance that stays
    // symmetric positive definite when σ is tiny against the prediction's spread.
    const double innovation_variance = covariance(0, 0) + 1.0;
    const Vector kalman = covariance.col(0) / innovation_variance;
    mean += kalman * (f[k] - mean[0]);
    Matrix reduce = Matrix::Identity();
    reduce.col(0) -= kalman;
    covariance = reduce * covariance * reduce.transpose() + kalman * kalman.transpose();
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
  // Backward pass: x_k|N = x_k|k + G_k (x_{k+1|N} − x_{k+1|k}).
  Vector smoothed = filtered[n - 1];
  for (std::size_t k = n; k-- > 0;) {
    if (k + 1 < n) smoothed = filtered[k] + gain[k] * (smoothed - predicted[k + 1]);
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

RtsSmootherResult Run(std::span<const double> samples, double sample_time_s, int model_order,
                      double process_noise_factor, bool smooth) {
  if (model_order < kMinRtsModelOrder || model_order > kMaxRtsModelOrder) {
    throw std::invalid_argument(fmt::format("RTS smoother model order must be {} to {}, got {}",
                                            kMinRtsModelOrder, kMaxRtsModelOrder, model_order));
  }
  if (!(std::isfinite(process_noise_factor) && process_noise_factor > 0.0)) {
    throw std::invalid_argument(fmt::format(
        "RTS smoother process noise factor must be positive and finite, got {}",
        process_noise_factor));
  }
  if (samples.size() < RtsSmootherMinimumSamples(model_order)) {
    throw std::invalid_argument(fmt::format("RTS smoother of model order {} needs at least {} "
                                            "samples, got {}",
                                            model_order, RtsSmootherMinimumSamples(model_order),
                                            samples.size()));
  }
  switch (model_order) {
    case 2: return Smooth<2>(samples, sample_time_s, process_noise_factor, smooth);
    case 3: return Smooth<3>(samples, sample_time_s, process_noise_factor, smooth);
    case 4: return Smooth<4>(samples, sample_time_s, process_noise_factor, smooth);
    default: break;
  }
  return Smooth<5>(samples, sample_time_s, process_noise_factor, smooth);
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

}  // namespace hosmid
