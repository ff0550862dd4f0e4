#ifndef HOSMID_CORE_OPTIONS_JSON_H_
#define HOSMID_CORE_OPTIONS_JSON_H_

// JSON reading and writing of any options struct through its Fields() (core/options_visitor.h):
// one JSON object, a key per field (nested structs as nested objects), unknown keys
// rejected. The differentiator options (core/differentiator_options.h:
// ReadDifferentiatorOptionsJson) and the estimators' options
// (estimators/estimator_options.h) use it.

#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "core/options_visitor.h"

namespace hosmid {

/// Reads the JSON object `text` into the fields `fields` visits: each key present sets
/// its field, the others keep their values. Throws std::invalid_argument "<what>: …" on
/// text that is not a JSON object, a value of the wrong type ("'<key>' must be a number")
/// or a key no field claims ("unknown key 'x' (known keys: …)"). Returns the keys read
/// (the top-level ones), in the order `fields` visits them.
std::vector<std::string> ReadOptionsJson(std::string_view text,
                                         const std::function<void(OptionsVisitor&)>& fields,
                                         std::string_view what);

/// The fields `fields` visits as a JSON object, indented by 2 (a none-number as null).
std::string OptionsToJson(const std::function<void(OptionsVisitor&)>& fields);

}  // namespace hosmid

#endif  // HOSMID_CORE_OPTIONS_JSON_H_
