#include "core/differentiator.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>

#include "core/filtering_differentiator.h"
#include "core/levant_differentiator.h"
#include "core/savitzky_golay.h"

namespace hosmid {

// ---------------------------------------------------------------------------------------
// Small helpers declared in core/levant_differentiator.h.

std::string_view ToString(Discretization discretization) {
  return discretization == Discretization::kEuler ? "euler" : "taylor";
}

Discretization DiscretizationFromString(std::string_view name) {
  if (name == "euler") return Discretization::kEuler;
  if (name == "taylor") return Discretization::kTaylor;
  throw std::invalid_argument(
      fmt::format("unknown discretization '{}'; known: euler, taylor", name));
}

namespace internal {
std::vector<double> ResolveGains(GainSet set, const std::vector<double>& user_gains, int order) {
  if (set != GainSet::kUser) return NonRecursiveGains(set, order);
  std::string why;
  if (!ValidGains(user_gains, order, &why)) throw std::invalid_argument(why);
  return user_gains;
}
}  // namespace internal

std::string_view ToString(DifferentiationMode mode) {
  return mode == DifferentiationMode::kCausal ? "causal" : "forward-backward";
}

DifferentiationMode DifferentiationModeFromString(std::string_view name) {
  if (name == "causal") return DifferentiationMode::kCausal;
  if (name == "forward-backward") return DifferentiationMode::kForwardBackward;
  throw std::invalid_argument(
      fmt::format("unknown differentiation mode '{}'; known: causal, forward-backward", name));
}

std::string_view ToString(LipschitzProfileUse use) {
  switch (use) {
    case LipschitzProfileUse::kOn: return "on";
    case LipschitzProfileUse::kOff: return "off";
    case LipschitzProfileUse::kAuto: break;
  }
  return "auto";
}

LipschitzProfileUse LipschitzProfileUseFromString(std::string_view name) {
  if (name == "auto") return LipschitzProfileUse::kAuto;
  if (name == "on") return LipschitzProfileUse::kOn;
  if (name == "off") return LipschitzProfileUse::kOff;
  throw std::invalid_argument(
      fmt::format("unknown Lipschitz profile use '{}'; known: auto, on, off", name));
}

// ---------------------------------------------------------------------------------------
// Options.

namespace {

bool IsHosm(const std::string& name) { return name == "levant" || name == "filtering"; }

}  // namespace

bool DifferentiatorOptions::operator==(const DifferentiatorOptions& o) const {
  const bool same_lipschitz =
      (std::isnan(lipschitz) && std::isnan(o.lipschitz)) || lipschitz == o.lipschitz;
  return name == o.name && order == o.order && discretization == o.discretization &&
         same_lipschitz && lipschitz_safety_factor == o.lipschitz_safety_factor &&
         refine_lipschitz == o.refine_lipschitz && lipschitz_profile == o.lipschitz_profile &&
         mode == o.mode && filtering_order == o.filtering_order && gain_set == o.gain_set &&
         user_gains == o.user_gains && savitzky_golay_window == o.savitzky_golay_window &&
         savitzky_golay_polynomial_order == o.savitzky_golay_polynomial_order &&
         skip_s == o.skip_s;
}

bool DifferentiatorOptions::IsValid(std::string* why) const {
  auto fail = [why](std::string message) {
    if (why != nullptr) *why = std::move(message);
    return false;
  };
  const std::vector<std::string> known = KnownDifferentiatorNames();
  if (std::find(known.begin(), known.end(), name) == known.end()) {
    return fail(fmt::format("unknown differentiator '{}'; known: {}", name,
                            fmt::join(known, ", ")));
  }
  if (!std::isfinite(skip_s) || skip_s < 0.0) {
    return fail(fmt::format("skip must be finite and non-negative, got {} s", skip_s));
  }
  if (IsHosm(name)) {
    if (order < 2 || order > kMaxDifferentiatorOrder) {
      return fail(fmt::format("{} order must be 2 to {} (accelerations need n >= 2), got {}",
                              name, kMaxDifferentiatorOrder, order));
    }
    if (!std::isnan(lipschitz) && !(std::isfinite(lipschitz) && lipschitz > 0.0)) {
      return fail(fmt::format("Lipschitz constant L must be positive and finite (or automatic), "
                              "got {}", lipschitz));
    }
    if (lipschitz_profile == LipschitzProfileUse::kOn && !std::isnan(lipschitz)) {
      return fail(fmt::format("Lipschitz profile on needs the automatic L, but L = {} is given",
                              lipschitz));
    }
    if (!(std::isfinite(lipschitz_safety_factor) && lipschitz_safety_factor > 0.0)) {
      return fail(fmt::format("Lipschitz safety factor must be positive, got {}",
                              lipschitz_safety_factor));
    }
    int total = order;
    if (name == "filtering") {
      if (filtering_order < 1) {
        return fail(fmt::format("filtering order must be at least 1, got {}", filtering_order));
      }
      total = order + filtering_order;
    }
    if (total > MaxOrder(gain_set)) {
      return fail(fmt::format("{} order {}{} exceeds {} supported by gain set {}", name, order,
                              name == "filtering" ? fmt::format(" + filtering order {}",
                                                                filtering_order)
                                                  : std::string(),
                              MaxOrder(gain_set), ToString(gain_set)));
    }
    if (gain_set == GainSet::kUser) {
      std::string reason;
      if (!ValidGains(user_gains, total, &reason)) return fail("user gains: " + reason);
    } else if (!user_gains.empty()) {
      return fail(fmt::format("user gains given but the gain set is {}", ToString(gain_set)));
    }
  } else if (mode != DifferentiationMode::kCausal) {
    return fail(fmt::format("mode {} applies to levant and filtering only; {} is already "
                            "non-causal (centred windows)",
                            ToString(mode), name));
  }
  if (name == "savitzky-golay") {
    const int p = savitzky_golay_polynomial_order;
    if (p < 2 || p > 12) {
      return fail(fmt::format("Savitzky-Golay polynomial order must be 2 to 12, got {}", p));
    }
    const int w = savitzky_golay_window;
    if (w != 0 && (w < 0 || w % 2 == 0 || w <= p)) {
      return fail(fmt::format("Savitzky-Golay window must be odd and larger than the "
                              "polynomial order {} (or 0 = automatic), got {}",
                              p, w));
    }
  }
  return true;
}

void DifferentiatorOptions::Validate() const {
  std::string why;
  if (!IsValid(&why)) throw std::invalid_argument(why);
}

// ---------------------------------------------------------------------------------------
// Shared functions.

double AutomaticLipschitz(std::span<const double> samples, double sample_time_s, int order,
                          double safety_factor) {
  const DerivativeBound bound = EstimateDerivativeBound(samples, sample_time_s, order + 1);
  double peak = 0.0;
  for (double v : samples) peak = std::max(peak, std::abs(v));
  const double floor = 1e-12 * peak * std::pow(sample_time_s, -(order + 1.0));
  return std::max({safety_factor * bound.bound, floor, std::numeric_limits<double>::min()});
}

LipschitzProfile AutomaticLipschitzProfile(std::span<const double> samples,
                                           double sample_time_s, int order,
                                           double safety_factor) {
  const int m = order + 1;
  const std::size_t n = samples.size();
  // 1. |f^(n+1)|_k at the constant bound's window (throws on too short a record).
  const DerivativeBound bound = EstimateDerivativeBound(samples, sample_time_s, m);
  const int half = bound.half_width;
  const std::vector<double> c = SavitzkyGolayCoefficients(half, m + 2, m);
  const double scale = std::pow(sample_time_s, -m);
  const std::size_t first = static_cast<std::size_t>(half);
  const std::size_t last = n - 1 - first;  // EstimateDerivativeBound ensures last > first
  std::vector<double> estimate(n);
  for (std::size_t k = first; k <= last; ++k) {
    double s = 0.0;
    for (std::size_t j = 0; j < c.size(); ++j) s += c[j] * samples[k - first + j];
    estimate[k] = s * scale;
  }
  for (std::size_t k = 0; k < first; ++k) estimate[k] = estimate[first];
  for (std::size_t k = last + 1; k < n; ++k) estimate[k] = estimate[last];
  // 2. Envelope over ±H samples, H from the mean spacing of the sign changes.
  std::size_t changes = 0;
  for (std::size_t k = first + 1; k <= last; ++k) {
    if ((estimate[k] > 0.0) != (estimate[k - 1] > 0.0)) ++changes;
  }
  const double spacing =
      static_cast<double>(last - first) / static_cast<double>(std::max<std::size_t>(changes, 1));
  constexpr double window_factor = 4.0;  // H = 4 × mean sign-change spacing
  constexpr double fall_factor = 4.0;    // T = 4 H
  const std::size_t h = std::min(
      n, std::max(static_cast<std::size_t>(4 * m),
                  static_cast<std::size_t>(std::lround(window_factor * spacing))));
  std::vector<double> magnitude(n);
  for (std::size_t k = 0; k < n; ++k) magnitude[k] = std::abs(estimate[k]);
  std::vector<double> envelope(n);
  {
    // Sliding maximum by a monotone deque of indices (O(n)).
    std::vector<std::size_t> queue(n);
    std::size_t head = 0, tail = 0, next = 0;
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t reach = std::min(n - 1, k + h);
      for (; next <= reach; ++next) {
        while (tail > head && magnitude[queue[tail - 1]] <= magnitude[next]) --tail;
        queue[tail++] = next;
      }
      while (queue[head] + h < k) ++head;
      envelope[k] = magnitude[queue[head]];
    }
  }
  // 3. Fall limit: L_k = max_j E_j exp(−|k − j| / T).
  LipschitzProfile profile;
  profile.fall_samples = fall_factor * static_cast<double>(h);
  profile.lipschitz = std::move(envelope);
  LimitLipschitzFall(profile.fall_samples, &profile.lipschitz);
  // 4. Safety factor and floor.
  const double highest = *std::max_element(profile.lipschitz.begin(), profile.lipschitz.end());
  const double floor = std::max(1e-10 * safety_factor * highest,
                                std::numeric_limits<double>::min());
  for (double& v : profile.lipschitz) v = std::max(safety_factor * v, floor);
  return profile;
}

