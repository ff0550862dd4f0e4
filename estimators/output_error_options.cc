// OutputErrorEstimator's options: their checks (OutputErrorEstimator::Options::IsValid)
// and the rules about parameters that the estimator and its model selection share.

#include <algorithm>
#include <cmath>
#include <exception>
#include <optional>
#include <stdexcept>
#include <string>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "core/model_structure.h"
#include "estimators/output_error.h"

namespace hosmid {

bool IsIndistinguishableFromZero(double value, double standard_error) {
  return std::isfinite(standard_error) && std::abs(value) <= kZeroStandardErrors * standard_error;
}

std::string WhyTheRecordCannotSupportTheModel(const OutputErrorData& data) {
  constexpr double kLargeFraction = 0.5;     // of the channel's largest |command|
  constexpr double kMaxLargeShare = 0.25;    // of the samples
  constexpr double kMaxReversalShare = 0.10;  // of the intervals
  const std::size_t n = data.size();
  if (n < 2) return "";
  for (int c = 0; c < 2; ++c) {
    double peak = 0.0;
    for (const Eigen::Vector2d& u : data.torque) peak = std::max(peak, std::abs(u[c]));
    if (!(peak > 0.0)) continue;
    auto large = [&](std::size_t k) { return std::abs(data.torque[k][c]) >= kLargeFraction * peak; };
    std::size_t large_samples = 0, reversals = 0;
    for (std::size_t k = 0; k < n; ++k) {
      if (large(k)) ++large_samples;
      if (k > 0 && large(k) && large(k - 1) && data.torque[k][c] * data.torque[k - 1][c] < 0.0) ++reversals;
    }
    const double share = static_cast<double>(large_samples) / static_cast<double>(n);
    const double reversal_share = static_cast<double>(reversals) / static_cast<double>(n - 1);
    if (share > kMaxLargeShare && reversal_share > kMaxReversalShare) {
      return fmt::format(
          "the tau{} command is beyond half its largest value (±{:.4g}) in {:.0f} % of the samples and reverses "
          "sign between two such samples in {:.0f} % of the intervals (a loop chattering at the sample rate): the "
          "torque the actuator applies within the samples is not in the record",
          c + 1, peak, 100.0 * share, 100.0 * reversal_share);
    }
  }
  return "";
}

std::optional<double> ParseSegments(const std::string& segments) {
  if (segments == "auto") return std::nullopt;
  if (segments == "off") return 0.0;
  std::size_t used = 0;
  double seconds = std::nan("");
  try {
    seconds = std::stod(segments, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != segments.size() || !(seconds > 0.0) || !std::isfinite(seconds)) {
    throw std::invalid_argument(
        fmt::format("segments must be auto, off or a length in seconds > 0, got '{}'", segments));
  }
  return seconds;
}

std::optional<NoiseModel> ParseNoiseModel(const std::string& noise_model) {
  if (noise_model == "auto") return std::nullopt;
  if (noise_model == "output") return NoiseModel::kOutput;
  if (noise_model == "process") return NoiseModel::kProcess;
  throw std::invalid_argument(fmt::format("noise_model must be output, process or auto, got '{}'", noise_model));
}

const char* NoiseModelName(NoiseModel noise_model) {
  return noise_model == NoiseModel::kProcess ? "process" : "output";
}

double SegmentLength(const std::string& segments, bool marginally_stable, double duration_s) {
  if (const std::optional<double> given = ParseSegments(segments)) return *given;
  return marginally_stable && duration_s >= kAutoSegmentMinCount * kAutoSegmentS ? kAutoSegmentS : 0.0;
}

bool HasNoSprings(const ModelStructure& structure, const std::map<std::string, double>& fixed) {
  auto held_at_zero = [&](const char* name) {
    const auto it = fixed.find(name);
    return it != fixed.end() && it->second == 0.0;
  };
  return !structure.springs || (held_at_zero("k1") && held_at_zero("k3"));
}

bool GainsIdentifiable(const std::map<std::string, double>& fixed) {
  return fixed.count("h") != 0 || fixed.count("tau1_gain") != 0 || fixed.count("tau2_gain") != 0;
}

bool OutputErrorEstimator::Options::IsValid(std::string* why) const {
  auto fail = [why](const std::string& m) {
    if (why != nullptr) *why = m;
    return false;
  };
  std::string nested;
  if (!fit.IsValid(&nested)) return fail("fit." + nested);
  if (!global.IsValid(&nested)) return fail("global." + nested);
  if (direct_fit_max_iterations < 1) {
    return fail(fmt::format("direct_fit_max_iterations must be >= 1, got {}", direct_fit_max_iterations));
  }
  if (!(inertia_restart_horizon_s > 0.0)) {
    return fail(fmt::format("inertia_restart_horizon_s must be > 0, got {}", inertia_restart_horizon_s));
  }
  if (!(max_start_residual_ratio > 0.0)) {
    return fail(fmt::format("max_start_residual_ratio must be > 0, got {}", max_start_residual_ratio));
  }
  if (!(max_residual_to_noise_ratio > 1.0)) {
    return fail(fmt::format("max_residual_to_noise_ratio must be > 1, got {}",
                            max_residual_to_noise_ratio));
  }
  if (!(max_relative_standard_error > 0.0)) {
    return fail(fmt::format("max_relative_standard_error must be > 0, got {}",
                            max_relative_standard_error));
  }
  const ParameterVector lo = ToVector(global_lower);
  const ParameterVector hi = ToVector(global_upper);
  for (int i = 0; i < 7; ++i) {
    if (!(lo[i] > 0.0 && hi[i] > lo[i] && std::isfinite(hi[i]))) {
      return fail(fmt::format("global search bounds of {} must satisfy 0 < lower < upper < inf, got [{}, {}]",
                              kParameterNames[i], lo[i], hi[i]));
    }
  }
  if (!(global_search_duration_s > 0.0)) {
    return fail(fmt::format("global_search_duration_s must be > 0, got {}", global_search_duration_s));
  }
  if (global_search_substeps < 1 || global_search_substeps > kMaxOutputErrorSubsteps) {
    return fail(fmt::format("global_search_substeps must be in [1, {}], got {}", kMaxOutputErrorSubsteps,
                            global_search_substeps));
  }
  if (model != "auto") {
    try {
      ModelStructure::Parse(model);
    } catch (const std::invalid_argument& e) {
      return fail(fmt::format("model: {}", e.what()));
    }
  }
  if (!(nominal_residual_ratio >= 1.0)) {
    return fail(fmt::format("nominal_residual_ratio must be >= 1, got {}", nominal_residual_ratio));
  }
  if (!(min_bic_decrease >= 0.0)) return fail(fmt::format("min_bic_decrease must be >= 0, got {}", min_bic_decrease));
  try {
    ParseSegments(segments);
    ParseNoiseModel(noise_model);
  } catch (const std::invalid_argument& e) {
    return fail(e.what());
  }
  if (!(outlier_threshold > 3.0)) return fail(fmt::format("outlier_threshold must be > 3, got {}", outlier_threshold));
  if (model != "auto" && ModelStructure::Parse(model).Has(ModelExtension::kGain) && !GainsIdentifiable(fixed)) {
    return fail("model 'gain': only gain/h is identifiable, so h or one gain must be fixed (e.g. --fix "
                "h=VALUE from the rotor's speed and inertia, or --fix tau1_gain=1)");
  }
  if (model != "auto") {
    // An explicit structure: a fixed or bounded extension parameter must belong to it.
    const std::vector<std::string_view> names = ModelStructure::Parse(model).ParameterNames();
    auto belongs = [&](const std::string& name) {
      const ParameterInfo* info = FindParameterInfo(name);
      return info != nullptr && (info->kind != ParameterKind::kExtension ||
                                 std::find(names.begin(), names.end(), name) != names.end());
    };
    for (const auto& [name, value] : fixed) {
      if (!belongs(name)) return fail(fmt::format("cannot fix '{}': model '{}' does not include it", name, model));
    }
    for (const auto& [name, bound] : fit.bounds) {
      if (!belongs(name)) return fail(fmt::format("cannot bound '{}': model '{}' does not include it", name, model));
    }
  }
  for (const auto& [name, value] : fixed) {
    if (FindParameterInfo(name) == nullptr) {
      return fail(fmt::format("cannot fix '{}': not a parameter (known: {})", name, fmt::join(kAllParameterNames, ", ")));
    }
    if (!std::isfinite(value)) return fail(fmt::format("fixed value of '{}' is not finite", name));
  }
  return true;
}

}  // namespace hosmid
