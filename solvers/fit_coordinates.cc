#include "solvers/fit_coordinates.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>
#include <fmt/ranges.h>

namespace hosmid {

double MotionAmplitude(const FitRecord& record) {
  if (record.motion_scale_rad > 0.0) return record.motion_scale_rad;
  const OutputErrorData& data = *record.data;
  const std::size_t first = record.begin;
  double motion = 0.0;
  for (std::size_t j = first; j < record.End(); ++j) {
    motion = std::max({motion, std::abs(data.theta_measured[j] - data.theta_measured[first]),
                       std::abs(data.psi_measured[j] - data.psi_measured[first])});
  }
  return motion > 0.0 ? motion : kStillMotionScaleRad;
}

// The fitted delay's default box, sample times.
constexpr double kMaxDelaySamples = 10.0;

void ApplyFixedAndBounds(const OutputErrorFitOptions& options, StartPoint* s) {
  const Coordinates& c = s->coordinates;
  const int state = c.layout.initial_state_offset();
  for (const std::string& name : options.fixed) {
    const int i = c.Column(name);
    if (i < 0 || i >= state) {
      throw std::invalid_argument(fmt::format("cannot fix '{}': not a fitted parameter (fitted: {})", name,
                                              fmt::join(c.names.begin(), c.names.begin() + state, ", ")));
    }
    s->fixed.push_back(i);
  }
  if (!options.extensions.springs) {
    for (const char* spring : {"k1", "k3"}) s->fixed.push_back(c.Column(spring));
  }
  std::sort(s->fixed.begin(), s->fixed.end());
  s->fixed.erase(std::unique(s->fixed.begin(), s->fixed.end()), s->fixed.end());
  // Every parameter may be fixed: x(t_0) is still fitted (validation, estimators/validation.h).
  for (int i = 0; i < state; ++i) {
    if (c.nonnegative[static_cast<std::size_t>(i)]) s->lower.emplace_back(i, 0.0);
    // The delay within ±kMaxDelaySamples sample times unless bounded otherwise (a logger's
    // or an amplifier's shift is a few samples; beyond, the fit has wandered off to
    // another alignment of the torques with the record). Its z is in sample times.
    const std::string& name = c.names[static_cast<std::size_t>(i)];
    if (ParameterInfoOf(name).scale == ParameterScale::kDelay && !options.bounds.count(name)) {
      s->lower.emplace_back(i, -kMaxDelaySamples);
      s->upper.emplace_back(i, kMaxDelaySamples);
    }
  }
  for (const auto& [name, bound] : options.bounds) {
    const int i = c.Column(name);
    if (i < 0 || i >= state) {
      throw std::invalid_argument(fmt::format("cannot bound '{}': not a fitted parameter", name));
    }
    const auto [lo, hi] = bound;
    if (!(lo < hi) || std::isnan(lo) || std::isnan(hi)) {
      throw std::invalid_argument(fmt::format("bound of '{}' must have lower < upper, got {}:{}", name, lo, hi));
    }
    if (c.IsLogarithmic(i) && !(lo > 0.0) && std::isfinite(lo)) {
      throw std::invalid_argument(fmt::format("bound of '{}' must be positive, got lower {}", name, lo));
    }
    auto to_z = [&](double q) { return c.IsLogarithmic(i) ? std::log(q) : q / c.scale[i]; };
    if (std::isfinite(lo)) s->lower.emplace_back(i, to_z(lo));
    if (std::isfinite(hi)) s->upper.emplace_back(i, to_z(hi));
  }
  // The start inside the box (a bound the equation-error start violates).
  for (const auto& [i, zl] : s->lower) s->z[i] = std::max(s->z[i], zl);
  for (const auto& [i, zu] : s->upper) s->z[i] = std::min(s->z[i], zu);
}

StartPoint MakeStartPoint(const FitRecord& record, const Parameters& start, const OutputErrorFitOptions& options) {
  const OutputErrorData& data = *record.data;
  StartPoint s;
  Coordinates& coordinates = s.coordinates;
  coordinates.layout.with_inertia_difference = options.estimate_inertia_difference;
  coordinates.layout.with_initial_state = true;
  coordinates.layout.inertia_difference_is_Jy = true;
  coordinates.layout.extensions = options.extensions;
  coordinates.layout.with_disturbance = options.noise_model == NoiseModel::kProcess;
  coordinates.names = coordinates.layout.ColumnNames();
  const double sample_time_s =
      (data.t[record.End() - 1] - data.t[record.begin]) / static_cast<double>(record.size() - 1);
  Parameters& p0 = s.parameters;
  // What the start does not give: the lag a quarter sample, the saturation limits the
  // largest commands (nothing clipped; the estimator scans for a better start,
  // estimators/output_error.cc).
  StructureDefaults defaults = FitStartDefaults(data);
  defaults.actuator_lag_s = kDefaultLagStartSamples * sample_time_s;
  p0 = WithStructure(start, options.extensions, defaults);
  if (p0.actuator_lag && !(*p0.actuator_lag > 0.0)) *p0.actuator_lag = kDefaultLagStartSamples * sample_time_s;
  double* k[4] = {&p0.k1, &p0.k2, &p0.k3, &p0.k4};
  double k_max = 0.0;
  for (double* v : k) k_max = std::max(k_max, std::abs(*v));
  const double k_floor = k_max > 0.0 ? kSpringFloorFraction * k_max : kSpringFloorFraction * p0.h;
  const int m = coordinates.size();
  coordinates.scale = Eigen::VectorXd::Ones(m);
  coordinates.logarithmic.assign(static_cast<std::size_t>(m), false);
  coordinates.nonnegative.assign(static_cast<std::size_t>(m), false);
  double k_mean = 0.0;
  const char* k_names[4] = {"k1", "k2", "k3", "k4"};
  for (int i = 0; i < 4; ++i) {
    // Held values (fixed, or k1 = k3 = 0 without springs) stay as given, 0 included; fitted
    // negative ones (an equation-error start) start at the floor (the bound z ≥ 0), 0 or more
    // as given: a fit's k at its bound 0, lifted, moved a warm start off its optimum (a
    // spring of 1 % of k4 on Quanser NR002's spring-free pitch: 21 × the fit's residual RMS).
    // The scale is at least the floor.
    const bool held = std::find(options.fixed.begin(), options.fixed.end(), k_names[i]) != options.fixed.end() ||
                      (!options.extensions.springs && (i == 0 || i == 2));
    if (!options.extensions.springs && (i == 0 || i == 2)) *k[i] = 0.0;
    if (!held && !(*k[i] >= 0.0)) *k[i] = k_floor;
    coordinates.scale[3 + i] = std::max(std::abs(*k[i]), k_floor);
    coordinates.nonnegative[static_cast<std::size_t>(3 + i)] = true;
    k_mean += 0.25 * coordinates.scale[3 + i];
  }
  const double motion = MotionAmplitude(record);
  // The seven and D: logarithmic where the table says so (h, Jy, Jz, D); k1..k4 above.
  for (int i = 0; i < coordinates.layout.extension_offset(); ++i) {
    if (ParameterInfoOf(coordinates.names[static_cast<std::size_t>(i)]).scale == ParameterScale::kLogarithmic) {
      coordinates.logarithmic[static_cast<std::size_t>(i)] = true;
    }
  }
  for (int i = coordinates.layout.extension_offset(); i < coordinates.layout.initial_state_offset(); ++i) {
    const ParameterInfo& info = ParameterInfoOf(coordinates.names[static_cast<std::size_t>(i)]);
    const double value = std::abs(*FindParameter(p0, info.name));
    switch (info.scale) {
      case ParameterScale::kLogarithmic:
        coordinates.logarithmic[static_cast<std::size_t>(i)] = true;
        break;
      case ParameterScale::kAngle:
        coordinates.scale[i] = std::max(value, motion);
        break;
      case ParameterScale::kDelay:
        coordinates.scale[i] = sample_time_s;
        break;
      case ParameterScale::kTorque:
      case ParameterScale::kNonnegativeTorque:
      case ParameterScale::kSpring:
        coordinates.scale[i] = std::max(value, k_mean * motion);
        coordinates.nonnegative[static_cast<std::size_t>(i)] = info.scale != ParameterScale::kTorque;
        break;
    }
  }
  const double nutation = p0.h / std::sqrt(p0.Jy * p0.Jz);
  coordinates.scale.segment<4>(coordinates.layout.initial_state_offset()) << motion, motion * nutation, motion,
      motion * nutation;
  for (int i = 0; coordinates.layout.with_disturbance && i < kDisturbanceSize; ++i) {
    coordinates.logarithmic[static_cast<std::size_t>(coordinates.layout.predictor_offset() + i)] = true;
  }
  if (options.estimate_inertia_difference && !(p0.inertia_difference() > 0.0)) p0.D = p0.Jy;
  if (!options.estimate_inertia_difference) p0.D.reset();
  coordinates.base = ToModel(p0);
  s.z = coordinates.ToZ(p0, record.start_state,
                        options.disturbance.value_or(DefaultDisturbanceStart(coordinates.base, sample_time_s)));
  ApplyFixedAndBounds(options, &s);
  return s;
}

}  // namespace hosmid