void LimitLipschitzFall(double fall_samples, std::vector<double>* lipschitz) {
  std::vector<double>& l = *lipschitz;
  if (l.empty()) return;
  // One sweep each way: l_k = max_j l_j exp(−|k − j| / T).
  const double decay = std::exp(-1.0 / fall_samples);
  for (std::size_t k = 1; k < l.size(); ++k) l[k] = std::max(l[k], l[k - 1] * decay);
  for (std::size_t k = l.size() - 1; k-- > 0;) l[k] = std::max(l[k], l[k + 1] * decay);
}

std::size_t ConvergenceIndex(std::span<const double> output_error, int order) {
  const std::size_t n = output_error.size();
  if (n < static_cast<std::size_t>(8 * (order + 1))) return n;
  const std::size_t tail_begin = n - n / 4;
  double tail_peak = 0.0;
  for (std::size_t k = tail_begin; k < n; ++k) {
    tail_peak = std::max(tail_peak, std::abs(output_error[k]));
  }
  const double threshold = 4.0 * tail_peak;
  std::size_t last = 0;
  bool exceeded = false;
  for (std::size_t k = 0; k < tail_begin; ++k) {
    if (std::abs(output_error[k]) > threshold) {
      last = k;
      exceeded = true;
    }
  }
  const std::size_t settled = exceeded ? last + 1 : 0;
  const std::size_t margin = settled / 10 + static_cast<std::size_t>(order + 1);
  return std::min(n, settled + margin);
}

