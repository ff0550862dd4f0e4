#include "experiments/hosmid/number_options.h"

#include <charconv>
#include <cmath>
#include <stdexcept>
#include <system_error>

#include <fmt/format.h>

namespace hosmid::cli {

std::optional<double> ParseNumber(std::string_view text) {
  while (!text.empty() && text.front() == ' ') text.remove_prefix(1);
  while (!text.empty() && text.back() == ' ') text.remove_suffix(1);
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  double value = 0.0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || error != std::errc() || end != text.data() + text.size() ||
      !std::isfinite(value)) {
    return std::nullopt;
  }
  return value;
}

double Positive(const std::string& option, const std::string& text, const char* unit) {
  const std::optional<double> v = ParseNumber(text);
  if (!v || *v <= 0.0) {
    throw std::invalid_argument(
        fmt::format("{} must be a positive number ({}), got '{}'", option, unit, text));
  }
  return *v;
}

}  // namespace hosmid::cli
