#include "core/parameters.h"

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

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

Parameters ParametersFromJson(std::string_view json_text) {
  nlohmann::json root;
  try {
    root = nlohmann::json::parse(json_text);
  } catch (const nlohmann::json::parse_error& e) {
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
    if (key == "D") {
      p.D = value.get<double>();
      continue;
    }
    bool known = false;
    for (int i = 0; i < 7; ++i) {
      if (kParameterNames[i] == key) {
        *slots[i] = value.get<double>();
        seen[i] = known = true;
      }
    }
    if (!known) {
      throw std::invalid_argument(fmt::format(
          "unknown parameter key '{}' (known: h, Jy, Jz, k1, k2, k3, k4, D)", key));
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
  std::ifstream in(path);
  if (!in) {
    throw std::invalid_argument(fmt::format("cannot open parameters file '{}'", path.string()));
  }
  std::stringstream buffer;
  buffer << in.rdbuf();
  try {
    return ParametersFromJson(buffer.str());
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(fmt::format("{}: {}", path.string(), e.what()));
  }
}

std::string ParametersToJson(const Parameters& p) {
  nlohmann::ordered_json j;
  const ParameterVector v = ToVector(p);
  for (int i = 0; i < 7; ++i) j[std::string(kParameterNames[i])] = v[i];
  if (p.D.has_value()) j["D"] = *p.D;
  return j.dump(2);
}

}  // namespace hosmid