// ---------------------------------------------------------------------------------------
// The interface.

DerivativeEstimates Differentiator::Differentiate(std::span<const double> samples,
                                                  double sample_time_s) const {
  if (!(std::isfinite(sample_time_s) && sample_time_s > 0.0)) {
    throw std::invalid_argument(
        fmt::format("{}: sample time must be positive and finite, got {}", name(), sample_time_s));
  }
  if (samples.size() < MinimumSamples()) {
    throw std::invalid_argument(fmt::format("{}: needs at least {} samples, got {}", name(),
                                            MinimumSamples(), samples.size()));
  }
  for (std::size_t k = 0; k < samples.size(); ++k) {
    if (!std::isfinite(samples[k])) {
      throw std::invalid_argument(
          fmt::format("{}: sample {} is not finite ({})", name(), k, samples[k]));
    }
  }
  DerivativeEstimates out = DoDifferentiate(samples, sample_time_s);
  if (out.value.size() != samples.size() || out.first.size() != samples.size() ||
      out.second.size() != samples.size() || out.valid_begin > out.valid_end ||
      out.valid_end > samples.size()) {
    // A broken invariant of an implementation: a bug, not bad input.
    fmt::print(stderr, "{}:{}: differentiator {} returned inconsistent estimates\n", __FILE__,
               __LINE__, name());
    std::abort();
  }
  return out;
}

