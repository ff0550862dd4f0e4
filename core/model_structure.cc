#include "core/model_structure.h"

#include <stdexcept>

#include <fmt/format.h>
#include <fmt/ranges.h>

namespace hosmid {

std::string_view ToString(ModelExtension extension) {
  switch (extension) {
    case ModelExtension::kOffsets: return "offsets";
    case ModelExtension::kBias: return "bias";
    case ModelExtension::kFriction: return "friction";
    case ModelExtension::kLag: return "lag";
    case ModelExtension::kDelay: return "delay";
    case ModelExtension::kGain: return "gain";
    case ModelExtension::kSaturation: return "saturation";
  }
  return "unknown";
}

ModelExtension ModelExtensionFromString(std::string_view name) {
  for (ModelExtension e : kAllModelExtensions) {
    if (ToString(e) == name) return e;
  }
  std::vector<std::string_view> known;
  for (ModelExtension e : kAllModelExtensions) known.push_back(ToString(e));
  throw std::invalid_argument(fmt::format("unknown model extension '{}' (known: {}, {}; or nominal)", name,
                                          fmt::join(known, ", "), kNoSprings));
}

std::vector<std::string_view> ExtensionParameterNames(ModelExtension extension) {
  std::vector<std::string_view> names;
  for (const ParameterInfo* info : ExtensionParameters(extension)) names.push_back(info->name);
  return names;
}

std::vector<ModelExtension> ModelStructure::Extensions() const {
  std::vector<ModelExtension> list;
  for (ModelExtension e : kAllModelExtensions) {
    if (Has(e)) list.push_back(e);
  }
  return list;
}

std::vector<std::string> ModelStructure::Names() const {
  std::vector<std::string> names;
  for (ModelExtension e : Extensions()) names.emplace_back(hosmid::ToString(e));
  return names;
}

std::vector<std::string> ModelStructure::Removed() const {
  return springs ? std::vector<std::string>{} : std::vector<std::string>{"springs"};
}

std::string ModelStructure::ToString() const {
  if (IsNominal() && springs) return "nominal";
  std::string s;
  for (const std::string& name : Names()) s += (s.empty() ? "" : "+") + name;
  if (!springs) {
    if (!s.empty()) s.push_back('+');
    s.append(kNoSprings);
  }
  return s;
}

std::vector<std::string_view> ModelStructure::ParameterNames() const {
  std::vector<std::string_view> names;
  for (ModelExtension e : Extensions()) {
    for (std::string_view n : ExtensionParameterNames(e)) names.push_back(n);
  }
  return names;
}

int ModelStructure::size() const {
  int n = 0;
  for (const ParameterInfo& info : kParameterTable) {
    n += info.kind == ParameterKind::kExtension && Has(info.extension) ? 1 : 0;
  }
  return n;
}

ModelStructure ModelStructure::Parse(std::string_view list) {
  ModelStructure s;
  if (list.empty() || list == "nominal") return s;
  std::size_t begin = 0;
  while (begin <= list.size()) {
    const std::size_t end = std::min(list.find(',', begin), list.size());
    const std::string_view name = list.substr(begin, end - begin);
    begin = end + 1;
    if (name == kNoSprings) {
      if (!s.springs) throw std::invalid_argument(fmt::format("'{}' given twice", name));
      s.springs = false;
      continue;
    }
    const ModelExtension e = ModelExtensionFromString(name);
    if (s.Has(e)) throw std::invalid_argument(fmt::format("model extension '{}' given twice", name));
    s.Set(e);
  }
  return s;
}

ModelStructure StructureOf(const Parameters& p) {
  ModelStructure s;
  for (ModelExtension e : kAllModelExtensions) {
    for (std::string_view name : ExtensionParameterNames(e)) {
      if (FindParameter(p, name).has_value()) s.Set(e);
    }
  }
  return s;
}

Parameters WithStructure(const Parameters& p, const ModelStructure& structure,
                         const StructureDefaults& defaults) {
  Parameters out = p;
  for (const ParameterInfo& info : kParameterTable) {
    if (info.kind != ParameterKind::kExtension) continue;
    std::optional<double>& slot = out.*info.optional;
    if (!structure.Has(info.extension)) {
      slot.reset();
      continue;
    }
    if (slot.has_value()) continue;
    if (info.optional == &Parameters::actuator_lag) {
      slot = defaults.actuator_lag_s;
    } else if (info.optional == &Parameters::tau1_limit) {
      slot = defaults.tau1_limit;
    } else if (info.optional == &Parameters::tau2_limit) {
      slot = defaults.tau2_limit;
    } else {
      slot = info.extension == ModelExtension::kGain ? 1.0 : 0.0;
    }
  }
  if (!structure.springs) out.k1 = out.k3 = 0.0;
  return out;
}

}  // namespace hosmid
