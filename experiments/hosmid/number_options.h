#ifndef HOSMID_EXPERIMENTS_HOSMID_NUMBER_OPTIONS_H_
#define HOSMID_EXPERIMENTS_HOSMID_NUMBER_OPTIONS_H_

// Numeric option text of the `hosmid` subcommands, parsed so that every message is ours
// (docs/conventions.md §5: one clear stderr line naming the option).

#include <optional>
#include <string>
#include <string_view>

namespace hosmid::cli {

/// The whole of `text` (surrounding spaces and a leading '+' allowed) as a finite
/// double, or nullopt.
std::optional<double> ParseNumber(std::string_view text);

/// `text` as a number > 0; else throws std::invalid_argument "OPTION must be a positive
/// number (UNIT), got 'TEXT'".
double Positive(const std::string& option, const std::string& text, const char* unit);

}  // namespace hosmid::cli

#endif  // HOSMID_EXPERIMENTS_HOSMID_NUMBER_OPTIONS_H_
