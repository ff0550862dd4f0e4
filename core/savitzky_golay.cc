#include "core/savitzky_golay.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <Eigen/Dense>
#include <fmt/format.h>

namespace hosmid {
namespace {

double Factorial(int n) {
  double f = 1.0;
  for (int i = 2; i <= n; ++i) f *= i;
  return f;
}

// Σ_j c_j f_{k+j}, j = −M … M.
double Apply(const std::vector<double>& c, std::span<const double> f, std::size_t k, int m) {
  double s = 0.0;
  const double* base = f.data() + (k - static_cast<std::size_t>(m));
  for (std::size_t j = 0; j < c.size(); ++j) s += c[j] * base[j];
  return s;
}

constexpr double kBoundQuantile = 0.99;
constexpr double kRelativeNoiseFloor = 1e-12;

double Norm2(const std::vector<double>& c) {
  double s = 0.0;
  for (double v : c) s += v * v;
  return std::sqrt(s);
}

}  // namespace

std::vector<double> SavitzkyGolayCoefficients(int half_width, int polynomial_order,
                                              int derivative, int evaluation_offset) {
  const int m = half_width;
  const int p = polynomial_order;
  const int d = derivative;
  if (m < 1 || p < 0 || d < 0 || d > p || p >= 2 * m + 1 || std::abs(evaluation_offset) > m) {
    throw std::invalid_argument(fmt::format(
        "Savitzky-Golay needs 0 <= derivative <= polynomial order < window: half-width {}, "
        "polynomial order {}, derivative {}, offset {}",
        m, p, d, evaluation_offset));
  }
  // Abscissae scaled to [−1, 1] for conditioning; d/dj = (1/M) d/dx.
  const int width = 2 * m + 1;
  Eigen::MatrixXd a(width, p + 1);
  for (int j = 0; j < width; ++j) {
    const double x = static_cast<double>(j - m) / m;
    double power = 1.0;
    for (int q = 0; q <= p; ++q) {
      a(j, q) = power;
      power *= x;
    }
  }
  // Least squares through the thin QR of the Vandermonde matrix, a = Q R:
  // c = a (aᵀa)⁻¹ w = Q R⁻ᵀ w, with w_q = d/dx^d x^q at x0 (never forms a width² matrix).
  const double x0 = static_cast<double>(evaluation_offset) / m;
  Eigen::VectorXd weight = Eigen::VectorXd::Zero(p + 1);
  for (int q = d; q <= p; ++q) {
    weight[q] = Factorial(q) / Factorial(q - d) * std::pow(x0, q - d);
  }
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(a);
  const Eigen::MatrixXd r = qr.matrixQR().topLeftCorner(p + 1, p + 1);
  const Eigen::VectorXd y =
      r.transpose().triangularView<Eigen::Lower>().solve(weight);
  const Eigen::MatrixXd q_thin = qr.householderQ() * Eigen::MatrixXd::Identity(width, p + 1);
  const Eigen::VectorXd c = q_thin * y / std::pow(static_cast<double>(m), d);
  return std::vector<double>(c.data(), c.data() + width);
}

double EstimateNoiseSigma(std::span<const double> samples) {
  constexpr double kDelta6[] = {1.0, -6.0, 15.0, -20.0, 15.0, -6.0, 1.0};
  if (samples.size() < 7) {
    throw std::invalid_argument("noise estimate needs at least 7 samples");
  }
  std::vector<double> d(samples.size() - 6);
  for (std::size_t k = 0; k < d.size(); ++k) {
    double s = 0.0;
    for (int j = 0; j < 7; ++j) s += kDelta6[j] * samples[k + j];
    d[k] = std::abs(s);
  }
  auto middle = d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2);
  std::nth_element(d.begin(), middle, d.end());
  return 1.482602218505602 * *middle / std::sqrt(924.0);
}

DerivativeBound EstimateDerivativeBound(std::span<const double> samples, double sample_time_s,
                                        int derivative) {
  return EstimateDerivativeBound(samples, sample_time_s, derivative, DerivativeBoundSampling{});
}

