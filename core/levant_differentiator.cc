#include "core/levant_differentiator.h"

#include <stdexcept>

#include <fmt/format.h>

namespace hosmid {

std::string_view ToString(Discretization discretization) {
  return discretization == Discretization::kEuler ? "euler" : "taylor";
}

Discretization DiscretizationFromString(std::string_view name) {
  if (name == "euler") return Discretization::kEuler;
  if (name == "taylor") return Discretization::kTaylor;
  throw std::invalid_argument(
      fmt::format("unknown discretization '{}'; known: euler, taylor", name));
}

namespace internal {

std::vector<double> ResolveGains(GainSet set, const std::vector<double>& user_gains, int order) {
  if (set != GainSet::kUser) return NonRecursiveGains(set, order);
  std::string why;
  if (!ValidGains(user_gains, order, &why)) throw std::invalid_argument(why);
  return user_gains;
}

}  // namespace internal
}  // namespace hosmid
