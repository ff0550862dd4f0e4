#include "core/model_structure.h"

#include <stdexcept>

#include <fmt/format.h>

namespace hosmid {

std::string_view ToString(ModelExtension extension) {
  switch (extension) {
    case ModelExtension::kOffsets: return "offsets";
    case ModelExtension::kBias: return "bias";
    case ModelExtension::kFriction: return "friction";
    case ModelExtension::kLag: return "lag";
  }
  return "unknown";
}

ModelExtension ModelExtensionFromString(std::string_view name) {
  for (ModelExtension e : kAllModelExtensions) {
    if (ToString(e) == name) return e;
  }
  throw std::invalid_argument(fmt::format(
      "unknown model extension '{}' (known: offsets, bias, friction, lag; or nominal)", name));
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

std::string ModelStructure::ToString() const {
  if (IsNominal()) return "nominal";
  std::string s;
  for (const std::string& name : Names()) s += (s.empty() ? "" : "+") + name;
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
    const ModelExtension e = ModelExtensionFromString(name);
    if (s.Has(e)) throw std::invalid_argument(fmt::format("model extension '{}' given twice", name));
    s.Set(e);
    begin = end + 1;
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
                         double default_lag_s) {
  Parameters out = p;
  for (ModelExtension e : kAllModelExtensions) {
    for (std::string_view name : ExtensionParameterNames(e)) {
      const std::optional<double> value = FindParameter(p, name);
      if (structure.Has(e)) {
        SetParameter(&out, name, value.value_or(e == ModelExtension::kLag ? default_lag_s : 0.0));
      } else {
        ClearParameter(&out, name);
      }
    }
  }
  return out;
}

}  // namespace hosmid
