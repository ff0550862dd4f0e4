#include "estimators/differentiator_request.h"

#include <variant>
#include <vector>

#include "core/options_visitor.h"

namespace hosmid {

DifferentiatorOptions DefaultDifferentiateDifferentiatorOptions() {
  DifferentiatorOptions d;
  d.kind = DifferentiatorKind::kAuto;
  d.order = AutomaticOrder{};
  return d;
}

DifferentiatorOptions DefaultIdentifyDifferentiatorOptions() {
  DifferentiatorOptions d;
  d.order = AutomaticOrder{};
  d.mode = DifferentiationMode::kOffline;
  return d;
}

DifferentiatorOptions DefaultDifferentiatorGivesWay(DifferentiatorOptions options,
                                                    bool hosm_setting_given) {
  if (options.kind != DifferentiatorKind::kAuto) return options;
  if (hosm_setting_given || !std::holds_alternative<AutomaticOrder>(options.order) ||
      options.mode == DifferentiationMode::kForwardBackward) {
    options.kind = DifferentiatorKind::kLevant;
  }
  return options;
}

DifferentiatorOptions WithExplicitDifferentiatorChoice(DifferentiatorOptions options,
                                                       bool name_or_order_given, bool mode_given) {
  if (!name_or_order_given || mode_given || options.mode != DifferentiationMode::kOffline) {
    return options;
  }
  options.mode = IsHosm(options.kind) ? DifferentiationMode::kForwardBackward
                                      : DifferentiationMode::kCausal;
  return options;
}

bool NamesHosmSetting(const DifferentiatorRequest& request) {
  HosmOptions hosm;
  std::vector<std::string> keys = FieldKeys([&hosm](OptionsVisitor& v) { Fields(v, hosm); });
  keys.emplace_back("order");
  keys.emplace_back("filtering_order");
  for (const std::string& key : keys) {
    if (request.Given(key)) return true;
  }
  return false;
}

DifferentiatorOptions DifferentiateOptionsFor(const DifferentiatorRequest& request) {
  DifferentiatorOptions options = request.options;
  if (!request.Given("differentiator")) {
    options = DefaultDifferentiatorGivesWay(options, NamesHosmSetting(request));
  }
  options.Validate();
  return options;
}

bool NamesDifferentiatorOrOrder(const DifferentiatorRequest& request) {
  return request.Given("differentiator") || request.Given("order");
}

DifferentiatorOptions IdentifyOptionsFor(const DifferentiatorRequest& request) {
  DifferentiatorOptions options = WithExplicitDifferentiatorChoice(
      request.options, NamesDifferentiatorOrOrder(request), request.Given("mode"));
  options.Validate();
  return options;
}

}  // namespace hosmid
