#include "estimators/strategy_options.h"

#include <cmath>

#include <fmt/format.h>

namespace hosmid {

bool ConditionLimitIsValid(double max_condition_number, std::string_view key, std::string* why) {
  if (max_condition_number > 1.0) return true;
  if (why != nullptr) *why = fmt::format("{} must be > 1, got {}", key, max_condition_number);
  return false;
}

bool PrefilterCutoffIsValid(double cutoff_hz, std::string_view key, std::string* why) {
  if (cutoff_hz >= 0.0 && std::isfinite(cutoff_hz)) return true;
  if (why != nullptr) *why = fmt::format("{} must be ≥ 0 (0 = off), got {}", key, cutoff_hz);
  return false;
}

}  // namespace hosmid
