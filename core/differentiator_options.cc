#include "core/differentiator_options.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>

#include "core/differentiator.h"
#include "core/rts_smoother.h"

namespace hosmid {

namespace {

// HOSM orders start at 2: the accelerations are z2.
constexpr int kMinHosmOrder = 2;
// Savitzky–Golay polynomial degrees accepted: at least 2 (accelerations), at most 12.
constexpr int kMinSavitzkyGolayPolynomialOrder = 2;
constexpr int kMaxSavitzkyGolayPolynomialOrder = 12;

}  // namespace

std::string_view ToString(DifferentiationMode mode) {
  switch (mode) {
    case DifferentiationMode::kForwardBackward: return "forward-backward";
    case DifferentiationMode::kOffline: return "offline";
    case DifferentiationMode::kCausal: break;
  }
  return "causal";
}

DifferentiationMode DifferentiationModeFromString(std::string_view name) {
  if (name == "causal") return DifferentiationMode::kCausal;
  if (name == "forward-backward") return DifferentiationMode::kForwardBackward;
  if (name == "offline") return DifferentiationMode::kOffline;
  throw std::invalid_argument(fmt::format(
      "unknown differentiation mode '{}'; known: causal, forward-backward, offline", name));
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

bool IsHosmDifferentiator(std::string_view name) { return name == "levant" || name == "filtering"; }

bool DifferentiatorOptions::operator==(const DifferentiatorOptions& o) const {
  const bool same_lipschitz =
      (std::isnan(lipschitz) && std::isnan(o.lipschitz)) || lipschitz == o.lipschitz;
  return name == o.name && order == o.order && discretization == o.discretization &&
         same_lipschitz && lipschitz_safety_factor == o.lipschitz_safety_factor &&
         refine_lipschitz == o.refine_lipschitz && lipschitz_profile == o.lipschitz_profile &&
         mode == o.mode && filtering_order == o.filtering_order && gain_set == o.gain_set &&
         user_gains == o.user_gains && savitzky_golay_window == o.savitzky_golay_window &&
         savitzky_golay_polynomial_order == o.savitzky_golay_polynomial_order &&
         process_noise_factor == o.process_noise_factor && skip_s == o.skip_s;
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
  if (name == "auto") {
    // auto chooses per channel between levant at the automatic order and the tuned
    // kalman filter (core/auto_differentiator.h); its levant branch takes these options.
    if (order != kAutomaticOrder) {
      return fail("differentiator auto chooses its own order; name a differentiator (levant, "
                  "filtering, kalman, ...) for an explicit order or order best");
    }
    if (mode == DifferentiationMode::kForwardBackward) {
      return fail("differentiator auto is causal; use --mode offline for the best non-causal "
                  "estimate, or levant with --mode forward-backward");
    }
    DifferentiatorOptions levant = *this;
    levant.name = "levant";
    levant.mode = DifferentiationMode::kCausal;
    return levant.IsValid(why);
  }
  if (IsHosmDifferentiator(name)) {
    if (order != kAutomaticOrder && order != kBestOrder &&
        (order < kMinHosmOrder || order > kMaxDifferentiatorOrder)) {
      return fail(fmt::format("{} order must be {} to {} (accelerations need n >= 2), "
                              "automatic or best, got {}",
                              name, kMinHosmOrder, kMaxDifferentiatorOrder, order));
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
    if (order == kBestOrder && mode == DifferentiationMode::kOffline) {
      return fail("order best chooses among causal or forward-backward HOSM settings; mode "
                  "offline chooses its own HOSM candidate (use --mode causal or "
                  "forward-backward with --order best)");
    }
    // The automatic and the best order are at most kHighestAutomaticOrder.
    int total = order == kAutomaticOrder || order == kBestOrder ? kHighestAutomaticOrder : order;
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
      if (order == kAutomaticOrder || order == kBestOrder) {
        return fail("user gains need an explicit order (they are per order), not automatic");
      }
      std::string reason;
      if (!ValidGains(user_gains, total, &reason)) return fail("user gains: " + reason);
    } else if (!user_gains.empty()) {
      return fail(fmt::format("user gains given but the gain set is {}", ToString(gain_set)));
    }
  } else if (mode == DifferentiationMode::kForwardBackward) {
    return fail(fmt::format("mode {} applies to levant and filtering only; {} is already "
                            "non-causal (centred windows)",
                            ToString(mode), name));
  }
  if (!(std::isfinite(process_noise_factor) && process_noise_factor > 0.0)) {
    return fail(fmt::format("process noise factor must be positive and finite, got {}",
                            process_noise_factor));
  }
  if (name == "kalman" && order == kAutomaticOrder && process_noise_factor != 1.0) {
    return fail(fmt::format("kalman at the automatic order tunes its own process noise; "
                            "a process noise factor ({}) needs an explicit model order",
                            process_noise_factor));
  }
  if ((name == "rts-smoother" || name == "kalman") && order != kAutomaticOrder &&
      (order < kMinRtsModelOrder || order > kMaxRtsModelOrder)) {
    return fail(fmt::format("{} model order must be {} to {} (3 constant jerk, 4 "
                            "constant snap) or automatic, got {}",
                            name, kMinRtsModelOrder, kMaxRtsModelOrder, order));
  }
  if (name == "savitzky-golay") {
    const int p = savitzky_golay_polynomial_order;
    if (p < kMinSavitzkyGolayPolynomialOrder || p > kMaxSavitzkyGolayPolynomialOrder) {
      return fail(fmt::format("Savitzky-Golay polynomial order must be {} to {}, got {}",
                              kMinSavitzkyGolayPolynomialOrder, kMaxSavitzkyGolayPolynomialOrder, p));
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

}  // namespace hosmid