namespace {

// One causal pass: the estimates z0, z1, z2 at each sample and the output error.
struct Pass {
  std::vector<double> value, first, second, error;
};

// The L of a pass: a constant, or the time-varying L_k = scale · profile_k.
struct LipschitzSchedule {
  double scale = 1.0;              // the constant L, or the factor on the profile
  std::span<const double> profile;  // empty: constant L = scale
};

template <class Hosm>
void RunPass(Hosm& d, std::span<const double> f, double tau, const LipschitzSchedule& schedule,
             Pass* out) {
  const std::size_t n = f.size();
  out->value.resize(n);
  out->first.resize(n);
  out->second.resize(n);
  out->error.resize(n);
  d.Reset(f[0]);
  for (std::size_t k = 0; k < n; ++k) {
    const auto& z = d.state();
    out->value[k] = z[0];
    out->first[k] = z[1];
    out->second[k] = z[2];
    out->error[k] = z[0] - f[k];
    if (schedule.profile.empty()) {
      d.Update(f[k], tau);
    } else {
      d.UpdateWithLipschitz(f[k], tau, schedule.scale * schedule.profile[k]);
    }
  }
}

// ConvergenceIndex of a pass. Under a time-varying L the output error after
// convergence scales with L_k (Eq. 22: |z0 − f| ≤ μ0 L ρ^{n+1}), so it is judged
// relative to the profile: e_k / profile_k.
std::size_t PassConvergenceIndex(const Pass& pass, const LipschitzSchedule& schedule, int order) {
  if (schedule.profile.empty()) return ConvergenceIndex(pass.error, order);
  std::vector<double> relative(pass.error.size());
  for (std::size_t k = 0; k < relative.size(); ++k) {
    relative[k] = pass.error[k] / schedule.profile[k];
  }
  return ConvergenceIndex(relative, order);
}

using PassFunction = void (*)(const DifferentiatorOptions&, const LipschitzSchedule&,
                              std::span<const double>, double, Pass*);

template <int Order>
void LevantPass(const DifferentiatorOptions& o, const LipschitzSchedule& schedule,
                std::span<const double> f, double tau, Pass* out) {
  typename LevantDifferentiator<Order>::Options options;
  options.lipschitz = schedule.profile.empty() ? schedule.scale : 1.0;
  options.discretization = o.discretization;
  options.gain_set = o.gain_set;
  options.user_gains = o.user_gains;
  LevantDifferentiator<Order> d(options);
  RunPass(d, f, tau, schedule, out);
}

template <int Order, int FilteringOrder>
void FilteringPass(const DifferentiatorOptions& o, const LipschitzSchedule& schedule,
                   std::span<const double> f, double tau, Pass* out) {
  typename FilteringDifferentiator<Order, FilteringOrder>::Options options;
  options.lipschitz = schedule.profile.empty() ? schedule.scale : 1.0;
  options.discretization = o.discretization;
  options.gain_set = o.gain_set;
  options.user_gains = o.user_gains;
  FilteringDifferentiator<Order, FilteringOrder> d(options);
  RunPass(d, f, tau, schedule, out);
}

PassFunction LevantPassFor(int order) {
  switch (order) {
    case 2: return &LevantPass<2>;
    case 3: return &LevantPass<3>;
    case 4: return &LevantPass<4>;
    case 5: return &LevantPass<5>;
    case 6: return &LevantPass<6>;
    case 7: return &LevantPass<7>;
    default: return nullptr;
  }
}

template <int Order, int FilteringOrder>
PassFunction FilteringEntry() {
  if constexpr (Order + FilteringOrder <= kMaxDifferentiatorOrder) {
    return &FilteringPass<Order, FilteringOrder>;
  } else {
    return nullptr;
  }
}

template <int Order>
PassFunction FilteringForOrder(int filtering_order) {
  switch (filtering_order) {
    case 1: return FilteringEntry<Order, 1>();
    case 2: return FilteringEntry<Order, 2>();
    case 3: return FilteringEntry<Order, 3>();
    case 4: return FilteringEntry<Order, 4>();
    case 5: return FilteringEntry<Order, 5>();
    default: return nullptr;
  }
}

PassFunction FilteringPassFor(int order, int filtering_order) {
  switch (order) {
    case 2: return FilteringForOrder<2>(filtering_order);
    case 3: return FilteringForOrder<3>(filtering_order);
    case 4: return FilteringForOrder<4>(filtering_order);
    case 5: return FilteringForOrder<5>(filtering_order);
    default: return nullptr;
  }
}

// Raised-cosine ramp from 0 at `start` to 1 at start + length.
double Ramp(double k, double start, double length) {
  if (k <= start) return 0.0;
  if (k >= start + length) return 1.0;
  return 0.5 * (1.0 - std::cos(M_PI * (k - start) / length));
}

// Longest run of `covered` samples, as [begin, end).
std::pair<std::size_t, std::size_t> LongestRun(const std::vector<bool>& covered) {
  std::size_t best_begin = 0, best_end = 0, begin = 0;
  for (std::size_t k = 0; k <= covered.size(); ++k) {
    if (k == covered.size() || !covered[k]) {
      if (k > begin && k - begin > best_end - best_begin) {
        best_begin = begin;
        best_end = k;
      }
      begin = k + 1;
    }
  }
  return {best_begin, best_end};
}

// LipschitzProfileUse::kAuto considers the profile only when it varies by more than this.
constexpr double kProfileMinimumRatio = 10.0;
// Segments of the record refined separately for a time-varying L (RefineProfile).
constexpr std::size_t kProfileSegments = 16;

class HosmDifferentiator final : public Differentiator {
 public:
  explicit HosmDifferentiator(DifferentiatorOptions options) : options_(std::move(options)) {
    pass_ = options_.name == "levant" ? LevantPassFor(options_.order)
                                      : FilteringPassFor(options_.order, options_.filtering_order);
    if (pass_ == nullptr) {
      fmt::print(stderr, "{}:{}: no instantiation for validated options\n", __FILE__, __LINE__);
      std::abort();
    }
  }

  std::string_view name() const override { return options_.name; }

  std::string Describe() const override {
    std::string s = fmt::format("{} order {}", options_.name, options_.order);
    if (options_.name == "filtering") s += fmt::format(" filtering order {}", options_.filtering_order);
    s += fmt::format(" {} {} gains {}", ToString(options_.discretization), ToString(options_.mode),
                     ToString(options_.gain_set));
    if (std::isnan(options_.lipschitz)) {
      s += fmt::format(" L auto x{:g}{} profile {}", options_.lipschitz_safety_factor,
                       options_.refine_lipschitz ? " refined" : "",
                       ToString(options_.lipschitz_profile));
    } else {
      s += fmt::format(" L {:g}", options_.lipschitz);
    }
    return s;
  }

  std::size_t MinimumSamples() const override {
    const std::size_t n = static_cast<std::size_t>(options_.order + 1);
    return std::max<std::size_t>(8 * n, 4 * (n + 4));
  }

