#ifndef HOSMID_ESTIMATORS_STRATEGY_OPTIONS_H_
#define HOSMID_ESTIMATORS_STRATEGY_OPTIONS_H_

// What every strategy's nested Options uses besides its fields: the field list that
// serves both JSON reading and writing (estimators/estimator_options.h) — the visitor is
// core's (core/options_visitor.h: OptionsVisitor, EnumNames, the Fields() convention) —
// and the checks its IsValid shares with the others.

#include <stdexcept>
#include <string>
#include <string_view>

#include "core/options_visitor.h"

namespace hosmid {

/// `options` if options.IsValid, else throws std::invalid_argument with the reason: what
/// a strategy's constructor does with its Options.
template <typename Options>
const Options& ValidatedOptions(const Options& options) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument(why);
  return options;
}

/// max_condition_number > 1; else `why` = "<key> must be > 1, got <value>".
bool ConditionLimitIsValid(double max_condition_number, std::string_view key, std::string* why);

/// A prefilter cutoff, Hz: 0 (off) or finite and > 0; else `why` = "<key> must be ≥ 0
/// (0 = off), got <value>".
bool PrefilterCutoffIsValid(double cutoff_hz, std::string_view key, std::string* why);

}  // namespace hosmid

#endif  // HOSMID_ESTIMATORS_STRATEGY_OPTIONS_H_
