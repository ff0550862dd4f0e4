#include "core/hosm_pass.h"

#include <algorithm>
#include <cmath>

#include "core/filtering_differentiator.h"
#include "core/levant_differentiator.h"

namespace hosmid {

namespace {

// The loop of every HosmPassFunction: d from z = [f_0, 0, …], recording z(k) before the
// update with f_k (under the schedule's constant L or L_k = scale · profile_k).
template <class Hosm>
void RunPass(Hosm& d, std::span<const double> f, double tau, const LipschitzSchedule& schedule,
             HosmPass* out) {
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

template <int Order>
void LevantPass(const HosmOptions& o, const LipschitzSchedule& schedule,
                std::span<const double> f, double tau, HosmPass* out) {
  typename LevantDifferentiator<Order>::Options options;
  options.lipschitz = schedule.profile.empty() ? schedule.scale : 1.0;
  options.discretization = o.discretization;
  options.gain_set = o.gain_set;
  options.user_gains = o.user_gains;
  LevantDifferentiator<Order> d(options);
  RunPass(d, f, tau, schedule, out);
}

template <int Order, int FilteringOrder>
void FilteringPass(const HosmOptions& o, const LipschitzSchedule& schedule,
                   std::span<const double> f, double tau, HosmPass* out) {
  typename FilteringDifferentiator<Order, FilteringOrder>::Options options;
  options.lipschitz = schedule.profile.empty() ? schedule.scale : 1.0;
  options.discretization = o.discretization;
  options.gain_set = o.gain_set;
  options.user_gains = o.user_gains;
  FilteringDifferentiator<Order, FilteringOrder> d(options);
  RunPass(d, f, tau, schedule, out);
}

HosmPassFunction LevantPassFor(int order) {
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
HosmPassFunction FilteringEntry() {
  if constexpr (Order + FilteringOrder <= kMaxDifferentiatorOrder) {
    return &FilteringPass<Order, FilteringOrder>;
  } else {
    return nullptr;
  }
}

template <int Order>
HosmPassFunction FilteringForOrder(int filtering_order) {
  switch (filtering_order) {
    case 1: return FilteringEntry<Order, 1>();
    case 2: return FilteringEntry<Order, 2>();
    case 3: return FilteringEntry<Order, 3>();
    case 4: return FilteringEntry<Order, 4>();
    case 5: return FilteringEntry<Order, 5>();
    default: return nullptr;
  }
}

HosmPassFunction FilteringPassFor(int order, int filtering_order) {
  switch (order) {
    case 2: return FilteringForOrder<2>(filtering_order);
    case 3: return FilteringForOrder<3>(filtering_order);
    case 4: return FilteringForOrder<4>(filtering_order);
    case 5: return FilteringForOrder<5>(filtering_order);
    default: return nullptr;
  }
}

// ConvergenceIndex: records shorter than this many samples per n + 1 are too short to tell.
constexpr std::size_t kConvergenceMinimumSamplesPerOrder = 8;
// The steady state is judged on the final 1/4 of the record.
constexpr std::size_t kConvergenceTailDivisor = 4;
// A sample is still in the transient while |e| exceeds this many × the tail's peak |e|.
constexpr double kConvergenceTransientRatio = 4.0;
// Margin after the last transient sample: 1/10 of its index (plus n + 1 samples).
constexpr std::size_t kConvergenceMarginDivisor = 10;

}  // namespace

HosmPassFunction HosmPassFor(int order, int filtering_order) {
  return filtering_order == 0 ? LevantPassFor(order) : FilteringPassFor(order, filtering_order);
}

std::size_t ConvergenceIndex(std::span<const double> output_error, int order) {
  const std::size_t n = output_error.size();
  if (n < kConvergenceMinimumSamplesPerOrder * static_cast<std::size_t>(order + 1)) return n;
  const std::size_t tail_begin = n - n / kConvergenceTailDivisor;
  double tail_peak = 0.0;
  for (std::size_t k = tail_begin; k < n; ++k) {
    tail_peak = std::max(tail_peak, std::abs(output_error[k]));
  }
  const double threshold = kConvergenceTransientRatio * tail_peak;
  std::size_t last = 0;
  bool exceeded = false;
  for (std::size_t k = 0; k < tail_begin; ++k) {
    if (std::abs(output_error[k]) > threshold) {
      last = k;
      exceeded = true;
    }
  }
  const std::size_t settled = exceeded ? last + 1 : 0;
  const std::size_t margin =
      settled / kConvergenceMarginDivisor + static_cast<std::size_t>(order + 1);
  return std::min(n, settled + margin);
}

std::size_t PassConvergenceIndex(const HosmPass& pass, const LipschitzSchedule& schedule,
                                 int order) {
  if (schedule.profile.empty()) return ConvergenceIndex(pass.error, order);
  std::vector<double> relative(pass.error.size());
  for (std::size_t k = 0; k < relative.size(); ++k) {
    relative[k] = pass.error[k] / schedule.profile[k];
  }
  return ConvergenceIndex(relative, order);
}

}  // namespace hosmid
