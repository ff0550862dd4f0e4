#include "core/differentiator_options.h"

#include <array>
#include <cmath>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>

#include "core/options_json.h"
#include "core/order_selection.h"
#include "core/rts_smoother.h"

namespace hosmid {

namespace {

// HOSM orders start at 2: the accelerations are z2.
constexpr int kMinHosmOrder = 2;
// Savitzky–Golay polynomial degrees accepted: at least 2 (accelerations), at most 12.
constexpr int kMinSavitzkyGolayPolynomialOrder = 2;
constexpr int kMaxSavitzkyGolayPolynomialOrder = 12;

// The registered names, in the order of DifferentiatorKind.
constexpr std::array<const char*, 7> kKindNames = {"levant",       "filtering",
                                                   "savitzky-golay", "central-difference",
                                                   "rts-smoother", "kalman", "auto"};

bool Fail(std::string* why, std::string message) {
  if (why != nullptr) *why = std::move(message);
  return false;
}

// The checks of the HOSM differentiator `name` at the order n (empty: chosen from the
// record, automatic or best; `order_label` says which) with filtering order n_f (0:
// levant), in the order they have always been made.
bool HosmIsValid(std::string_view name, std::optional<int> order, std::string_view order_label,
                 int filtering_order, const HosmOptions& o, std::string* why) {
  if (order && (*order < kMinHosmOrder || *order > kMaxDifferentiatorOrder)) {
    return Fail(why, fmt::format("{} order must be {} to {} (accelerations need n >= 2), "
                                 "automatic or best, got {}",
                                 name, kMinHosmOrder, kMaxDifferentiatorOrder, *order));
  }
  if (!o.IsValid(why)) return false;
  // The orders chosen from a record are at most kHighestAutomaticOrder; for filtering the
  // total is then checked on n_f alone.
  int total = order.value_or(kHighestAutomaticOrder);
  if (name == "filtering") {
    if (filtering_order < 1) {
      return Fail(why, fmt::format("filtering order must be at least 1, got {}", filtering_order));
    }
    total = order.value_or(0) + filtering_order;
  }
  if (total > MaxOrder(o.gain_set)) {
    return Fail(why, fmt::format("{} order {}{} exceeds {} supported by gain set {}", name,
                                 order_label,
                                 name == "filtering"
                                     ? fmt::format(" + filtering order {}", filtering_order)
                                     : std::string(),
                                 MaxOrder(o.gain_set), ToString(o.gain_set)));
  }
  if (o.gain_set == GainSet::kUser) {
    if (!order) {
      return Fail(why, "user gains need an explicit order (they are per order), not automatic");
    }
    std::string reason;
    if (!ValidGains(o.user_gains, total, &reason)) return Fail(why, "user gains: " + reason);
  }
  return true;
}

bool ProcessNoiseFactorIsValid(double factor, std::string* why) {
  if (std::isfinite(factor) && factor > 0.0) return true;
  return Fail(why, fmt::format("process noise factor must be positive and finite, got {}", factor));
}

// The model order m of rts-smoother or kalman: empty (tuned) or 2 … 5; `best` is not one.
bool KalmanModelOrderIsValid(std::string_view name, std::optional<int> order, bool best,
                             std::string* why) {
  if (!best && (!order || (*order >= kMinRtsModelOrder && *order <= kMaxRtsModelOrder))) {
    return true;
  }
  return Fail(why, fmt::format("{} model order must be {} to {} (3 constant jerk, 4 "
                               "constant snap) or automatic, got {}",
                               name, kMinRtsModelOrder, kMaxRtsModelOrder,
                               best ? std::string("best") : std::to_string(*order)));
}

bool TunedKalmanNoiseIsValid(bool tuned, double factor, std::string* why) {
  if (!tuned || factor == 1.0) return true;
  return Fail(why, fmt::format("kalman at the automatic order tunes its own process noise; "
                               "a process noise factor ({}) needs an explicit model order",
                               factor));
}

// The mode offline with order best: rejected (best chooses among causal or
// forward-backward settings).
constexpr const char* kBestOfflineMessage =
    "order best chooses among causal or forward-backward HOSM settings; mode offline chooses "
    "its own HOSM candidate (use --mode causal or forward-backward with --order best)";

}  // namespace

// ---------------------------------------------------------------------------------------
// Names.

std::string_view ToString(DifferentiatorKind kind) { return kKindNames[static_cast<int>(kind)]; }

DifferentiatorKind DifferentiatorKindFromString(std::string_view name) {
  for (std::size_t i = 0; i < kKindNames.size(); ++i) {
    if (name == kKindNames[i]) return static_cast<DifferentiatorKind>(i);
  }
  throw std::invalid_argument(fmt::format("unknown differentiator '{}'; known: {}", name,
                                          fmt::join(kKindNames, ", ")));
}

bool IsHosm(DifferentiatorKind kind) {
  return kind == DifferentiatorKind::kLevant || kind == DifferentiatorKind::kFiltering;
}

std::string_view ToString(HosmDirection direction) {
  return direction == HosmDirection::kForwardBackward ? "forward-backward" : "causal";
}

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

std::string ToString(const OrderPolicy& order) {
  if (std::holds_alternative<AutomaticOrder>(order)) return "auto";
  if (std::holds_alternative<BestOrder>(order)) return "best";
  return std::to_string(std::get<FixedOrder>(order).order);
}

// ---------------------------------------------------------------------------------------
// The settings of one kind.

bool HosmOptions::operator==(const HosmOptions& o) const {
  const bool same_lipschitz =
      (std::isnan(lipschitz) && std::isnan(o.lipschitz)) || lipschitz == o.lipschitz;
  return discretization == o.discretization && same_lipschitz &&
         lipschitz_safety_factor == o.lipschitz_safety_factor &&
         refine_lipschitz == o.refine_lipschitz && lipschitz_profile == o.lipschitz_profile &&
         gain_set == o.gain_set && user_gains == o.user_gains;
}

bool HosmOptions::IsValid(std::string* why) const {
  if (!std::isnan(lipschitz) && !(std::isfinite(lipschitz) && lipschitz > 0.0)) {
    return Fail(why, fmt::format("Lipschitz constant L must be positive and finite (or "
                                 "automatic), got {}", lipschitz));
  }
  if (lipschitz_profile == LipschitzProfileUse::kOn && !std::isnan(lipschitz)) {
    return Fail(why, fmt::format("Lipschitz profile on needs the automatic L, but L = {} is given",
                                 lipschitz));
  }
  if (!(std::isfinite(lipschitz_safety_factor) && lipschitz_safety_factor > 0.0)) {
    return Fail(why, fmt::format("Lipschitz safety factor must be positive, got {}",
                                 lipschitz_safety_factor));
  }
  if (gain_set != GainSet::kUser && !user_gains.empty()) {
    return Fail(why, fmt::format("user gains given but the gain set is {}", ToString(gain_set)));
  }
  return true;
}

bool LevantOptions::IsValid(std::string* why) const {
  return HosmIsValid("levant", order, std::to_string(order), 0, hosm, why);
}

bool FilteringOptions::IsValid(std::string* why) const {
  return HosmIsValid("filtering", order, std::to_string(order), filtering_order, hosm, why);
}

bool SavitzkyGolayOptions::IsValid(std::string* why) const {
  const int p = polynomial_order;
  if (p < kMinSavitzkyGolayPolynomialOrder || p > kMaxSavitzkyGolayPolynomialOrder) {
    return Fail(why, fmt::format("Savitzky-Golay polynomial order must be {} to {}, got {}",
                                 kMinSavitzkyGolayPolynomialOrder,
                                 kMaxSavitzkyGolayPolynomialOrder, p));
  }
  if (window != 0 && (window < 0 || window % 2 == 0 || window <= p)) {
    return Fail(why, fmt::format("Savitzky-Golay window must be odd and larger than the "
                                 "polynomial order {} (or 0 = automatic), got {}",
                                 p, window));
  }
  return true;
}

bool CentralDifferenceOptions::IsValid(std::string*) const { return true; }

bool RtsSmootherOptions::IsValid(std::string* why) const {
  return ProcessNoiseFactorIsValid(process_noise_factor, why) &&
         KalmanModelOrderIsValid("rts-smoother", model_order, false, why);
}

bool KalmanOptions::IsValid(std::string* why) const {
  return ProcessNoiseFactorIsValid(process_noise_factor, why) &&
         TunedKalmanNoiseIsValid(!model_order, process_noise_factor, why) &&
         KalmanModelOrderIsValid("kalman", model_order, false, why);
}

bool AutoOptions::IsValid(std::string* why) const {
  return HosmIsValid("levant", std::nullopt, "auto", 0, levant, why);
}

DifferentiatorKind KindOf(const DifferentiatorSetting& setting) {
  return static_cast<DifferentiatorKind>(setting.index());
}

bool IsValid(const DifferentiatorSetting& setting, std::string* why) {
  return std::visit([why](const auto& s) { return s.IsValid(why); }, setting);
}

std::optional<int> OrderOf(const DifferentiatorSetting& setting) {
  if (const auto* s = std::get_if<LevantOptions>(&setting)) return s->order;
  if (const auto* s = std::get_if<FilteringOptions>(&setting)) return s->order;
  if (const auto* s = std::get_if<RtsSmootherOptions>(&setting)) return s->model_order;
  if (const auto* s = std::get_if<KalmanOptions>(&setting)) return s->model_order;
  return std::nullopt;
}

// ---------------------------------------------------------------------------------------
// The request.

bool DifferentiatorOptions::IsValid(std::string* why) const {
  if (!std::isfinite(skip_s) || skip_s < 0.0) {
    return Fail(why, fmt::format("skip must be finite and non-negative, got {} s", skip_s));
  }
  const std::string_view name = ToString(kind);
  const FixedOrder* fixed = std::get_if<FixedOrder>(&order);
  const std::optional<int> explicit_order =
      fixed != nullptr ? std::optional<int>(fixed->order) : std::nullopt;
  const bool automatic = std::holds_alternative<AutomaticOrder>(order);
  const bool best = std::holds_alternative<BestOrder>(order);
  if (kind == DifferentiatorKind::kAuto) {
    // auto chooses per channel between levant at the automatic order and the tuned
    // kalman filter (core/auto_differentiator.h); its levant branch takes the HOSM options.
    if (!automatic) {
      return Fail(why, "differentiator auto chooses its own order; name a differentiator "
                       "(levant, filtering, kalman, ...) for an explicit order or order best");
    }
    if (mode == DifferentiationMode::kForwardBackward) {
      return Fail(why, "differentiator auto is causal; use --mode offline for the best "
                       "non-causal estimate, or levant with --mode forward-backward");
    }
    if (!AutoOptions{hosm}.IsValid(why) || !ProcessNoiseFactorIsValid(process_noise_factor, why)) {
      return false;
    }
    if (process_noise_factor != 1.0) {
      return Fail(why, fmt::format("differentiator auto tunes its kalman branch's process noise "
                                   "itself; a process noise factor ({}) needs kalman with an "
                                   "explicit model order",
                                   process_noise_factor));
    }
    return true;
  }
  if (IsHosm(kind)) {
    if (best && mode == DifferentiationMode::kOffline) return Fail(why, kBestOfflineMessage);
    const int filtering = kind == DifferentiatorKind::kFiltering ? filtering_order : 0;
    if (!HosmIsValid(name, explicit_order, ToString(order), filtering, hosm, why)) return false;
  } else if (mode == DifferentiationMode::kForwardBackward) {
    return Fail(why, fmt::format("mode {} applies to levant and filtering only; {} is already "
                                 "non-causal (centred windows)",
                                 ToString(mode), name));
  }
  if (!ProcessNoiseFactorIsValid(process_noise_factor, why)) return false;
  const bool kalman_family =
      kind == DifferentiatorKind::kRtsSmoother || kind == DifferentiatorKind::kKalman;
  if (kind == DifferentiatorKind::kKalman &&
      !TunedKalmanNoiseIsValid(automatic, process_noise_factor, why)) {
    return false;
  }
  if (kalman_family && !KalmanModelOrderIsValid(name, explicit_order, best, why)) return false;
  if (kind == DifferentiatorKind::kSavitzkyGolay) return savitzky_golay.IsValid(why);
  return true;
}

void DifferentiatorOptions::Validate() const {
  std::string why;
  if (!IsValid(&why)) throw std::invalid_argument(why);
}

DifferentiatorSetting SettingOf(const DifferentiatorOptions& o) {
  o.Validate();
  if (o.mode == DifferentiationMode::kOffline) {
    throw std::invalid_argument(
        "mode offline chooses the differentiator from a record (DifferentiateRecording / "
        "ChooseOfflineDifferentiator, core/differentiate_recording.h); MakeDifferentiator needs "
        "causal or forward-backward");
  }
  const FixedOrder* fixed = std::get_if<FixedOrder>(&o.order);
  if (IsHosm(o.kind) && fixed == nullptr) {
    throw std::invalid_argument(
        "the automatic and the best order are chosen from a record (DifferentiateRecording / "
        "ResolveAutomaticOrder / ChooseHosmByReference, core/differentiate_recording.h); "
        "MakeDifferentiator needs a number");
  }
  const HosmDirection direction = o.mode == DifferentiationMode::kForwardBackward
                                      ? HosmDirection::kForwardBackward
                                      : HosmDirection::kCausal;
  const std::optional<int> model_order =
      fixed != nullptr ? std::optional<int>(fixed->order) : std::nullopt;
  switch (o.kind) {
    case DifferentiatorKind::kLevant: return LevantOptions{fixed->order, direction, o.hosm};
    case DifferentiatorKind::kFiltering:
      return FilteringOptions{fixed->order, o.filtering_order, direction, o.hosm};
    case DifferentiatorKind::kSavitzkyGolay: return o.savitzky_golay;
    case DifferentiatorKind::kCentralDifference: return CentralDifferenceOptions{};
    case DifferentiatorKind::kRtsSmoother:
      return RtsSmootherOptions{model_order, o.process_noise_factor};
    case DifferentiatorKind::kKalman: return KalmanOptions{model_order, o.process_noise_factor};
    case DifferentiatorKind::kAuto: break;
  }
  return AutoOptions{o.hosm};
}

namespace {

// OptionsFor, one alternative at a time.
struct RequestOf {
  DifferentiatorOptions* o;

