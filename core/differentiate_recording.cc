#include "core/differentiate_recording.h"

#include <algorithm>
#include <cmath>
#include <limits>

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

DifferentiatorOptions ResolveAutomaticOrder(const Recording& recording,
                                            const DifferentiatorOptions& options,
                                            OrderChoice* choice) {
  DifferentiatorOptions resolved = options;
  if (!IsHosmDifferentiator(options.name) || options.order != kAutomaticOrder) return resolved;
  const OrderChoice made = ChooseHosmOrder({recording.theta, recording.psi},
                                           recording.sample_time_s());
  resolved.order = made.order;
  if (choice != nullptr) *choice = made;
  return resolved;
}

namespace {

// ChooseOfflineDifferentiator scores the middle of the record: 10 % excluded at each end.
constexpr std::size_t kOfflineScoreEndDivisor = 10;

// RMS of the held-out prediction of the odd samples of f from `options` run on its even
// samples (ChooseOfflineDifferentiator).
double HeldOutResidual(const DifferentiatorOptions& options, const std::vector<double>& f,
                       double tau) {
  std::vector<double> even;
  even.reserve(f.size() / 2 + 1);
  for (std::size_t k = 0; k < f.size(); k += 2) even.push_back(f[k]);
  const DerivativeEstimates e = MakeDifferentiator(options)->Differentiate(even, 2.0 * tau);
  const std::size_t m = even.size();
  const std::size_t begin = std::max<std::size_t>(e.valid_begin, m / kOfflineScoreEndDivisor);
  const std::size_t end = std::min(e.valid_end, m - m / kOfflineScoreEndDivisor);
  double sum = 0.0;
  std::size_t count = 0;
  for (std::size_t j = begin; j + 1 < end && 2 * j + 1 < f.size(); ++j) {
    const double ahead = e.value[j] + tau * e.first[j] + 0.5 * tau * tau * e.second[j];
    const double behind =
        e.value[j + 1] - tau * e.first[j + 1] + 0.5 * tau * tau * e.second[j + 1];
    const double r = f[2 * j + 1] - 0.5 * (ahead + behind);
    sum += r * r;
    ++count;
  }
  return count > 0 ? std::sqrt(sum / static_cast<double>(count))
                   : std::numeric_limits<double>::infinity();
}

}  // namespace

std::string OfflineChoice::Describe() const {
  std::vector<std::string> parts;
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    parts.push_back(fmt::format("{}: {:.3g}", candidates[c], residuals[c]));
  }
  return fmt::format("offline: {} chosen by the held-out prediction residual, rad ({})",
                     candidates[chosen_index], fmt::join(parts, "; "));
}

OfflineChoice ChooseOfflineDifferentiator(const Recording& recording,
                                          const DifferentiatorOptions& options) {
  recording.Validate();
  std::vector<DifferentiatorOptions> candidates;
  DifferentiatorOptions hosm = options;
  if (!IsHosmDifferentiator(hosm.name)) hosm.name = "levant";
  hosm.mode = DifferentiationMode::kForwardBackward;
  OrderChoice order_choice;
  hosm = ResolveAutomaticOrder(recording, hosm, &order_choice);
  candidates.push_back(hosm);
  DifferentiatorOptions sg = options;
  sg.name = "savitzky-golay";
  sg.mode = DifferentiationMode::kCausal;
  sg.savitzky_golay_window = 0;
  candidates.push_back(sg);
  DifferentiatorOptions rts = options;
  rts.name = "rts-smoother";
  rts.mode = DifferentiationMode::kCausal;
  rts.order = kDefaultRtsModelOrder;
  candidates.push_back(rts);
  OfflineChoice choice;
  choice.order_choice = order_choice;
  const double tau = recording.sample_time_s();
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    const double r = HeldOutResidual(candidates[c], recording.theta, tau) *
                     HeldOutResidual(candidates[c], recording.psi, tau);
    choice.candidates.push_back(MakeDifferentiator(candidates[c])->Describe());
    choice.residuals.push_back(std::sqrt(r));
    if (r < best) {
      best = r;
      choice.chosen_index = c;
    }
  }
  choice.chosen = candidates[choice.chosen_index];
  return choice;
}

DifferentiatedDataset DifferentiateRecording(const Recording& recording,
                                             const DifferentiatorOptions& requested,
                                             OrderChoice* order_choice,
                                             OfflineChoice* offline_choice) {
  recording.Validate();
  requested.Validate();
  OfflineChoice offline;
  const bool is_offline = requested.mode == DifferentiationMode::kOffline;
  if (is_offline) offline = ChooseOfflineDifferentiator(recording, requested);
  OrderChoice choice = offline.order_choice;
  DifferentiatorOptions options =
      is_offline ? offline.chosen : ResolveAutomaticOrder(recording, requested, &choice);
  const bool automatic_order = IsHosmDifferentiator(options.name) &&
                               requested.order == kAutomaticOrder && !choice.predictions.empty();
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
  if (automatic_order) {
    d.differentiator += " (" + choice.Describe() + ")";
    if (order_choice != nullptr) *order_choice = choice;
  }
  if (is_offline) {
    d.differentiator += " (" + offline.Describe() + ")";
    if (offline_choice != nullptr) *offline_choice = offline;
  }
  if (theta.half_width > 0) {
    d.differentiator += fmt::format(" (window {} theta, {} psi)", 2 * theta.half_width + 1,
                                    2 * psi.half_width + 1);
  }
  d.Validate();
  return d;
}

DifferentiatorOptions DefaultIdentifyDifferentiatorOptions() {
  DifferentiatorOptions d;
  d.order = kAutomaticOrder;
  d.mode = DifferentiationMode::kOffline;
  return d;
}

DifferentiatorOptions WithExplicitDifferentiatorChoice(DifferentiatorOptions options,
                                                       bool name_or_order_given, bool mode_given) {
  if (!name_or_order_given || mode_given || options.mode != DifferentiationMode::kOffline) {
    return options;
  }
  options.mode = IsHosmDifferentiator(options.name) ? DifferentiationMode::kForwardBackward
                                                    : DifferentiationMode::kCausal;
  return options;
}

}  // namespace hosmid
