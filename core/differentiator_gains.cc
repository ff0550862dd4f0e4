#include "core/differentiator_gains.h"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

namespace hosmid {
namespace {

// Recursive sequences λ0, λ1, …, docs/conventions.md §3
constexpr double kLevant2003[] = {1.1, 1.5, 2.0, 3.0, 5.0, 8.0};
constexpr double kLevantYu2018[] = {1.1, 1.5, 2.0, 3.0, 5.0, 7.0, 10.0, 12.0};

}  // namespace

std::string_view ToString(GainSet set) {
  switch (set) {
    case GainSet::kLevant2003: return "levant2003";
    case GainSet::kLevantYu2018: return "levant-yu2018";
    case GainSet::kUser: return "user";
  }
  return "unknown";
}

GainSet GainSetFromString(std::string_view name) {
  if (name == "levant2003") return GainSet::kLevant2003;
  if (name == "levant-yu2018") return GainSet::kLevantYu2018;
  if (name == "user") return GainSet::kUser;
  throw std::invalid_argument(fmt::format(
      "unknown gain set '{}'; known: levant2003, levant-yu2018, user", name));
}

int MaxOrder(GainSet set) {
  switch (set) {
    case GainSet::kLevant2003: return 5;
    case GainSet::kLevantYu2018: return 7;
    case GainSet::kUser: return kMaxDifferentiatorOrder;
  }
  return 0;
}

std::vector<double> RecursiveGains(GainSet set, int order) {
  if (set == GainSet::kUser) {
    throw std::invalid_argument("RecursiveGains: the 'user' gain set has no published values");
  }
  if (order < 1 || order > MaxOrder(set)) {
    throw std::invalid_argument(fmt::format("gain set {} supports orders 1 to {}, not {}",
                                            ToString(set), MaxOrder(set), order));
  }
  const double* source = set == GainSet::kLevant2003 ? kLevant2003 : kLevantYu2018;
  return std::vector<double>(source, source + order + 1);
}

std::vector<double> NonRecursiveGains(GainSet set, int order) {
  return RecursiveToNonRecursive(RecursiveGains(set, order));
}

std::vector<double> RecursiveToNonRecursive(const std::vector<double>& recursive) {
  std::string why;
  const int n = static_cast<int>(recursive.size()) - 1;
  if (!ValidGains(recursive, n, &why)) throw std::invalid_argument(why);
  std::vector<double> out(recursive.size());
  out[n] = recursive[n];
  for (int i = n - 1; i >= 0; --i) {
    out[i] = recursive[i] * std::pow(out[i + 1], static_cast<double>(i) / (i + 1));
  }
  return out;
}

std::vector<double> NonRecursiveToRecursive(const std::vector<double>& non_recursive) {
  std::string why;
  const int n = static_cast<int>(non_recursive.size()) - 1;
  if (!ValidGains(non_recursive, n, &why)) throw std::invalid_argument(why);
  std::vector<double> out(non_recursive.size());
  out[n] = non_recursive[n];
  for (int i = n - 1; i >= 0; --i) {
    out[i] = non_recursive[i] / std::pow(non_recursive[i + 1], static_cast<double>(i) / (i + 1));
  }
  return out;
}

bool ValidGains(const std::vector<double>& gains, int order, std::string* why) {
  auto fail = [why](std::string message) {
    if (why != nullptr) *why = std::move(message);
    return false;
  };
  if (order < 1 || order > kMaxDifferentiatorOrder) {
    return fail(fmt::format("differentiator order must be 1 to {}, got {}",
                            kMaxDifferentiatorOrder, order));
  }
  if (static_cast<int>(gains.size()) != order + 1) {
    return fail(fmt::format("order {} needs {} gains, got {}", order, order + 1, gains.size()));
  }
  for (std::size_t i = 0; i < gains.size(); ++i) {
    if (!std::isfinite(gains[i]) || gains[i] <= 0.0) {
      return fail(fmt::format("gain {} must be finite and positive, got {}", i, gains[i]));
    }
  }
  return true;
}

}  // namespace hosmid
