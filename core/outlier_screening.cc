#include "core/outlier_screening.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <optional>
#include <vector>

#include <fmt/format.h>

#include "core/differentiate_recording.h"
#include "core/memo.h"
#include "core/parallel.h"
#include "core/savitzky_golay.h"

namespace hosmid {
namespace {

constexpr int kWindow = 7;  // the sample and the six nearest others
// 1.4826 · median|x| estimates σ of a normal x.
constexpr double kMadToSigma = 1.482602218505602;

// Lagrange weights predicting the sample at window position `position` (0 … 6) from the
// other six: w[j] for j ≠ position, w[position] = 0.
std::array<double, kWindow> PredictionWeights(int position) {
  std::array<double, kWindow> w{};
  for (int j = 0; j < kWindow; ++j) {
    if (j == position) continue;
    double l = 1.0;
    for (int m = 0; m < kWindow; ++m) {
      if (m == position || m == j) continue;
      l *= static_cast<double>(position - m) / static_cast<double>(j - m);
    }
    w[j] = l;
  }
  return w;
}

struct Stencils {
  std::array<std::array<double, kWindow>, kWindow> weights;
  std::array<double, kWindow> gain;  // √(1 + Σ w²)
  Stencils() {
    for (int p = 0; p < kWindow; ++p) {
      weights[p] = PredictionWeights(p);
      double sum = 1.0;
      for (double v : weights[p]) sum += v * v;
      gain[p] = std::sqrt(sum);
    }
  }
};

const Stencils& TheStencils() {
  static const Stencils stencils;
  return stencils;
}

// The window start for sample k of n: centred where possible.
std::size_t WindowStart(std::size_t k, std::size_t n) {
  const std::size_t half = kWindow / 2;
  if (k < half) return 0;
  if (k + half >= n) return n - kWindow;
  return k - half;
}

// ŷ_k and the normalized d_k of sample k in y.
double Prediction(std::span<const double> y, std::size_t k, double* normalized_residual) {
  const Stencils& s = TheStencils();
  const std::size_t start = WindowStart(k, y.size());
  const int position = static_cast<int>(k - start);
  double prediction = 0.0;
  for (int j = 0; j < kWindow; ++j) prediction += s.weights[position][j] * y[start + j];
  *normalized_residual = (y[k] - prediction) / s.gain[position];
  return prediction;
}

}  // namespace

bool OutlierScreeningOptions::IsValid(std::string* why) const {
  if (!(threshold > 3.0 && std::isfinite(threshold))) {
    if (why != nullptr) *why = fmt::format("outlier threshold must be > 3, got {}", threshold);
    return false;
  }
  if (!(max_fraction > 0.0 && max_fraction < 0.5)) {
    if (why != nullptr) *why = fmt::format("outlier max_fraction must be in (0, 0.5), got {}", max_fraction);
    return false;
  }
  return true;
}

double AngleNoiseSigma(std::span<const double> y) {
  return std::max(EstimateNoiseSigma(y), QuantizationStep(y) / std::sqrt(12.0));
}

namespace {

// QuantizationStep's answers: the pipeline asks it of the same angles several times (the
// spike screen, the noise floor, the residual tests), each a sort of every step. Keyed by
// the samples' count and a 64-bit hash of their bytes (core/memo.h).
RecentResults<double>& QuantizationMemo() {
  static RecentResults<double> memo(8);
  return memo;
}

double QuantizationStepUncached(std::span<const double> y);

}  // namespace

double QuantizationStep(std::span<const double> y) {
  std::vector<double> key = {static_cast<double>(y.size()),
                             HashKey(HashBytes(y.data(), y.size() * sizeof(double)))};
  if (const std::optional<double> known = QuantizationMemo().Find(key)) return *known;
  const double q = QuantizationStepUncached(y);
  QuantizationMemo().Remember(std::move(key), q);
  return q;
}

namespace {

double QuantizationStepUncached(std::span<const double> y) {
  // Steps within rounding of zero (an interpolated sample on a level stretch differs from
  // its neighbours by a few ulps) count as no step.
  double peak = 0.0;
  for (double v : y) peak = std::max(peak, std::abs(v));
  const double negligible = 1e-12 * peak;
  std::vector<double> steps;
  steps.reserve(y.size());
  for (std::size_t k = 1; k < y.size(); ++k) {
    const double step = std::abs(y[k] - y[k - 1]);
    if (step > negligible) steps.push_back(step);
  }
  if (steps.empty()) return 0.0;
  // The candidates: the smallest distinct steps (to 1e-6 relative) that recur — a grid's
  // step does, the stray steps of a few samples off the grid (missed samples bridged by
  // interpolation, glitches replaced) do not.
  constexpr std::size_t kCandidates = 8;
  std::vector<double> sorted = steps;
  std::sort(sorted.begin(), sorted.end());
  const std::size_t recurring = std::max<std::size_t>(3, sorted.size() / 200);
  std::vector<double> candidates;
  for (std::size_t i = 0; i < sorted.size() && candidates.size() < kCandidates;) {
    std::size_t j = i;
    while (j < sorted.size() && sorted[j] <= sorted[i] * (1.0 + 1e-6)) ++j;
    if (j - i >= recurring) candidates.push_back(sorted[i]);
    i = j;
  }
  if (candidates.empty()) candidates.push_back(sorted.front());
  // The first of which 90 % of the (nonzero) steps are whole multiples.
  for (double q : candidates) {
    std::size_t whole = 0;
    for (double step : steps) {
      const double ratio = step / q;
      if (std::abs(ratio - std::round(ratio)) < 1e-3) ++whole;
    }
    if (static_cast<double>(whole) >= 0.9 * static_cast<double>(steps.size())) return q;
  }
  return 0.0;
}

}  // namespace

SpikeScreen ScreenSpikes(std::span<const double> y, const OutlierScreeningOptions& options) {
  SpikeScreen out;
  out.cleaned.assign(y.begin(), y.end());
  const std::size_t n = y.size();
  if (n < static_cast<std::size_t>(kWindow)) return out;
  std::vector<double> d(n);
  for (std::size_t k = 0; k < n; ++k) Prediction(y, k, &d[k]);

  // Robust scale, floored at the quantization noise of a quantized record.
  std::vector<double> magnitude(n);
  for (std::size_t k = 0; k < n; ++k) magnitude[k] = std::abs(d[k]);
  auto middle = magnitude.begin() + static_cast<std::ptrdiff_t>(n / 2);
  std::nth_element(magnitude.begin(), middle, magnitude.end());
  const double quantization_floor = QuantizationStep(y) / std::sqrt(12.0);
  double peak = 0.0;
  for (double v : y) peak = std::max(peak, std::abs(v));
  // A constant record has no noise to speak of: the floor of 1e-12 of its size keeps
  // the test meaningful.
  out.noise_sigma = std::max({kMadToSigma * *middle, quantization_floor, 1e-12 * peak, 1e-300});
  const double limit = options.threshold * out.noise_sigma;

  std::vector<std::size_t> candidates;
  for (std::size_t k = 0; k < n; ++k) {
    if (std::abs(d[k]) > limit) candidates.push_back(k);
  }
  const auto max_count = static_cast<std::size_t>(options.max_fraction * static_cast<double>(n));
  if (candidates.size() > 4 * max_count + 16) {
    // Far more candidates than glitches could explain: a signal the prediction cannot
    // follow (undersampled), not glitches.
    out.too_many = true;
    return out;
  }
  std::sort(candidates.begin(), candidates.end(),
            [&d](std::size_t a, std::size_t b) { return std::abs(d[a]) > std::abs(d[b]); });
  for (std::size_t k : candidates) {
    double residual = 0.0;
    const double prediction = Prediction(out.cleaned, k, &residual);
    if (std::abs(residual) > limit) {
      out.indices.push_back(k);
      out.cleaned[k] = prediction;
    }
  }
  if (out.indices.size() > max_count) {
    out.too_many = true;
    out.indices.clear();
    out.cleaned.assign(y.begin(), y.end());
    return out;
  }
  std::sort(out.indices.begin(), out.indices.end());
  return out;
}

OutlierReport ScreenRecording(Recording* recording, const OutlierScreeningOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument(why);
  OutlierReport report;
  SpikeScreen theta, psi;
  ParallelFor(2, [&](std::size_t c) {  // the channels side by side (each its own screen)
    (c == 0 ? theta : psi) = ScreenSpikes(c == 0 ? recording->theta : recording->psi, options);
  });
  report.too_many = theta.too_many || psi.too_many;
  report.theta = theta.indices;
  report.psi = psi.indices;
  std::set_union(theta.indices.begin(), theta.indices.end(), psi.indices.begin(),
                 psi.indices.end(), std::back_inserter(report.samples));
  recording->theta = std::move(theta.cleaned);
  recording->psi = std::move(psi.cleaned);
  return report;
}

DifferentiatedDataset DifferentiateScreened(const Recording& recording, const DifferentiatorOptions& options,
                                            OutlierReport* report, const OutlierScreeningOptions& screening) {
  Recording screened = recording;
  const OutlierReport found = ScreenRecording(&screened, screening);
  DifferentiatedDataset data = DifferentiateRecording(screened, options);
  data.theta_measured = recording.theta;
  data.psi_measured = recording.psi;
  if (found.count() > 0) {
    data.excluded.assign(data.size(), 0);
    for (std::size_t k : found.samples) data.excluded[k] = 1;
  }
  if (report != nullptr) *report = found;
  return data;
}

}  // namespace hosmid