  void Direction(HosmDirection d) const {
    o->mode = d == HosmDirection::kForwardBackward ? DifferentiationMode::kForwardBackward
                                                   : DifferentiationMode::kCausal;
  }
  void ModelOrder(std::optional<int> m, double process_noise_factor) const {
    o->order = m ? OrderPolicy(FixedOrder{*m}) : OrderPolicy(AutomaticOrder{});
    o->process_noise_factor = process_noise_factor;
  }
  void operator()(const LevantOptions& s) const {
    o->order = FixedOrder{s.order};
    Direction(s.direction);
    o->hosm = s.hosm;
  }
  void operator()(const FilteringOptions& s) const {
    o->order = FixedOrder{s.order};
    o->filtering_order = s.filtering_order;
    Direction(s.direction);
    o->hosm = s.hosm;
  }
  void operator()(const SavitzkyGolayOptions& s) const { o->savitzky_golay = s; }
  void operator()(const CentralDifferenceOptions&) const {}
  void operator()(const RtsSmootherOptions& s) const {
    ModelOrder(s.model_order, s.process_noise_factor);
  }
  void operator()(const KalmanOptions& s) const {
    ModelOrder(s.model_order, s.process_noise_factor);
  }
  void operator()(const AutoOptions& s) const {
    o->order = AutomaticOrder{};
    o->hosm = s.levant;
  }
};

}  // namespace

DifferentiatorOptions OptionsFor(const DifferentiatorSetting& setting) {
  DifferentiatorOptions o;
  o.kind = KindOf(setting);
  std::visit(RequestOf{&o}, setting);
  return o;
}

// ---------------------------------------------------------------------------------------
// The field list.

void Fields(OptionsVisitor& v, HosmOptions& o) {
  v.Field({.key = "discretization", .help = "euler (the paper's) | taylor (Livne-Levant, default)",
           .noun = "discretization"},
          o.discretization,
          EnumNames<Discretization>{{"euler", Discretization::kEuler},
                                    {"taylor", Discretization::kTaylor}});
  v.NumberOrNone({.key = "lipschitz",
                  .help = "L >= sup|f^(n+1)|, rad/s^(n+1); default: automatic from the record",
                  .check = FieldCheck::kPositive},
                 o.lipschitz);
  v.Field({.key = "lipschitz_safety",
           .help = "Automatic L: factor on the estimated bound of f^(n+1)",
           .check = FieldCheck::kPositive, .show_default = true},
          o.lipschitz_safety_factor);
  v.Field({.key = "refine_lipschitz",
           .help = "Automatic L: use factor x bound, without the forward-backward agreement search",
           .flag = "--no-lipschitz-refinement"},
          o.refine_lipschitz);
  v.Field({.key = "lipschitz_profile",
           .help = "Automatic L: time-varying L(t) auto (default: when the local bound varies > "
                   "10x) | on | off (one constant L)",
           .noun = "Lipschitz profile use"},
          o.lipschitz_profile,
          EnumNames<LipschitzProfileUse>{{"auto", LipschitzProfileUse::kAuto},
                                         {"on", LipschitzProfileUse::kOn},
                                         {"off", LipschitzProfileUse::kOff}});
  v.Field({.key = "gains",
           .help = "levant-yu2018 (default) | levant2003 | user (then --user-gains)",
           .noun = "gain set"},
          o.gain_set,
          EnumNames<GainSet>{{"levant-yu2018", GainSet::kLevantYu2018},
                             {"levant2003", GainSet::kLevant2003},
                             {"user", GainSet::kUser}});
  v.Field({.key = "user_gains",
           .help = "Non-recursive gains lambda~0,...,lambda~N for L = 1 (with --gains user)"},
          o.user_gains);
}

void Fields(OptionsVisitor& v, SavitzkyGolayOptions& o) {
  v.Field({.key = "sg_window", .help = "Savitzky-Golay window, samples (odd; 0 = automatic)",
           .check = FieldCheck::kNonNegative, .show_default = true},
          o.window);
  v.Field({.key = "sg_order", .help = "Savitzky-Golay polynomial order (>= 2)",
           .lowest = kMinSavitzkyGolayPolynomialOrder,
           .highest = kMaxSavitzkyGolayPolynomialOrder, .show_default = true},
          o.polynomial_order);
}

void Fields(OptionsVisitor& v, DifferentiatorOptions& o) {
  using K = DifferentiatorKind;
  v.Field({.key = "differentiator",
           .help = "Differentiator: levant | filtering | savitzky-golay | central-difference | "
                   "rts-smoother | kalman | auto (auto: per channel levant at the automatic "
                   "order at the sampling floor, else the tuned kalman filter)",
           .noun = "differentiator", .show_default = true},
          o.kind,
          EnumNames<K>{{kKindNames[0], K::kLevant},        {kKindNames[1], K::kFiltering},
                       {kKindNames[2], K::kSavitzkyGolay}, {kKindNames[3], K::kCentralDifference},
                       {kKindNames[4], K::kRtsSmoother},   {kKindNames[5], K::kKalman},
                       {kKindNames[6], K::kAuto}});
  // The order: an integer, or "auto" / "best" (the policy's words).
  static constexpr std::array<const char*, 2> kWords = {"auto", "best"};
  int number = 0;
  std::size_t word = kWords.size();
  if (const auto* fixed = std::get_if<FixedOrder>(&o.order)) number = fixed->order;
  if (std::holds_alternative<AutomaticOrder>(o.order)) word = 0;
  if (std::holds_alternative<BestOrder>(o.order)) word = 1;
  v.IntegerOrWord({.key = "order",
                   .help = "HOSM differentiator order n (2..7): estimates f .. f^(n); auto = "
                           "chosen from the record's noise and derivative bounds; best = the "
                           "order and filtering order closest to the record's RTS-smoothed "
                           "derivatives (about 10x slower); rts-smoother, kalman: the model "
                           "order (2..5, auto = tuned to the record)",
                   .lowest = kMinHosmOrder, .highest = kMaxDifferentiatorOrder,
                   .show_default = true},
                  number, kWords, word);
  if (word == 0) {
    o.order = AutomaticOrder{};
  } else if (word == 1) {
    o.order = BestOrder{};
  } else {
    o.order = FixedOrder{number};
  }
  v.Field({.key = "mode",
           .help = "causal | forward-backward (offline, non-causal) | offline (the best of "
                   "forward-backward HOSM, savitzky-golay and rts-smoother for the record, "
                   "chosen without the truth); default: causal, but offline for identify (there "
                   "--differentiator or --order without --mode selects that differentiator, "
                   "forward-backward for HOSM)",
           .noun = "differentiation mode"},
          o.mode,
          EnumNames<DifferentiationMode>{
              {"causal", DifferentiationMode::kCausal},
              {"forward-backward", DifferentiationMode::kForwardBackward},
              {"offline", DifferentiationMode::kOffline}});
  Fields(v, o.hosm);
  v.Field({.key = "filtering_order",
           .help = "Filtering order n_f of the filtering differentiator (n + n_f <= 7)",
           .check = FieldCheck::kPositive, .show_default = true},
          o.filtering_order);
  Fields(v, o.savitzky_golay);
  v.Field({.key = "process_noise_factor",
           .help = "rts-smoother, kalman at an explicit --order: factor on the process noise "
                   "q = B^2 tau of the record's own model",
           .check = FieldCheck::kPositive, .show_default = true},
          o.process_noise_factor);
  v.Field({.key = "skip", .help = "Minimum time excluded from the start of the valid window, s",
           .unit = "s", .check = FieldCheck::kNonNegative, .show_default = true},
          o.skip_s);
}

std::vector<std::string> ReadDifferentiatorOptionsJson(std::string_view json_text,
                                                       DifferentiatorOptions* options) {
  return ReadOptionsJson(
      json_text, [options](OptionsVisitor& v) { Fields(v, *options); }, "differentiator options");
}

std::string DifferentiatorOptionsToJson(const DifferentiatorOptions& options) {
  DifferentiatorOptions copy = options;
  return OptionsToJson([&copy](OptionsVisitor& v) { Fields(v, copy); });
}

}  // namespace hosmid