 private:
  DerivativeEstimates DoDifferentiate(std::span<const double> f, double tau) const override {
    DerivativeEstimates out;
    const std::size_t n = f.size();
    std::vector<double> reversed(f.rbegin(), f.rend());
    LipschitzChoice choice;
    if (std::isnan(options_.lipschitz)) {
      choice = ChooseLipschitz(f, reversed, tau);
    } else {
      choice.scale = options_.lipschitz;
    }
    const LipschitzSchedule forward_schedule{choice.scale, choice.profile};
    const LipschitzSchedule backward_schedule{choice.scale, choice.profile_reversed};
    if (choice.profile.empty()) {
      out.lipschitz = choice.scale;
    } else {
      out.lipschitz_profile.resize(n);
      for (std::size_t k = 0; k < n; ++k) out.lipschitz_profile[k] = choice.scale * choice.profile[k];
      out.lipschitz = *std::max_element(out.lipschitz_profile.begin(), out.lipschitz_profile.end());
    }
    Pass forward;
    pass_(options_, forward_schedule, f, tau, &forward);
    const std::size_t forward_converged =
        PassConvergenceIndex(forward, forward_schedule, options_.order);
    if (options_.mode == DifferentiationMode::kCausal) {
      out.value = std::move(forward.value);
      out.first = std::move(forward.first);
      out.second = std::move(forward.second);
      out.valid_begin = forward_converged;
      out.valid_end = n;
      return out;
    }
    // Forward–backward: g_k = f_{N−1−k} has g^(i) = (−1)^i f^(i) at the mirrored time.
    Pass backward;
    pass_(options_, backward_schedule, reversed, tau, &backward);
    const std::size_t backward_converged =
        PassConvergenceIndex(backward, backward_schedule, options_.order);
    // Each pass enters with a raised-cosine ramp after its own convergence; where both
    // cover a sample they average (which also cancels Euler's ±iτ/2 shifts to first order).
    // Ramp length: 2 % of the record (at least n + 1 samples), short so that the middle,
    // where both passes are averaged, is as long as the convergence allows.
    const double ramp = static_cast<double>(
        std::max(n / 50, static_cast<std::size_t>(options_.order + 1)));
    // A pass enters the average only well after its detected convergence (1.5 × its
    // index), where the other pass covers: its last transient error is still above the
    // other pass's steady state just after the detected index. Where the other pass does
    // not cover the sample, the pass is used from its convergence index on.
    const double forward_start = static_cast<double>(forward_converged) * 1.5 - 1.0;
    const double backward_start = static_cast<double>(backward_converged) * 1.5 - 1.0;
    const double forward_alone = static_cast<double>(forward_converged) - 1.0;
    const double backward_alone = static_cast<double>(backward_converged) - 1.0;
    out.value.resize(n);
    out.first.resize(n);
    out.second.resize(n);
    std::vector<bool> covered(n);
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t r = n - 1 - k;
      const double a = Ramp(static_cast<double>(k), forward_start, ramp);
      const double b = Ramp(static_cast<double>(r), backward_start, ramp);
      covered[k] = a + b > 0.0 || static_cast<double>(k) > forward_alone ||
                   static_cast<double>(r) > backward_alone;
      double wa = 0.5;
      if (a + b > 0.0) {
        wa = a / (a + b);
      } else if (static_cast<double>(k) > forward_alone) {
        wa = 1.0;
      } else if (static_cast<double>(r) > backward_alone) {
        wa = 0.0;
      }
      const double wb = 1.0 - wa;
      out.value[k] = wa * forward.value[k] + wb * backward.value[r];
      out.first[k] = wa * forward.first[k] - wb * backward.first[r];
      out.second[k] = wa * forward.second[k] + wb * backward.second[r];
    }
    std::tie(out.valid_begin, out.valid_end) = LongestRun(covered);
    return out;
  }

  struct LipschitzChoice {
    double scale = 1.0;                     // constant L, or the factor on the profile
    std::vector<double> profile;            // L(t) / scale per sample; empty: constant
    std::vector<double> profile_reversed;   // the same on the time-reversed record
    double fall_samples = 0.0;              // T of LimitLipschitzFall for the profile
  };

  // Forward/backward disagreement over the middle half of the record (the refinement's
  // truth-free proxy of the error), or +inf when a pass has not converged within a
  // quarter of the record.
  struct Agreement {
    double cost = std::numeric_limits<double>::infinity();
    bool converged = false;
  };
  // `forward`, `backward`: scratch passes, reused across the candidates of a refinement
  // (fresh ones would be allocated and zeroed, and page-faulted, for every candidate).
  Agreement Disagreement(std::span<const double> f, std::span<const double> reversed, double tau,
                         const LipschitzChoice& c, double scale, double s1, double s2,
                         Pass& forward, Pass& backward) const {
    const std::size_t n = f.size();
    const std::size_t begin = n / 4;
    const std::size_t end = n - n / 4;
    const LipschitzSchedule forward_schedule{scale, c.profile};
    const LipschitzSchedule backward_schedule{scale, c.profile_reversed};
    pass_(options_, forward_schedule, f, tau, &forward);
    pass_(options_, backward_schedule, reversed, tau, &backward);
    Agreement a;
    if (PassConvergenceIndex(forward, forward_schedule, options_.order) > begin ||
        PassConvergenceIndex(backward, backward_schedule, options_.order) > n - end) {
      return a;
    }
    a.converged = true;
    double d1 = 0, d2 = 0;
    for (std::size_t k = begin; k < end; ++k) {
      const std::size_t r = n - 1 - k;
      d1 += std::pow(forward.first[k] + backward.first[r], 2);
      d2 += std::pow(forward.second[k] - backward.second[r], 2);
    }
    a.cost = std::sqrt(d1 / s1) + std::sqrt(d2 / s2);
    if (!std::isfinite(a.cost)) a.cost = std::numeric_limits<double>::infinity();
    return a;
  }

