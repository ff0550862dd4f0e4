#include "core/hosm_differentiator.h"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "core/check.h"
#include "core/forward_backward.h"
#include "core/lipschitz_selection.h"

namespace hosmid {

namespace {

// MinimumSamples: ConvergenceIndex needs 8 (n + 1) samples, the automatic L's bound of
// f^(n+1) 4 (n + 1 + 4) (EstimateDerivativeBound).
constexpr std::size_t kConvergenceSamplesPerOrder = 8;
constexpr std::size_t kBoundSamplesPerOrder = 4;
constexpr std::size_t kBoundExtraOrders = 4;

}  // namespace

HosmDifferentiator::HosmDifferentiator(const LevantOptions& options)
    : order_(options.order),
      filtering_order_(0),
      direction_(options.direction),
      options_(options.hosm),
      pass_(HosmPassFor(order_, 0)) {
  // Valid options always have an instantiated pass.
  HOSMID_CHECK(pass_ != nullptr);
}

HosmDifferentiator::HosmDifferentiator(const FilteringOptions& options)
    : order_(options.order),
      filtering_order_(options.filtering_order),
      direction_(options.direction),
      options_(options.hosm),
      pass_(HosmPassFor(order_, filtering_order_)) {
  HOSMID_CHECK(filtering_order_ > 0 && pass_ != nullptr);
}

std::string HosmDifferentiator::Describe() const {
  std::string s = fmt::format("{} order {}", name(), order_);
  if (filtering_order_ > 0) s += fmt::format(" filtering order {}", filtering_order_);
  s += fmt::format(" {} {} gains {}", ToString(options_.discretization), ToString(direction_),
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

std::size_t HosmDifferentiator::MinimumSamples() const {
  const std::size_t n = static_cast<std::size_t>(order_ + 1);
  return std::max<std::size_t>(kConvergenceSamplesPerOrder * n,
                               kBoundSamplesPerOrder * (n + kBoundExtraOrders));
}

DerivativeEstimates HosmDifferentiator::DoDifferentiate(std::span<const double> f,
                                                        double tau) const {
  const std::size_t n = f.size();
  const std::vector<double> reversed(f.rbegin(), f.rend());
  LipschitzChoice choice;
  if (std::isnan(options_.lipschitz)) {
    choice = ChooseLipschitz(options_, order_, pass_, f, reversed, tau);
  } else {
    choice.scale = options_.lipschitz;
  }
  const LipschitzSchedule forward_schedule{choice.scale, choice.profile};
  const LipschitzSchedule backward_schedule{choice.scale, choice.profile_reversed};
  HosmPass forward;
  pass_(options_, forward_schedule, f, tau, &forward);
  const std::size_t forward_converged =
      PassConvergenceIndex(forward, forward_schedule, order_);
  DerivativeEstimates out;
  if (direction_ == HosmDirection::kCausal) {
    out.value = std::move(forward.value);
    out.first = std::move(forward.first);
    out.second = std::move(forward.second);
    out.valid_begin = forward_converged;
    out.valid_end = n;
  } else {
    HosmPass backward;
    pass_(options_, backward_schedule, reversed, tau, &backward);
    const std::size_t backward_converged =
        PassConvergenceIndex(backward, backward_schedule, order_);
    out = BlendForwardBackward(forward, forward_converged, backward, backward_converged,
                               order_);
  }
  if (choice.profile.empty()) {
    out.lipschitz = choice.scale;
  } else {
    out.lipschitz_profile.resize(n);
    for (std::size_t k = 0; k < n; ++k) out.lipschitz_profile[k] = choice.scale * choice.profile[k];
    out.lipschitz = *std::max_element(out.lipschitz_profile.begin(), out.lipschitz_profile.end());
  }
  return out;
}

}  // namespace hosmid
