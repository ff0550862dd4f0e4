#include "core/kalman_tuning.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>

#include "core/differentiator_options.h"

namespace hosmid {
namespace {

// The scored samples: the record without 1/kEndDivisor at each end (the smoother's ends,
// and the filters' start transients).
constexpr std::size_t kEndDivisor = 10;
constexpr int kModelOrders[] = {3, 4};
// The coarse grid: every model order at bandwidths 2^-1, 2^-(1 + step), … ≥
// 2^-kKalmanTuningOctaves; then the winner's neighbours at the refinement steps (octaves).
constexpr int kSmootherCoarseStep = 2;
constexpr double kSmootherRefinementSteps[] = {1.0, 0.5, 0.25};
constexpr int kFilterCoarseStep = 1;
constexpr double kFilterRefinementSteps[] = {0.5, 0.25};

std::vector<KalmanSetting> CoarseGrid(int step_octaves) {
  std::vector<KalmanSetting> grid;
  for (int m : kModelOrders) {
    for (int octave = 1; octave <= kKalmanTuningOctaves; octave += step_octaves) {
      grid.push_back({m, std::exp2(-octave)});
    }
  }
  return grid;
}

// The neighbours of `center` `step` octaves up and down.
std::pair<KalmanSetting, KalmanSetting> Neighbours(const KalmanSetting& center, double step) {
  return {{center.model_order, center.bandwidth * std::exp2(step)},
          {center.model_order, center.bandwidth * std::exp2(-step)}};
}

// RMS(z − r) / RMS(r) over [begin, end), floored (an exact match).
double RelativeDistance(const std::vector<double>& z, const std::vector<double>& r,
                        std::size_t begin, std::size_t end) {
  double e = 0.0, s = 0.0;
  for (std::size_t k = begin; k < end; ++k) {
    e += (z[k] - r[k]) * (z[k] - r[k]);
    s += r[k] * r[k];
  }
  constexpr double kFloor = 1e-300;
  return std::sqrt(std::max(e, kFloor) / std::max(s, kFloor));
}

void CheckSize(std::size_t size) {
  if (size < KalmanTuningMinimumSamples()) {
    throw std::invalid_argument(fmt::format(
        "the tuned Kalman filter and RTS smoother need at least {} samples, got {}",
        KalmanTuningMinimumSamples(), size));
  }
}

}  // namespace

double KalmanSetting::NoiseRatio() const {
  return std::pow(bandwidth, 2.0 * model_order + 2.0);
}

std::size_t KalmanTuningMinimumSamples() { return 2 * RtsSmootherMinimumSamples(4); }

double HeldOutResidual(std::span<const double> f, double tau, const std::vector<double>& value,
                       const std::vector<double>& first, const std::vector<double>& second,
                       std::size_t begin, std::size_t end) {
  double sum = 0.0;
  std::size_t count = 0;
  for (std::size_t j = begin; j + 1 < end && 2 * j + 1 < f.size(); ++j) {
    const double ahead = value[j] + tau * first[j] + 0.5 * tau * tau * second[j];
    const double behind = value[j + 1] - tau * first[j + 1] + 0.5 * tau * tau * second[j + 1];
    const double r = f[2 * j + 1] - 0.5 * (ahead + behind);
    sum += r * r;
    ++count;
  }
  return count > 0 ? std::sqrt(sum / static_cast<double>(count))
                   : std::numeric_limits<double>::infinity();
}

std::string RtsTuning::Describe() const {
  return fmt::format("rts-smoother model order {} bandwidth {:.3g} rad/sample (held-out "
                     "residual {:.3g} rad)",
                     setting.model_order, setting.bandwidth, residual);
}

RtsTuning TuneRtsSmoother(std::span<const double> samples, double sample_time_s,
                          RtsSmootherResult* estimates) {
  CheckSize(samples.size());
  std::vector<double> even;
  even.reserve(samples.size() / 2 + 1);
  for (std::size_t k = 0; k < samples.size(); k += 2) even.push_back(samples[k]);
  const std::size_t half_size = even.size();
  RtsTuning tuning;
  tuning.residual = std::numeric_limits<double>::infinity();
  auto evaluate = [&](const KalmanSetting& setting) {
    // The bandwidth per sample of the even samples (step 2τ) is twice the record's.
    const KalmanSetting half{setting.model_order, 2.0 * setting.bandwidth};
    const RtsSmootherResult e =
        RtsSmoothAtRatio(even, 2.0 * sample_time_s, half.model_order, half.NoiseRatio());
    const double r = HeldOutResidual(samples, sample_time_s, e.value, e.first, e.second,
                                     half_size / kEndDivisor, half_size - half_size / kEndDivisor);
    tuning.candidates.emplace_back(setting, r);
    if (r < tuning.residual) {
      tuning.residual = r;
      tuning.setting = setting;
    }
  };
  for (const KalmanSetting& s : CoarseGrid(kSmootherCoarseStep)) evaluate(s);
  // The coarse grid is every other octave: refine both model orders around the winner.
  for (double step : kSmootherRefinementSteps) {
    const KalmanSetting center = tuning.setting;
    for (int m : kModelOrders) {
      const auto [up, down] = Neighbours({m, center.bandwidth}, step);
      evaluate(up);
      evaluate(down);
    }
  }
  if (estimates != nullptr) {
    *estimates = RtsSmoothAtRatio(samples, sample_time_s, tuning.setting.model_order,
                                  tuning.setting.NoiseRatio());
  }
  return tuning;
}

std::string KalmanTuning::Describe() const {
  if (first.model_order == second.model_order && first.bandwidth == second.bandwidth) {
    return fmt::format("kalman model order {} bandwidth {:.3g} rad/sample (reference distances "
                       "{:.3g}, {:.3g})",
                       first.model_order, first.bandwidth, first_distance, second_distance);
  }
  return fmt::format(
      "kalman rates: model order {} bandwidth {:.3g}, accelerations: model order {} bandwidth "
      "{:.3g} rad/sample (reference distances {:.3g}, {:.3g})",
      first.model_order, first.bandwidth, second.model_order, second.bandwidth,
      first_distance, second_distance);
}

KalmanTuning TuneKalmanFilter(std::span<const double> samples, double sample_time_s,
                              RtsSmootherResult* estimates) {
  CheckSize(samples.size());
  RtsSmootherResult reference;
  TuneRtsSmoother(samples, sample_time_s, &reference);
  const std::size_t n = samples.size();
  const std::size_t begin = n / kEndDivisor, end = n - n / kEndDivisor;
  KalmanTuning tuning;
  tuning.first_distance = tuning.second_distance = std::numeric_limits<double>::infinity();
  RtsSmootherResult best_first;         // the rate winner's output so far
  std::vector<double> best_second;      // the acceleration winner's z2 so far
  auto evaluate = [&](const KalmanSetting& setting) {
    // Where both derivatives' winners coincide, their refinements name the same settings:
    // such a candidate is listed again, not run again (an equal score changes no winner).
    for (const KalmanCandidate& tried : tuning.candidates) {
      if (tried.setting.model_order == setting.model_order &&
          tried.setting.bandwidth == setting.bandwidth) {
        const KalmanCandidate again = tried;  // copied before the vector may grow
        tuning.candidates.push_back(again);
        return;
      }
    }
    RtsSmootherResult r =
        KalmanFilterAtRatio(samples, sample_time_s, setting.model_order, setting.NoiseRatio());
    const KalmanCandidate c{setting, RelativeDistance(r.first, reference.first, begin, end),
                            RelativeDistance(r.second, reference.second, begin, end)};
    tuning.candidates.push_back(c);
    const bool wins_first = c.first_distance < tuning.first_distance;
    if (c.second_distance < tuning.second_distance) {
      tuning.second = setting;
      tuning.second_distance = c.second_distance;
      best_second = wins_first ? r.second : std::move(r.second);
    }
    if (wins_first) {
      tuning.first = setting;
      tuning.first_distance = c.first_distance;
      best_first = std::move(r);
    }
  };
  for (const KalmanSetting& s : CoarseGrid(kFilterCoarseStep)) evaluate(s);
  // Refine around each derivative's coarse winner.
  for (double step : kFilterRefinementSteps) {
    for (const KalmanSetting center : {tuning.first, tuning.second}) {
      const auto [up, down] = Neighbours(center, step);
      evaluate(up);
      evaluate(down);
    }
  }
  if (estimates != nullptr) {
    *estimates = std::move(best_first);
    estimates->second = std::move(best_second);
  }
  return tuning;
}

}  // namespace hosmid
