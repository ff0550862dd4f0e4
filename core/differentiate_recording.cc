#include "core/differentiate_recording.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>
#include <variant>

#include <fmt/format.h>

#include "core/kalman_tuning.h"
#include "core/parallel.h"
#include "core/rts_smoother.h"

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
  if (!IsHosm(options.kind) || !std::holds_alternative<AutomaticOrder>(options.order)) {
    return resolved;
  }
  const OrderChoice made = ChooseHosmOrder({recording.theta, recording.psi},
                                           recording.sample_time_s());
  resolved.order = FixedOrder{made.order};
  if (choice != nullptr) *choice = made;
  return resolved;
}

namespace {

// ChooseOfflineDifferentiator scores the middle of the record: 10 % excluded at each end.
constexpr std::size_t kOfflineScoreEndDivisor = 10;

// RMS of the held-out prediction of the odd samples of f from `options` run on its even
// samples (ChooseOfflineDifferentiator; HeldOutResidual, core/kalman_tuning.h).
double HeldOutResidualOf(const DifferentiatorSetting& setting, const std::vector<double>& f,
                         double tau) {
  std::vector<double> even;
  even.reserve(f.size() / 2 + 1);
  for (std::size_t k = 0; k < f.size(); k += 2) even.push_back(f[k]);
  const DerivativeEstimates e = MakeDifferentiator(setting)->Differentiate(even, 2.0 * tau);
  const std::size_t m = even.size();
  return HeldOutResidual(f, tau, e.value, e.first, e.second,
                         std::max<std::size_t>(e.valid_begin, m / kOfflineScoreEndDivisor),
                         std::min(e.valid_end, m - m / kOfflineScoreEndDivisor));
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
  std::vector<DifferentiatorSetting> candidates;
  DifferentiatorOptions hosm = options;
  if (!IsHosm(hosm.kind)) hosm.kind = DifferentiatorKind::kLevant;
  hosm.mode = DifferentiationMode::kForwardBackward;
  OrderChoice order_choice;
  candidates.push_back(SettingOf(ResolveAutomaticOrder(recording, hosm, &order_choice)));
  candidates.push_back(SavitzkyGolayOptions{
      .window = 0, .polynomial_order = options.savitzky_golay.polynomial_order});
  // Tuned by the held-out residual (TuneRtsSmoother).
  candidates.push_back(RtsSmootherOptions{std::nullopt, options.process_noise_factor});
  OfflineChoice choice;
  choice.order_choice = order_choice;
  const double tau = recording.sample_time_s();
  double best = std::numeric_limits<double>::infinity();
  // (candidate, channel) pairs scored side by side: 2c theta, 2c + 1 psi.
  std::vector<double> held_out(2 * candidates.size());
  ParallelFor(held_out.size(), [&](std::size_t i) {
    held_out[i] = HeldOutResidualOf(candidates[i / 2], i % 2 == 0 ? recording.theta : recording.psi, tau);
  });
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    const double r = held_out[2 * c] * held_out[2 * c + 1];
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

namespace {

// The HOSM settings of a levant, filtering or auto setting; nullptr for the others.
HosmOptions* HosmOf(DifferentiatorSetting& setting) {
  if (auto* s = std::get_if<LevantOptions>(&setting)) return &s->hosm;
  if (auto* s = std::get_if<FilteringOptions>(&setting)) return &s->hosm;
  if (auto* s = std::get_if<AutoOptions>(&setting)) return &s->levant;
  return nullptr;
}

// The HOSM settings of `setting` whose time-varying L DifferentiateRecording turns off on
// this record: the automatic profile of a HOSM (or auto's levant branch) under step
// torques (HasTorqueSteps); nullptr when there are none.
HosmOptions* StepsDisableProfile(DifferentiatorSetting& setting, const Recording& recording) {
  HosmOptions* hosm = HosmOf(setting);
  if (hosm == nullptr || hosm->lipschitz_profile != LipschitzProfileUse::kAuto ||
      !std::isnan(hosm->lipschitz) || !HasTorqueSteps(recording)) {
    return nullptr;
  }
  return hosm;
}

// Order best scores over whole blocks of the record (1/kReferenceBlocks each, or 10 samples
// for short records) outside the first and last 10 % (the smoother's ends, as for mode
// offline).
constexpr std::size_t kReferenceBlocks = 100;
constexpr std::size_t kReferenceEndDivisor = 10;

// Σ (z_k − r_k)² and Σ r_k² per block, for z1 and z2 of one channel.
struct BlockSums {
  std::vector<double> error1, error2, reference1, reference2;
};

BlockSums SumByBlock(const DerivativeEstimates& z, const RtsSmootherResult& r,
                     std::size_t block) {
  const std::size_t blocks = z.size() / block;
  BlockSums s{std::vector<double>(blocks), std::vector<double>(blocks),
              std::vector<double>(blocks), std::vector<double>(blocks)};
  for (std::size_t b = 0; b < blocks; ++b) {
    for (std::size_t k = b * block; k < (b + 1) * block; ++k) {
      const double d1 = z.first[k] - r.first[k];
      const double d2 = z.second[k] - r.second[k];
      s.error1[b] += d1 * d1;
      s.error2[b] += d2 * d2;
      s.reference1[b] += r.first[k] * r.first[k];
      s.reference2[b] += r.second[k] * r.second[k];
    }
  }
  return s;
}

// log of RMS(z − r) / RMS(r) over blocks [first, last), floored (an exact match).
double LogRelativeDistance(const std::vector<double>& error, const std::vector<double>& reference,
                           std::size_t first, std::size_t last) {
  double e = 0.0, r = 0.0;
  for (std::size_t b = first; b < last; ++b) {
    e += error[b];
    r += reference[b];
  }
  constexpr double kFloor = 1e-300;
  return 0.5 * (std::log(std::max(e, kFloor)) - std::log(std::max(r, kFloor)));
}

std::string CandidateLabel(const DifferentiatorSetting& setting) {
  if (const auto* s = std::get_if<FilteringOptions>(&setting)) {
    return fmt::format("filtering {}+{}", s->order, s->filtering_order);
  }
  if (const auto* s = std::get_if<KalmanOptions>(&setting)) {
    if (!s->model_order) return "kalman tuned";
    return fmt::format("kalman {} q x{:g}", *s->model_order, s->process_noise_factor);
  }
  const std::optional<int> order = OrderOf(setting);
  return fmt::format("{} {}", ToString(KindOf(setting)), order ? std::to_string(*order) : "");
}

// Order best's candidates for `options` (levant or filtering, causal or forward-backward),
// the step-torque rule applied (StepsDisableProfile); the invalid ones (beyond the gain
// set's orders) are left out.
std::vector<DifferentiatorSetting> ReferenceCandidates(const DifferentiatorOptions& options,
                                                       const Recording& recording) {
  const HosmDirection direction = options.mode == DifferentiationMode::kForwardBackward
                                      ? HosmDirection::kForwardBackward
                                      : HosmDirection::kCausal;
  std::vector<DifferentiatorSetting> candidates;
  auto add = [&](DifferentiatorSetting c) {
    if (HosmOptions* h = StepsDisableProfile(c, recording)) {
      h->lipschitz_profile = LipschitzProfileUse::kOff;
    }
    std::string why;
    if (IsValid(c, &why)) candidates.push_back(std::move(c));
  };
  if (options.kind == DifferentiatorKind::kLevant) {
    for (int n = kLowestAutomaticOrder; n <= kHighestAutomaticOrder; ++n) {
      add(LevantOptions{n, direction, options.hosm});
    }
    for (const auto& [n, nf] : {std::pair{2, 1}, {3, 1}, {4, 1}, {2, 2}, {3, 2}}) {
      add(FilteringOptions{n, nf, direction, options.hosm});
    }
    // The causal Kalman filter tuned to each channel (TuneKalmanFilter: model order 3 or 4
    // and its bandwidth by the same reference; mode causal only: forward-backward is not
    // defined for it).
    if (direction == HosmDirection::kCausal) add(KalmanOptions{});
  } else {
    for (int n = kLowestAutomaticOrder; n <= kHighestAutomaticOrder; ++n) {
      add(FilteringOptions{n, options.filtering_order, direction, options.hosm});
    }
  }
  return candidates;
}

}  // namespace

std::string ReferenceChoice::Describe() const {
  std::vector<std::string> parts;
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    parts.push_back(fmt::format("{} {:.3g}", candidates[c], scores[c]));
  }
  return fmt::format("best: {} chosen by the distance to the RTS-smoothed derivatives ({})",
                     candidates[chosen_index], fmt::join(parts, ", "));
}

ReferenceChoice ChooseHosmByReference(const Recording& recording,
                                      const DifferentiatorOptions& options,
                                      DerivativeEstimates* theta, DerivativeEstimates* psi) {
  recording.Validate();
  options.Validate();
  if (!IsHosm(options.kind)) {
    throw std::invalid_argument(fmt::format(
        "order best chooses among HOSM settings (levant, filtering) and Kalman filters, not {}",
        ToString(options.kind)));
  }
  if (options.mode == DifferentiationMode::kOffline) {
    throw std::invalid_argument("order best needs mode causal or forward-backward");
  }
  std::vector<DifferentiatorSetting> candidates = ReferenceCandidates(options, recording);
  if (candidates.empty()) {
    throw std::invalid_argument(fmt::format(
        "order best: no HOSM setting of orders {} to {} is valid with filtering order {} and "
        "gain set {}", kLowestAutomaticOrder, kHighestAutomaticOrder, options.filtering_order,
        ToString(options.hosm.gain_set)));
  }
  const double tau = recording.sample_time_s();
  // The winner's estimates, computed once more (keeping every candidate's estimates would
  // cost 6N doubles each).
  auto winner = [&](const ReferenceChoice& choice) {
    if (theta == nullptr && psi == nullptr) return choice;
    const std::unique_ptr<Differentiator> d = MakeDifferentiator(choice.chosen);
    if (theta != nullptr) *theta = d->Differentiate(recording.theta, tau);
    if (psi != nullptr) *psi = d->Differentiate(recording.psi, tau);
    return choice;
  };
  // A record whose noise is below the sampling floor of the automatic order: the
  // reference (a smoother) is then less accurate than the candidates it would rank, so the
  // floor's own choice stands (order 5 on the noiseless multisine).
  const OrderChoice automatic = ChooseHosmOrder({recording.theta, recording.psi}, tau);
  if (automatic.AtSamplingFloor()) {
    ReferenceChoice choice;
    choice.chosen = candidates.front();
    if (auto* levant = std::get_if<LevantOptions>(&choice.chosen)) levant->order = automatic.order;
    if (auto* filtering = std::get_if<FilteringOptions>(&choice.chosen)) {
      filtering->order = automatic.order;
      std::string why;
      if (!filtering->IsValid(&why)) {  // n + n_f beyond the gains
        choice.chosen = LevantOptions{automatic.order, filtering->direction, filtering->hosm};
      }
    }
    choice.candidates = {CandidateLabel(choice.chosen) + " (noise below the sampling floor: "
                         "the automatic order)"};
    choice.candidate_options = {choice.chosen};
    choice.scores = {std::nan("")};
    return winner(choice);
  }
  const std::size_t n = recording.size();
  if (n < KalmanTuningMinimumSamples()) {
    throw std::invalid_argument(fmt::format(
        "order best needs at least {} samples for its reference (the tuned RTS smoother), got {}",
        KalmanTuningMinimumSamples(), n));
  }
  RtsSmootherResult reference[2];
  TuneRtsSmoother(recording.theta, tau, &reference[0]);
  TuneRtsSmoother(recording.psi, tau, &reference[1]);
  const std::size_t block = std::max<std::size_t>(n / kReferenceBlocks, 10);
  const std::size_t blocks = n / block;
  // The scored blocks: the middle 80 %. A candidate whose valid window (both channels)
  // does not cover them has not converged in time and ranks after those that do.
  const std::size_t first = std::min(blocks, (n / kReferenceEndDivisor + block - 1) / block);
  const std::size_t last = std::max(first, (n - n / kReferenceEndDivisor) / block);
  std::vector<std::array<BlockSums, 2>> sums;
  std::vector<bool> covers;
  for (const DifferentiatorSetting& c : candidates) {
    const std::unique_ptr<Differentiator> d = MakeDifferentiator(c);
    const DerivativeEstimates e[2] = {d->Differentiate(recording.theta, tau),
                                      d->Differentiate(recording.psi, tau)};
    sums.push_back({SumByBlock(e[0], reference[0], block), SumByBlock(e[1], reference[1], block)});
    covers.push_back(std::all_of(std::begin(e), std::end(e), [&](const DerivativeEstimates& x) {
      return x.valid_begin <= first * block && x.valid_end >= last * block;
    }));
  }
  const bool any_covers = std::find(covers.begin(), covers.end(), true) != covers.end();
  ReferenceChoice choice;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    double log_score = 0.0;
    for (const BlockSums& s : sums[c]) {
      log_score += LogRelativeDistance(s.error1, s.reference1, first, last) +
                   LogRelativeDistance(s.error2, s.reference2, first, last);
    }
    const double score = std::exp(log_score / 4.0);
    choice.candidates.push_back(CandidateLabel(candidates[c]) +
                                (covers[c] ? "" : " (converged late)"));
    choice.scores.push_back(score);
    if ((covers[c] || !any_covers) && score < best) {
      best = score;
      choice.chosen_index = c;
    }
  }
  choice.chosen = candidates[choice.chosen_index];
  choice.candidate_options = std::move(candidates);
  return winner(choice);
}

