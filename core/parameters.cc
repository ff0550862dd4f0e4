#include "core/parameters.h"

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "core/file_checks.h"

namespace hosmid {

Parameters Parameters::Paper() {
  Parameters p;
  p.h = 0.44;
  p.Jy = 7e-4;
  p.Jz = 9e-4;
  p.k1 = 4e-3;
  p.k2 = 3.1e-3;
  p.k3 = 4e-3;
  p.k4 = 3.1e-3;
  return p;
}

const ParameterInfo* FindParameterInfo(std::string_view name) {
  for (const ParameterInfo& info : kParameterTable) {
    if (info.name == name) return &info;
  }
  return nullptr;
}

const ParameterInfo& ParameterInfoOf(std::string_view name) {
  if (const ParameterInfo* info = FindParameterInfo(name)) return *info;
  throw std::invalid_argument(fmt::format("unknown parameter '{}' (known: {})", name,
                                          fmt::join(kAllParameterNames, ", ")));
}

bool IsCoreParameter(std::string_view name) {
  const ParameterInfo* info = FindParameterInfo(name);
  return info != nullptr && info->kind == ParameterKind::kCore;
}

std::vector<const ParameterInfo*> ExtensionParameters(ModelExtension extension) {
  std::vector<const ParameterInfo*> rows;
  for (const ParameterInfo& info : kParameterTable) {
    if (info.kind == ParameterKind::kExtension && info.extension == extension) rows.push_back(&info);
  }
  return rows;
}

bool Parameters::IsValid(std::string* why) const {
  auto fail = [why](std::string message) {
    if (why != nullptr) *why = std::move(message);
    return false;
  };
  for (const ParameterInfo& info : kParameterTable) {
    const std::optional<double> v = info.core != nullptr ? std::optional<double>(this->*info.core) : this->*info.optional;
    if (v.has_value() && !std::isfinite(*v)) return fail(fmt::format("parameter {} is not finite ({})", info.name, *v));
  }
  if (h <= 0.0) return fail(fmt::format("h must be positive, got {}", h));
  if (Jy <= 0.0) return fail(fmt::format("Jy must be positive, got {}", Jy));
  if (Jz <= 0.0) return fail(fmt::format("Jz must be positive, got {}", Jz));
  if (D.has_value() && Jz - *D <= 0.0) {
    return fail(fmt::format("Jz - D must be positive (yaw inertia at 90 deg), got "
                            "Jz = {}, D = {}",
                            Jz, *D));
  }
  // The extensions that cannot be negative (Coulomb torques, the lag; 0 = no lag) or
  // must be positive (gains, limits).
  for (const ParameterInfo& info : kParameterTable) {
    if (info.kind != ParameterKind::kExtension) continue;
    const std::optional<double>& v = this->*info.optional;
    if (!v.has_value()) continue;
    if (info.sign == ParameterSign::kNonnegative && *v < 0.0) {
      return fail(fmt::format("{} must be >= 0, got {}", info.name, *v));
    }
    if (info.sign == ParameterSign::kPositive && !(*v > 0.0)) {
      return fail(fmt::format("{} must be > 0, got {}", info.name, *v));
    }
  }
  if (!(friction_velocity > 0.0 && std::isfinite(friction_velocity))) {
    return fail(fmt::format("friction_velocity must be positive, got {}", friction_velocity));
  }
  return true;
}

void Parameters::Validate() const {
  std::string why;
  if (!IsValid(&why)) throw std::invalid_argument("invalid parameters: " + why);
}

ParameterVector ToVector(const Parameters& p) {
  ParameterVector v;
  for (std::size_t i = 0; i < kCoreParameterCount; ++i) v[static_cast<Eigen::Index>(i)] = p.*kParameterTable[i].core;
  return v;
}

Parameters FromVector(const ParameterVector& v) {
  Parameters p;
  for (std::size_t i = 0; i < kCoreParameterCount; ++i) p.*kParameterTable[i].core = v[static_cast<Eigen::Index>(i)];
  return p;
}

double ParameterByName(const Parameters& p, std::string_view name) {
  const ParameterInfo* info = FindParameterInfo(name);
  if (info != nullptr && info->kind == ParameterKind::kCore) return p.*info->core;
  if (name == "D") return p.inertia_difference();
  throw std::invalid_argument(fmt::format("unknown parameter name '{}'", name));
}

std::optional<double> FindParameter(const Parameters& p, std::string_view name) {
  const ParameterInfo& info = ParameterInfoOf(name);
  return info.core != nullptr ? std::optional<double>(p.*info.core) : p.*info.optional;
}

void SetParameter(Parameters* p, std::string_view name, double value) {
  const ParameterInfo& info = ParameterInfoOf(name);
  if (info.core != nullptr) {
    p->*info.core = value;
  } else {
    p->*info.optional = value;
  }
}

void ClearParameter(Parameters* p, std::string_view name) {
  const ParameterInfo& info = ParameterInfoOf(name);
  if (info.core != nullptr) throw std::invalid_argument(fmt::format("parameter '{}' cannot be unset", name));
  (p->*info.optional).reset();
}

Parameters ParametersFromJson(std::string_view json_text) {
  nlohmann::json root;
  try {
    root = nlohmann::json::parse(json_text);
  } catch (const nlohmann::json::exception& e) {  // parse_error; out_of_range: a number beyond a double
    throw std::invalid_argument(fmt::format("parameters JSON does not parse: {}", e.what()));
  }
  const nlohmann::json* object = &root;
  if (root.is_object() && root.contains("parameters")) object = &root.at("parameters");
  if (!object->is_object()) {
    throw std::invalid_argument("parameters JSON must be an object with keys h, Jy, Jz, k1..k4");
  }
  Parameters p;
  std::array<bool, kCoreParameterCount> seen{};
  for (const auto& [key, value] : object->items()) {
    if (!value.is_number()) {
      throw std::invalid_argument(fmt::format("parameter '{}' must be a number", key));
    }
    if (key == "friction_velocity") {
      p.friction_velocity = value.get<double>();
      continue;
    }
    const ParameterInfo* info = FindParameterInfo(key);
    if (info == nullptr) {
      throw std::invalid_argument(fmt::format("unknown parameter key '{}' (known: {}, friction_velocity)",
                                              key, fmt::join(kAllParameterNames, ", ")));
    }
    SetParameter(&p, key, value.get<double>());
    if (info->kind == ParameterKind::kCore) seen[static_cast<std::size_t>(info - kParameterTable.data())] = true;
  }
  for (std::size_t i = 0; i < kCoreParameterCount; ++i) {
    if (!seen[i]) {
      throw std::invalid_argument(
          fmt::format("parameters JSON lacks the key '{}'", kParameterNames[i]));
    }
  }
  p.Validate();
  return p;
}

Parameters ReadParametersJson(const std::filesystem::path& path) {
  const std::string text = ReadSmallTextFile(path, "parameters file");
  try {
    return ParametersFromJson(text);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(fmt::format("{}: {}", path.string(), e.what()));
  }
}

std::string ParametersToJson(const Parameters& p) {
  nlohmann::ordered_json j;
  for (const ParameterInfo& info : kParameterTable) {
    const std::optional<double> v = FindParameter(p, info.name);
    if (v.has_value()) j[std::string(info.name)] = *v;
  }
  if (p.coulomb1.has_value() || p.coulomb2.has_value() ||
      p.friction_velocity != Parameters::kDefaultFrictionVelocity) {
    j["friction_velocity"] = p.friction_velocity;
  }
  return j.dump(2);
}

}  // namespace hosmid