DerivativeBound EstimateDerivativeBound(std::span<const double> samples, double sample_time_s,
                                        int derivative, const DerivativeBoundSampling& sampling) {
  const int order = derivative;
  const int p = order + 2;
  const std::size_t n = samples.size();
  if (derivative < 1 || n < static_cast<std::size_t>(4 * (order + 4))) {
    throw std::invalid_argument(fmt::format(
        "bounding derivative {} needs at least {} samples, got {}", derivative,
        4 * (order + 4), n));
  }
  DerivativeBound result;
  // Noise floor: no record is better than 1e-12 of its peak (double-precision CSV,
  // integrator tolerances, which are not white and escape the Δ⁶ estimate).
  double peak_value = 0.0;
  for (double v : samples) peak_value = std::max(peak_value, std::abs(v));
  const double sigma =
      std::isnan(sampling.noise_sigma) ? EstimateNoiseSigma(samples) : sampling.noise_sigma;
  result.noise_sigma = std::max(sigma, kRelativeNoiseFloor * peak_value);
  const double scale = std::pow(sample_time_s, -order);
  const int largest = static_cast<int>((n - 1) / 4);
  // Scan the windows: B(M), the percentile of the estimate, and its noise σ̂ ‖c‖ / τ^m.
  std::vector<int> widths;
  std::vector<double> bounds;
  std::vector<bool> resolved;
  for (int m = (p + 2) / 2; m <= largest; m = std::max(m + 1, static_cast<int>(std::lround(1.25 * m)))) {
    const std::vector<double> c = SavitzkyGolayCoefficients(m, p, order);
    const double noise = result.noise_sigma * Norm2(c) * scale;
    std::size_t stride = static_cast<std::size_t>(std::max(1, m / 4));
    if (sampling.max_positions > 0) stride = std::max(stride, n / sampling.max_positions);
    std::vector<double> magnitudes;
    for (std::size_t k = static_cast<std::size_t>(m); k + static_cast<std::size_t>(m) < n;
         k += stride) {
      magnitudes.push_back(std::abs(Apply(c, samples, k, m)) * scale);
    }
    // The 99th percentile: isolated kinks (a fade-in's jump of a higher derivative) that
    // cover < 1 % of the record would otherwise set L, and the differentiator only needs
    // to re-converge after them.
    auto rank = magnitudes.begin() + static_cast<std::ptrdiff_t>(
                                         kBoundQuantile * static_cast<double>(magnitudes.size() - 1));
    std::nth_element(magnitudes.begin(), rank, magnitudes.end());
    widths.push_back(m);
    bounds.push_back(*rank);
    resolved.push_back(16.0 * noise <= *rank);
    // The first resolved window is the answer: the wider ones (the costliest
    // coefficients) need not be scanned.
    if (resolved.back()) break;
  }
  // The smallest window whose estimate passes the noise test; with none, the widest.
  std::size_t chosen = widths.size() - 1;
  for (std::size_t i = 0; i < widths.size(); ++i) {
    if (resolved[i]) {
      chosen = i;
      break;
    }
  }
  result.bound = bounds[chosen];
  result.half_width = widths[chosen];
  result.resolved = resolved[chosen];
  return result;
}

SavitzkyGolayResult SavitzkyGolayDifferentiate(std::span<const double> samples,
                                               double sample_time_s, int half_width,
                                               int polynomial_order) {
  const std::size_t n = samples.size();
  const int m = half_width;
  if (polynomial_order < 2) {
    throw std::invalid_argument(fmt::format(
        "Savitzky-Golay polynomial order must be at least 2 for second derivatives, got {}",
        polynomial_order));
  }
  if (m < 1 || n < static_cast<std::size_t>(2 * m + 1)) {
    throw std::invalid_argument(fmt::format(
        "Savitzky-Golay window of {} samples does not fit a record of {} samples", 2 * m + 1, n));
  }
  SavitzkyGolayResult r;
  r.half_width = m;
  std::vector<double>* out[3] = {&r.value, &r.first, &r.second};
  for (int d = 0; d < 3; ++d) {
    out[d]->assign(n, 0.0);
    const double scale = std::pow(sample_time_s, -d);
    const std::vector<double> c = SavitzkyGolayCoefficients(m, polynomial_order, d);
    for (std::size_t k = static_cast<std::size_t>(m); k + static_cast<std::size_t>(m) < n; ++k) {
      (*out[d])[k] = Apply(c, samples, k, m) * scale;
    }
    // Ends: the first (last) full window, evaluated off-centre.
    for (int k = 0; k < m; ++k) {
      const std::vector<double> head = SavitzkyGolayCoefficients(m, polynomial_order, d, k - m);
      (*out[d])[static_cast<std::size_t>(k)] = Apply(head, samples, static_cast<std::size_t>(m), m) * scale;
      const std::vector<double> tail = SavitzkyGolayCoefficients(m, polynomial_order, d, m - k);
      (*out[d])[n - 1 - static_cast<std::size_t>(k)] =
          Apply(tail, samples, n - 1 - static_cast<std::size_t>(m), m) * scale;
    }
  }
  return r;
}

int AutomaticSavitzkyGolayHalfWidth(std::span<const double> samples, double sample_time_s,
                                    int polynomial_order) {
  const int p = polynomial_order;
  const std::size_t n = samples.size();
  if (p < 2) throw std::invalid_argument("Savitzky-Golay polynomial order must be at least 2");
  const int smallest = (p + 2) / 2;
  const int largest = static_cast<int>((n - 1) / 4);
  if (largest < smallest) {
    throw std::invalid_argument(fmt::format(
        "record of {} samples too short for a Savitzky-Golay fit of order {}", n, p));
  }
  const double sigma = EstimateNoiseSigma(samples);
  // The symmetric second-derivative filter annihilates odd moments; its bias comes from
  // the first even moment above p: q = p + 1 or p + 2.
  const int q = (p + 1) % 2 == 0 ? p + 1 : p + 2;
  const double derivative_bound = EstimateDerivativeBound(samples, sample_time_s, q).bound;
  double best_cost = std::numeric_limits<double>::infinity();
  int best = smallest;
  for (int m = smallest; m <= largest;
       m = std::max(m + 1, static_cast<int>(std::lround(1.15 * m)))) {
    const std::vector<double> c = SavitzkyGolayCoefficients(m, p, 2);
    const double variance = std::pow(sigma * Norm2(c) / (sample_time_s * sample_time_s), 2);
    double moment = 0.0;
    for (int j = -m; j <= m; ++j) moment += c[static_cast<std::size_t>(j + m)] * std::pow(j, q);
    double factorial = 1.0;
    for (int i = 2; i <= q; ++i) factorial *= i;
    const double bias =
        std::abs(moment) * std::pow(sample_time_s, q - 2) / factorial * derivative_bound;
    const double cost = bias * bias + variance;
    if (cost < best_cost) {
      best_cost = cost;
      best = m;
    }
  }
  return best;
}

}  // namespace hosmid