  // Refinement of the scale of c (a constant L0 or the profile): among scale · 3^j,
  // j = 6, 5, …, −16, stopped three steps past the best or at the first candidate too
  // slow to converge after a converged one, the one whose forward and time-reversed
  // passes agree best. Returns the cost of the chosen scale (+inf: none converged, the
  // scale is left unchanged).
  double Refine(std::span<const double> f, std::span<const double> reversed, double tau,
                double s1, double s2, LipschitzChoice* c) const {
    const double initial = c->scale;
    double best_cost = std::numeric_limits<double>::infinity();
    int worse_in_a_row = 0;
    Pass forward, backward;
    for (int j = 6; j >= -16 && worse_in_a_row < 3; --j) {
      const double scale = initial * std::pow(3.0, j);
      const Agreement a = Disagreement(f, reversed, tau, *c, scale, s1, s2, forward, backward);
      if (!a.converged) {
        // Too slow to converge within a quarter of the record: smaller L only get slower.
        if (std::isfinite(best_cost)) break;
        continue;
      }
      if (a.cost < best_cost) {
        best_cost = a.cost;
        c->scale = scale;
        worse_in_a_row = 0;
      } else {
        ++worse_in_a_row;
      }
    }
    return best_cost;
  }

  // Refinement of the profile, segment by segment: the factor 3^j on the profile is
  // chosen as in Refine, but by the disagreement over each of kProfileSegments equal
  // parts of the record, since how far below sup|f^(n+1)| an L still converges depends
  // on the content (a fast ringing tolerates a smaller fraction of its bound than a
  // slow multisine). The factors are applied per segment and the fall limit re-applied
  // (LimitLipschitzFall, the profile's T), then c holds the profile with scale 1.
  // Returns the sum of the segments' best disagreements, +inf when no candidate tracked
  // f in any segment (then the profile is not used).
  double RefineProfile(std::span<const double> f, std::span<const double> reversed, double tau,
                       double s1, double s2, std::span<const double> smooth_first,
                       LipschitzChoice* c) const {
    const std::size_t n = f.size();
    const std::size_t segments = kProfileSegments;
    std::array<double, kProfileSegments> best_cost, best_factor;
    std::array<int, kProfileSegments> since_best;
    best_cost.fill(std::numeric_limits<double>::infinity());
    best_factor.fill(1.0);
    since_best.fill(0);
    // Mean squares of f', f'' per sample over the middle half, as in Disagreement.
    const double m1 = s1 / static_cast<double>(n - 2 * (n / 4));
    const double m2 = s2 / static_cast<double>(n - 2 * (n / 4));
    // A candidate counts in a segment only where both passes track f there: the median
    // |z0 − f| of each pass over the segment at most a tenth of a sample's change of f
    // (0.1 τ RMS f' over the segment, from the fixed Savitzky–Golay fit) plus 3σ̂ of the
    // noise. Too small an L freezes the estimates, and two frozen passes agree.
    std::array<double, kProfileSegments> tolerance;
    {
      double peak = 0.0;
      for (double v : f) peak = std::max(peak, std::abs(v));
      const double sigma = std::max(EstimateNoiseSigma(f), 1e-12 * peak);
      for (std::size_t g = 0; g < segments; ++g) {
        double sum = 0.0;
        const std::size_t begin = g * n / segments, end = (g + 1) * n / segments;
        for (std::size_t k = begin; k < end; ++k) sum += smooth_first[k] * smooth_first[k];
        tolerance[g] = 0.1 * tau * std::sqrt(sum / static_cast<double>(end - begin)) + 3.0 * sigma;
      }
    }
    std::vector<double> magnitudes;
    auto median_error = [&magnitudes](const std::vector<double>& error, std::size_t begin,
                                      std::size_t end) {
      magnitudes.resize(end - begin);
      for (std::size_t k = begin; k < end; ++k) magnitudes[k - begin] = std::abs(error[k]);
      auto middle = magnitudes.begin() + static_cast<std::ptrdiff_t>(magnitudes.size() / 2);
      std::nth_element(magnitudes.begin(), middle, magnitudes.end());
      return *middle;
    };
    Pass forward, backward;  // reused across the candidates
    for (int j = 6; j >= -16; --j) {
      const double factor = std::pow(3.0, j);
      pass_(options_, LipschitzSchedule{factor, c->profile}, f, tau, &forward);
      pass_(options_, LipschitzSchedule{factor, c->profile_reversed}, reversed, tau, &backward);
      bool all_past_best = true;
      for (std::size_t g = 0; g < segments; ++g) {
        const std::size_t begin = g * n / segments;
        const std::size_t end = (g + 1) * n / segments;
        double d1 = 0, d2 = 0;
        for (std::size_t k = begin; k < end; ++k) {
          const std::size_t r = n - 1 - k;
          d1 += std::pow(forward.first[k] + backward.first[r], 2);
          d2 += std::pow(forward.second[k] - backward.second[r], 2);
        }
        const double length = static_cast<double>(end - begin);
        const double cost = std::sqrt(d1 / length / m1) + std::sqrt(d2 / length / m2);
        const bool tracking = median_error(forward.error, begin, end) <= tolerance[g] &&
                              median_error(backward.error, n - end, n - begin) <= tolerance[g];
        if (tracking && std::isfinite(cost) && cost < best_cost[g]) {
          best_cost[g] = cost;
          best_factor[g] = factor;
          since_best[g] = 0;
        } else {
          ++since_best[g];
        }
        if (!std::isfinite(best_cost[g]) || since_best[g] < 3) all_past_best = false;
      }
      if (all_past_best) break;
    }
    // Segments where no candidate tracked: the largest factor of the others.
    double fallback = 0.0;
    for (std::size_t g = 0; g < segments; ++g) {
      if (std::isfinite(best_cost[g])) fallback = std::max(fallback, best_factor[g]);
    }
    if (fallback == 0.0) return std::numeric_limits<double>::infinity();
    // The end segments hold a pass's convergence transient (forward at the start,
    // backward at the end), which dominates their disagreement: they take the larger of
    // their own factor and their neighbour's.
    if (std::isfinite(best_cost[0]) && std::isfinite(best_cost[1])) {
      best_factor[0] = std::max(best_factor[0], best_factor[1]);
    }
    if (std::isfinite(best_cost[segments - 1]) && std::isfinite(best_cost[segments - 2])) {
      best_factor[segments - 1] = std::max(best_factor[segments - 1], best_factor[segments - 2]);
    }
    for (std::size_t g = 0; g < segments; ++g) {
      if (!std::isfinite(best_cost[g])) best_factor[g] = fallback;
      for (std::size_t k = g * n / segments; k < (g + 1) * n / segments; ++k) {
        c->profile[k] *= best_factor[g];
      }
    }
    LimitLipschitzFall(c->fall_samples, &c->profile);
    c->profile_reversed.assign(c->profile.rbegin(), c->profile.rend());
    c->scale = 1.0;
    double total = 0.0;
    for (std::size_t g = 0; g < segments; ++g) {
      if (std::isfinite(best_cost[g])) total += best_cost[g];
    }
    return total;
  }

