#ifndef HOSMID_ESTIMATORS_PARAMETER_CONSTRAINTS_H_
#define HOSMID_ESTIMATORS_PARAMETER_CONSTRAINTS_H_

// Fixed and bounded parameters as text: identify's --fix NAME=VALUE and --bound
// NAME=LO:HI, and the config JSON's output_error.fixed / output_error.bounds (the same
// entries, comma-separated). Names are kAllParameterNames entries (core/parameters.h),
// values SI units.

#include <map>
#include <string>
#include <string_view>

#include "solvers/output_error_fit.h"

namespace hosmid {

/// "NAME=VALUE,NAME=VALUE" (identify's --fix syntax; "" = none) as a map; throws
/// std::invalid_argument on a malformed entry, an unknown name or a non-number.
std::map<std::string, double> ParseFixedParameters(std::string_view list);
std::string FormatFixedParameters(const std::map<std::string, double>& fixed);
/// "NAME=LO:HI,…" (identify's --bound syntax) as a map; LO or HI may be -inf / inf.
std::map<std::string, ParameterBound> ParseParameterBounds(std::string_view list);
std::string FormatParameterBounds(const std::map<std::string, ParameterBound>& bounds);

}  // namespace hosmid

#endif  // HOSMID_ESTIMATORS_PARAMETER_CONSTRAINTS_H_
