#include "core/differentiate_recording.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>

#include "core/kalman_tuning.h"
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
// samples (ChooseOfflineDifferentiator; HeldOutResidual, core/kalman_tuning.h).
double HeldOutResidualOf(const DifferentiatorOptions& options, const std::vector<double>& f,
                         double tau) {
  std::vector<double> even;
  even.reserve(f.size() / 2 + 1);
  for (std::size_t k = 0; k < f.size(); k += 2) even.push_back(f[k]);
  const DerivativeEstimates e = MakeDifferentiator(options)->Differentiate(even, 2.0 * tau);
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
  rts.order = kAutomaticOrder;  // tuned by the held-out residual (TuneRtsSmoother)
  candidates.push_back(rts);
  OfflineChoice choice;
  choice.order_choice = order_choice;
  const double tau = recording.sample_time_s();
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    const double r = HeldOutResidualOf(candidates[c], recording.theta, tau) *
                     HeldOutResidualOf(candidates[c], recording.psi, tau);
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

// Whether DifferentiateRecording turns the time-varying L off for `options` on this record:
// the automatic profile under step torques (HasTorqueSteps).
bool StepsDisableProfile(const DifferentiatorOptions& options, const Recording& recording) {
  return options.lipschitz_profile == LipschitzProfileUse::kAuto &&
         std::isnan(options.lipschitz) &&
         (IsHosmDifferentiator(options.name) || options.name == "auto") &&
         HasTorqueSteps(recording);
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

std::string CandidateLabel(const DifferentiatorOptions& o) {
  if (o.name == "filtering") return fmt::format("filtering {}+{}", o.order, o.filtering_order);
  if (o.name == "kalman" && o.order == kAutomaticOrder) return "kalman tuned";
  if (o.name == "kalman") return fmt::format("kalman {} q x{:g}", o.order, o.process_noise_factor);
  return fmt::format("{} {}", o.name, o.order);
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
  if (!IsHosmDifferentiator(options.name)) {
    throw std::invalid_argument(fmt::format(
        "order best chooses among HOSM settings (levant, filtering) and Kalman filters, not {}",
        options.name));
  }
  if (options.mode == DifferentiationMode::kOffline) {
    throw std::invalid_argument("order best needs mode causal or forward-backward");
  }
  std::vector<DifferentiatorOptions> candidates;
  auto add = [&](const char* name, int order, int filtering_order) {
    DifferentiatorOptions c = options;
    c.name = name;
    c.order = order;
    if (filtering_order > 0) c.filtering_order = filtering_order;
    c.process_noise_factor = 1.0;
    if (StepsDisableProfile(c, recording)) c.lipschitz_profile = LipschitzProfileUse::kOff;
    std::string why;
    if (c.IsValid(&why)) candidates.push_back(std::move(c));
  };
  if (options.name == "levant") {
    for (int n = kLowestAutomaticOrder; n <= kHighestAutomaticOrder; ++n) add("levant", n, 0);
    for (const auto& [n, nf] : {std::pair{2, 1}, {3, 1}, {4, 1}, {2, 2}, {3, 2}}) {
      add("filtering", n, nf);
    }
    // The causal Kalman filter tuned to each channel (TuneKalmanFilter: model order 3 or 4
    // and its bandwidth by the same reference; mode causal only: forward-backward is not
    // defined for it).
    add("kalman", kAutomaticOrder, 0);
  } else {
    for (int n = kLowestAutomaticOrder; n <= kHighestAutomaticOrder; ++n) {
      add("filtering", n, options.filtering_order);
    }
  }
  if (candidates.empty()) {
    throw std::invalid_argument(fmt::format(
        "order best: no HOSM setting of orders {} to {} is valid with filtering order {} and "
        "gain set {}", kLowestAutomaticOrder, kHighestAutomaticOrder, options.filtering_order,
        ToString(options.gain_set)));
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
    choice.chosen.order = automatic.order;
    std::string why;
    if (!choice.chosen.IsValid(&why)) choice.chosen.name = "levant";  // n + n_f beyond the gains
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
  for (const DifferentiatorOptions& c : candidates) {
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
  const bool is_best = !is_offline && IsHosmDifferentiator(requested.name) &&
                       requested.order == kBestOrder;
  ReferenceChoice reference;
  DerivativeEstimates theta, psi;
  if (is_best) reference = ChooseHosmByReference(recording, requested, &theta, &psi);
  DifferentiatorOptions options =
      is_offline ? offline.chosen
                 : (is_best ? reference.chosen : ResolveAutomaticOrder(recording, requested, &choice));
  // Order best's candidates had the step rule below applied already; from the requested
  // profile it gives the same options and the same description.
  if (is_best) options.lipschitz_profile = requested.lipschitz_profile;
  const bool automatic_order = IsHosmDifferentiator(options.name) &&
                               requested.order == kAutomaticOrder && !choice.predictions.empty();
  const bool steps_disable_profile = StepsDisableProfile(options, recording);
  if (steps_disable_profile) options.lipschitz_profile = LipschitzProfileUse::kOff;
  const std::unique_ptr<Differentiator> differentiator = MakeDifferentiator(options);
  const double tau = recording.sample_time_s();
  if (!is_best) {
    theta = differentiator->Differentiate(recording.theta, tau);
    psi = differentiator->Differentiate(recording.psi, tau);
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
  // auto's Kalman branch has no L: say so only where a HOSM ran.
  const bool hosm_ran = options.name != "auto" || theta.setting.rfind("levant", 0) == 0 ||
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

DifferentiatorOptions DefaultIdentifyDifferentiatorOptions() {
  DifferentiatorOptions d;
  d.order = kAutomaticOrder;
  d.mode = DifferentiationMode::kOffline;
  return d;
}

DifferentiatorOptions DefaultDifferentiatorGivesWay(DifferentiatorOptions options,
                                                    bool hosm_setting_given) {
  if (options.name != "auto") return options;
  if (hosm_setting_given || options.order != kAutomaticOrder ||
      options.mode == DifferentiationMode::kForwardBackward) {
    options.name = "levant";
  }
  return options;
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
