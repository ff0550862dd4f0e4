#include "estimators/parameter_constraints.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "core/parameters.h"

namespace hosmid {

namespace {

// The comma-separated entries of a list ("" = none).
std::vector<std::string> Entries(std::string_view list) {
  std::vector<std::string> out;
  std::size_t begin = 0;
  while (begin < list.size()) {
    const std::size_t end = std::min(list.find(',', begin), list.size());
    out.emplace_back(list.substr(begin, end - begin));
    begin = end + 1;
  }
  return out;
}

double ParseNumber(const std::string& text, const std::string& what) {
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size() || std::isnan(v)) {
    throw std::invalid_argument(fmt::format("{}: '{}' is not a number", what, text));
  }
  return v;
}

void CheckName(const std::string& name, const std::string& entry) {
  if (FindParameterInfo(name) == nullptr) {
    throw std::invalid_argument(fmt::format("'{}': unknown parameter '{}' (known: {})", entry, name,
                                            fmt::join(kAllParameterNames, ", ")));
  }
}

}  // namespace

std::map<std::string, double> ParseFixedParameters(std::string_view list) {
  std::map<std::string, double> out;
  for (const std::string& entry : Entries(list)) {
    const std::size_t eq = entry.find('=');
    if (eq == std::string::npos) throw std::invalid_argument(fmt::format("'{}': expected NAME=VALUE", entry));
    const std::string name = entry.substr(0, eq);
    CheckName(name, entry);
    const double v = ParseNumber(entry.substr(eq + 1), "fixed " + name);
    if (!std::isfinite(v)) throw std::invalid_argument(fmt::format("fixed {}: value must be finite", name));
    out[name] = v;
  }
  return out;
}

std::string FormatFixedParameters(const std::map<std::string, double>& fixed) {
  std::string s;
  for (const auto& [name, value] : fixed) s += fmt::format("{}{}={}", s.empty() ? "" : ",", name, value);
  return s;
}

std::map<std::string, ParameterBound> ParseParameterBounds(std::string_view list) {
  std::map<std::string, ParameterBound> out;
  for (const std::string& entry : Entries(list)) {
    const std::size_t eq = entry.find('=');
    const std::size_t colon = eq == std::string::npos ? eq : entry.find(':', eq);
    if (colon == std::string::npos) throw std::invalid_argument(fmt::format("'{}': expected NAME=LO:HI", entry));
    const std::string name = entry.substr(0, eq);
    CheckName(name, entry);
    const double lo = ParseNumber(entry.substr(eq + 1, colon - eq - 1), "bound " + name);
    const double hi = ParseNumber(entry.substr(colon + 1), "bound " + name);
    if (!(lo < hi)) throw std::invalid_argument(fmt::format("bound {}: lower {} is not below upper {}", name, lo, hi));
    out[name] = {lo, hi};
  }
  return out;
}

std::string FormatParameterBounds(const std::map<std::string, ParameterBound>& bounds) {
  std::string s;
  for (const auto& [name, b] : bounds) s += fmt::format("{}{}={}:{}", s.empty() ? "" : ",", name, b.first, b.second);
  return s;
}

}  // namespace hosmid
