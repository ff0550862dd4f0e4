#include "core/differentiate_recording.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace hosmid {

bool HasTorqueSteps(const Recording& recording) {
  for (const std::vector<double>* torque : {&recording.tau1, &recording.tau2}) {
    const std::vector<double>& u = *torque;
    if (u.size() < 3) continue;
    double largest = 0.0, sum = 0.0;
    for (std::size_t k = 0; k + 1 < u.size(); ++k) {
      const double step = std::abs(u[k + 1] - u[k]);
      largest = std::max(largest, step);
      sum += step * step;
    }
    const double rms = std::sqrt(sum / static_cast<double>(u.size() - 1));
    if (largest > kTorqueStepRatio * rms) return true;
  }
  return false;
}

DifferentiatedDataset DifferentiateRecording(const Recording& recording,
                                             const DifferentiatorOptions& requested) {
  recording.Validate();
  DifferentiatorOptions options = requested;
  const bool steps_disable_profile =
      options.lipschitz_profile == LipschitzProfileUse::kAuto && std::isnan(options.lipschitz) &&
      IsHosmDifferentiator(options.name) && HasTorqueSteps(recording);
  if (steps_disable_profile) options.lipschitz_profile = LipschitzProfileUse::kOff;
  const std::unique_ptr<Differentiator> differentiator = MakeDifferentiator(options);
  const double tau = recording.sample_time_s();
  const DerivativeEstimates theta = differentiator->Differentiate(recording.theta, tau);
  const DerivativeEstimates psi = differentiator->Differentiate(recording.psi, tau);
  const std::size_t n = recording.size();
  DifferentiatedDataset d;
  d.t = recording.t;
  d.x.resize(n);
  d.acceleration.resize(n);
  d.torque.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    d.x[k] = State4d(theta.value[k], theta.first[k], psi.value[k], psi.first[k]);
    d.acceleration[k] = Eigen::Vector2d(theta.second[k], psi.second[k]);
    d.torque[k] = Eigen::Vector2d(recording.tau1[k], recording.tau2[k]);
  }
  d.theta_measured = recording.theta;
  d.psi_measured = recording.psi;
  d.valid_begin = std::max({theta.valid_begin, psi.valid_begin, FirstIndexAfter(d.t, options.skip_s)});
  d.valid_end = std::min(theta.valid_end, psi.valid_end);
  if (d.valid_end <= d.valid_begin) d.valid_begin = d.valid_end = 0;
  d.differentiator = differentiator->Describe();
  if (!std::isnan(theta.lipschitz)) {
    // A time-varying L is shown as its range, largest … smallest.
    auto describe = [](const DerivativeEstimates& e) {
      if (e.lipschitz_profile.empty()) return fmt::format("{:.4g}", e.lipschitz);
      const auto [low, high] =
          std::minmax_element(e.lipschitz_profile.begin(), e.lipschitz_profile.end());
      return fmt::format("{:.4g}..{:.4g} varying", *high, *low);
    };
    d.differentiator += fmt::format(" (L theta {}, psi {})", describe(theta), describe(psi));
  }
  if (steps_disable_profile) d.differentiator += " (profile off: step torques)";
  if (theta.half_width > 0) {
    d.differentiator += fmt::format(" (window {} theta, {} psi)", 2 * theta.half_width + 1,
                                    2 * psi.half_width + 1);
  }
  d.Validate();
  return d;
}

DifferentiatorOptions DefaultIdentifyDifferentiatorOptions() {
  DifferentiatorOptions d;
  d.order = 4;
  d.mode = DifferentiationMode::kForwardBackward;
  return d;
}

}  // namespace hosmid