  // The automatic L (docs/differentiators.md, "Automatic L"): L0 = safety ×
  // EstimateDerivativeBound (AutomaticLipschitz) and, when lipschitz_profile allows and
  // the record's local bound varies enough, the time-varying L(t) of
  // AutomaticLipschitzProfile. With refine_lipschitz, the scale of each is refined by the
  // agreement of the forward and time-reversed passes (their errors are of opposite sign
  // for lag, L too small, and independent for chattering and noise, L too large, so the
  // disagreement is a truth-free proxy of the error); the profile is kept only when its
  // refined disagreement is below the constant's.
  LipschitzChoice ChooseLipschitz(std::span<const double> f, std::span<const double> reversed,
                                  double tau) const {
    LipschitzChoice constant;
    constant.scale =
        AutomaticLipschitz(f, tau, options_.order, options_.lipschitz_safety_factor);
    LipschitzChoice varying;
    if (options_.lipschitz_profile != LipschitzProfileUse::kOff) {
      LipschitzProfile automatic = AutomaticLipschitzProfile(f, tau, options_.order,
                                                             options_.lipschitz_safety_factor);
      varying.profile = std::move(automatic.lipschitz);
      varying.fall_samples = automatic.fall_samples;
      const auto [low, high] = std::minmax_element(varying.profile.begin(), varying.profile.end());
      const bool varies = *high > kProfileMinimumRatio * *low;
      if (!varies && options_.lipschitz_profile == LipschitzProfileUse::kAuto) {
        varying.profile.clear();
      } else {
        varying.profile_reversed.assign(varying.profile.rbegin(), varying.profile.rend());
        varying.scale = 1.0;
      }
    }
    const bool use_profile = !varying.profile.empty();
    if (!options_.refine_lipschitz) return use_profile ? varying : constant;
    const std::size_t n = f.size();
    const std::size_t begin = n / 4;
    const std::size_t end = n - n / 4;
    // Fixed scales of f' and f'' for the relative disagreements (the same for every
    // candidate, so a diverging candidate cannot normalize itself away): a Savitzky–Golay
    // fit of order 4 over 20 (n + 1) + 1 samples.
    const int half = std::max(3, std::min(10 * (options_.order + 1), static_cast<int>((n - 1) / 4)));
    const SavitzkyGolayResult smooth = SavitzkyGolayDifferentiate(f, tau, half, 4);
    double s1 = 0, s2 = 0;
    for (std::size_t k = begin; k < end; ++k) {
      s1 += smooth.first[k] * smooth.first[k];
      s2 += smooth.second[k] * smooth.second[k];
    }
    if (!(s1 > 0.0 && s2 > 0.0)) return use_profile ? varying : constant;
    if (use_profile) {
      if (std::isfinite(RefineProfile(f, reversed, tau, s1, s2, smooth.first, &varying))) {
        return varying;
      }
    }
    Refine(f, reversed, tau, s1, s2, &constant);
    return constant;
  }