DifferentiatedDataset DifferentiateRecording(const Recording& recording,
                                             const DifferentiatorOptions& requested,
                                             OrderChoice* order_choice,
                                             OfflineChoice* offline_choice,
                                             ReferenceChoice* reference_choice) {
  recording.Validate();
  requested.Validate();
  OfflineChoice offline;
  const bool is_offline = requested.mode == DifferentiationMode::kOffline;
  if (is_offline) offline = ChooseOfflineDifferentiator(recording, requested);
  OrderChoice choice = offline.order_choice;
  const bool is_best = !is_offline && IsHosm(requested.kind) &&
                       std::holds_alternative<BestOrder>(requested.order);
  ReferenceChoice reference;
  DerivativeEstimates theta, psi;
  if (is_best) reference = ChooseHosmByReference(recording, requested, &theta, &psi);
  DifferentiatorSetting setting =
      is_offline ? offline.chosen
                 : (is_best ? reference.chosen
                            : SettingOf(ResolveAutomaticOrder(recording, requested, &choice)));
  // Order best's candidates had the step rule below applied already; from the requested
  // profile it gives the same setting and the same description.
  if (HosmOptions* hosm = HosmOf(setting); is_best && hosm != nullptr) {
    hosm->lipschitz_profile = requested.hosm.lipschitz_profile;
  }
  const bool automatic_order = IsHosm(KindOf(setting)) &&
                               std::holds_alternative<AutomaticOrder>(requested.order) &&
                               !choice.predictions.empty();
  HosmOptions* const disabled = StepsDisableProfile(setting, recording);
  if (disabled != nullptr) disabled->lipschitz_profile = LipschitzProfileUse::kOff;
  const bool steps_disable_profile = disabled != nullptr;
  const std::unique_ptr<Differentiator> differentiator = MakeDifferentiator(setting);
  const double tau = recording.sample_time_s();
  if (!is_best) {
    // The two channels side by side, each with its own differentiator.
    ParallelFor(2, [&](std::size_t channel) {
      if (channel == 0) {
        theta = differentiator->Differentiate(recording.theta, tau);
      } else {
        psi = MakeDifferentiator(setting)->Differentiate(recording.psi, tau);
      }
    });
  }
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
  d.valid_begin = std::max({theta.valid_begin, psi.valid_begin, FirstIndexAfter(d.t, requested.skip_s)});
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
  // auto's Kalman branch has no L: say so only where a HOSM ran.
  const bool hosm_ran = KindOf(setting) != DifferentiatorKind::kAuto ||
                        theta.setting.rfind("levant", 0) == 0 ||
                        psi.setting.rfind("levant", 0) == 0;
  if (steps_disable_profile && hosm_ran) d.differentiator += " (profile off: step torques)";
  if (automatic_order) {
    d.differentiator += " (" + choice.Describe() + ")";
    if (order_choice != nullptr) *order_choice = choice;
  }
  if (is_offline) {
    d.differentiator += " (" + offline.Describe() + ")";
    if (offline_choice != nullptr) *offline_choice = offline;
  }
  if (is_best) {
    d.differentiator += " (" + reference.Describe() + ")";
    if (reference_choice != nullptr) *reference_choice = reference;
  }
  d.theta_setting = theta.setting;
  d.psi_setting = psi.setting;
  if (!theta.setting.empty() || !psi.setting.empty()) {
    d.differentiator += fmt::format(" (theta: {}; psi: {})", theta.setting, psi.setting);
  }
  if (theta.half_width > 0) {
    d.differentiator += fmt::format(" (window {} theta, {} psi)", 2 * theta.half_width + 1,
                                    2 * psi.half_width + 1);
  }
  d.Validate();
  return d;
}

}  // namespace hosmid
