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

bool Parameters::IsValid(std::string* why) const {
  auto fail = [why](std::string message) {
    if (why != nullptr) *why = std::move(message);
    return false;
  };
  const ParameterVector v = ToVector(*this);
  for (int i = 0; i < 7; ++i) {
    if (!std::isfinite(v[i])) {
      return fail(fmt::format("parameter {} is not finite ({})", kParameterNames[i], v[i]));
    }
  }
  if (h <= 0.0) return fail(fmt::format("h must be positive, got {}", h));
  if (Jy <= 0.0) return fail(fmt::format("Jy must be positive, got {}", Jy));
  if (Jz <= 0.0) return fail(fmt::format("Jz must be positive, got {}", Jz));
  if (D.has_value()) {
    if (!std::isfinite(*D)) return fail(fmt::format("parameter D is not finite ({})", *D));
    if (Jz - *D <= 0.0) {
      return fail(fmt::format("Jz - D must be positive (yaw inertia at 90 deg), got "
                              "Jz = {}, D = {}",
                              Jz, *D));
    }
  }
  const std::pair<const char*, const std::optional<double>*> extensions[] = {
      {"theta_offset", &theta_offset}, {"psi_offset", &psi_offset}, {"tau1_bias", &tau1_bias},
      {"tau2_bias", &tau2_bias},       {"coulomb1", &coulomb1},     {"coulomb2", &coulomb2},
      {"actuator_lag", &actuator_lag}};
  for (const auto& [name, value] : extensions) {
    if (value->has_value() && !std::isfinite(**value)) {
      return fail(fmt::format("parameter {} is not finite ({})", name, **value));
    }
  }
  for (const auto& [name, value] : {std::pair{"coulomb1", &coulomb1}, std::pair{"coulomb2", &coulomb2},
                                    std::pair{"actuator_lag", &actuator_lag}}) {
    if (value->has_value() && **value < 0.0) {
      return fail(fmt::format("{} must be >= 0, got {}", name, **value));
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
  v << p.h, p.Jy, p.Jz, p.k1, p.k2, p.k3, p.k4;
  return v;
}

Parameters FromVector(const ParameterVector& v) {
  Parameters p;
  p.h = v[0];
  p.Jy = v[1];
  p.Jz = v[2];
  p.k1 = v[3];
  p.k2 = v[4];
  p.k3 = v[5];
  p.k4 = v[6];
  return p;
}

double ParameterByName(const Parameters& p, std::string_view name) {
  const ParameterVector v = ToVector(p);
  for (int i = 0; i < 7; ++i) {
    if (kParameterNames[i] == name) return v[i];
  }
  if (name == "D") return p.inertia_difference();
  throw std::invalid_argument(fmt::format("unknown parameter name '{}'", name));
}

namespace {

// The optional slots of kAllParameterNames (D and the extensions), by index − 7.
// (const or not: P = Parameters or const Parameters).
template <typename P>
auto OptionalSlot(P& p, std::size_t index) -> decltype(&p.D) {
  decltype(&p.D) slots[8] = {&p.D,         &p.theta_offset, &p.psi_offset,
                                     &p.tau1_bias, &p.tau2_bias,    &p.coulomb1,
                                     &p.coulomb2,  &p.actuator_lag};
  return slots[index - 7];
}

std::size_t ParameterIndex(std::string_view name) {
  for (std::size_t i = 0; i < kAllParameterNames.size(); ++i) {
    if (kAllParameterNames[i] == name) return i;
  }
  throw std::invalid_argument(fmt::format("unknown parameter '{}' (known: {})", name,
                                          fmt::join(kAllParameterNames, ", ")));
}

}  // namespace

std::optional<double> FindParameter(const Parameters& p, std::string_view name) {
  const std::size_t i = ParameterIndex(name);
  if (i < 7) return ToVector(p)[static_cast<Eigen::Index>(i)];
  return *OptionalSlot(p, i);
}

void SetParameter(Parameters* p, std::string_view name, double value) {
  const std::size_t i = ParameterIndex(name);
  if (i < 7) {
    double* slots[7] = {&p->h, &p->Jy, &p->Jz, &p->k1, &p->k2, &p->k3, &p->k4};
    *slots[i] = value;
  } else {
    *OptionalSlot(*p, i) = value;
  }
}

void ClearParameter(Parameters* p, std::string_view name) {
  const std::size_t i = ParameterIndex(name);
  if (i < 7) throw std::invalid_argument(fmt::format("parameter '{}' cannot be unset", name));
  OptionalSlot(*p, i)->reset();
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
  double* slots[7] = {&p.h, &p.Jy, &p.Jz, &p.k1, &p.k2, &p.k3, &p.k4};
  bool seen[7] = {};
  for (const auto& [key, value] : object->items()) {
    if (!value.is_number()) {
      throw std::invalid_argument(fmt::format("parameter '{}' must be a number", key));
    }
    if (key == "friction_velocity") {
      p.friction_velocity = value.get<double>();
      continue;
    }
    bool known = false;
    for (int i = 0; i < 7; ++i) {
      if (kParameterNames[i] == key) {
        *slots[i] = value.get<double>();
        seen[i] = known = true;
      }
    }
    for (std::size_t i = 7; i < kAllParameterNames.size() && !known; ++i) {
      if (kAllParameterNames[i] == key) {
        *OptionalSlot(p, i) = value.get<double>();
        known = true;
      }
    }
    if (!known) {
      throw std::invalid_argument(fmt::format("unknown parameter key '{}' (known: {}, friction_velocity)",
                                              key, fmt::join(kAllParameterNames, ", ")));
    }
  }
  for (int i = 0; i < 7; ++i) {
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
  const ParameterVector v = ToVector(p);
  for (int i = 0; i < 7; ++i) j[std::string(kParameterNames[i])] = v[i];
  for (std::size_t i = 7; i < kAllParameterNames.size(); ++i) {
    const std::optional<double>& slot = *OptionalSlot(p, i);
    if (slot.has_value()) j[std::string(kAllParameterNames[i])] = *slot;
  }
  if (p.coulomb1.has_value() || p.coulomb2.has_value() ||
      p.friction_velocity != Parameters::kDefaultFrictionVelocity) {
    j["friction_velocity"] = p.friction_velocity;
  }
  return j.dump(2);
}

}  // namespace hosmid