  DifferentiatorOptions options_;
  PassFunction pass_ = nullptr;
};

class CentralDifferenceDifferentiator final : public Differentiator {
 public:
  std::string_view name() const override { return "central-difference"; }
  std::string Describe() const override { return "central-difference 3-point"; }
  std::size_t MinimumSamples() const override { return 4; }

 private:
  // f'_k ≈ (f_{k+1} − f_{k−1}) / 2τ, f''_k ≈ (f_{k+1} − 2f_k + f_{k−1}) / τ²; the end
  // samples use the one-sided second-order stencils.
  DerivativeEstimates DoDifferentiate(std::span<const double> f, double tau) const override {
    const std::size_t n = f.size();
    DerivativeEstimates out;
    out.value.assign(f.begin(), f.end());
    out.first.resize(n);
    out.second.resize(n);
    for (std::size_t k = 1; k + 1 < n; ++k) {
      out.first[k] = (f[k + 1] - f[k - 1]) / (2.0 * tau);
      out.second[k] = (f[k + 1] - 2.0 * f[k] + f[k - 1]) / (tau * tau);
    }
    out.first[0] = (-3.0 * f[0] + 4.0 * f[1] - f[2]) / (2.0 * tau);
    out.first[n - 1] = (3.0 * f[n - 1] - 4.0 * f[n - 2] + f[n - 3]) / (2.0 * tau);
    out.second[0] = (2.0 * f[0] - 5.0 * f[1] + 4.0 * f[2] - f[3]) / (tau * tau);
    out.second[n - 1] = (2.0 * f[n - 1] - 5.0 * f[n - 2] + 4.0 * f[n - 3] - f[n - 4]) / (tau * tau);
    out.valid_begin = 1;
    out.valid_end = n - 1;
    return out;
  }
};

class SavitzkyGolayDifferentiator final : public Differentiator {
 public:
  explicit SavitzkyGolayDifferentiator(const DifferentiatorOptions& options)
      : window_(options.savitzky_golay_window),
        polynomial_order_(options.savitzky_golay_polynomial_order) {}
  std::string_view name() const override { return "savitzky-golay"; }
  std::string Describe() const override {
    return window_ == 0 ? fmt::format("savitzky-golay order {} window auto", polynomial_order_)
                        : fmt::format("savitzky-golay order {} window {}", polynomial_order_,
                                      window_);
  }
  std::size_t MinimumSamples() const override {
    if (window_ > 0) return static_cast<std::size_t>(window_);
    // The automatic window bounds a derivative of order ≤ p + 2 (EstimateDerivativeBound).
    return static_cast<std::size_t>(4 * (polynomial_order_ + 6) + 1);
  }

 private:
  DerivativeEstimates DoDifferentiate(std::span<const double> f, double tau) const override {
    const int half = window_ > 0 ? (window_ - 1) / 2
                                 : AutomaticSavitzkyGolayHalfWidth(f, tau, polynomial_order_);
    SavitzkyGolayResult r = SavitzkyGolayDifferentiate(f, tau, half, polynomial_order_);
    DerivativeEstimates out;
    out.value = std::move(r.value);
    out.first = std::move(r.first);
    out.second = std::move(r.second);
    out.half_width = half;
    out.valid_begin = static_cast<std::size_t>(half);
    out.valid_end = f.size() - static_cast<std::size_t>(half);
    return out;
  }

  int window_;
  int polynomial_order_;
};

}  // namespace

// ---------------------------------------------------------------------------------------
// The factory table.

std::vector<std::string> KnownDifferentiatorNames() {
  return {"levant", "filtering", "savitzky-golay", "central-difference"};
}

std::unique_ptr<Differentiator> MakeDifferentiator(const DifferentiatorOptions& options) {
  options.Validate();
  if (options.name == "levant" || options.name == "filtering") {
    return std::make_unique<HosmDifferentiator>(options);
  }
  if (options.name == "savitzky-golay") {
    return std::make_unique<SavitzkyGolayDifferentiator>(options);
  }
  if (options.name == "central-difference") {
    return std::make_unique<CentralDifferenceDifferentiator>();
  }
  // Validate() accepted only the names above.
  fmt::print(stderr, "{}:{}: differentiator table out of sync\n", __FILE__, __LINE__);
  std::abort();
}

}  // namespace hosmid
