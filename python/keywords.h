#ifndef HOSMID_PYTHON_KEYWORDS_H_
#define HOSMID_PYTHON_KEYWORDS_H_

// Python keyword arguments of an options struct, one per field its Fields() visits
// (core/options_visitor.h): the keyword is the field's key. Used for the differentiator
// keywords of hosmid.differentiate and hosmid.identify (python/conversions.cc).

#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include <pybind11/pybind11.h>

#include "core/options_visitor.h"

namespace hosmid::python {

/// Reads `keywords` into the fields `fields` visits, in the order it visits them (not the
/// keywords'). Python values: a number (float or int), an integer, True or False, None or
/// a number (a none-number), a 1-D array-like of numbers, an integer or one of the field's
/// words ("auto"), an enumerator by its name (str). Throws std::invalid_argument "unknown
/// option '<keyword>'; <what>: <keys>" on a keyword no field claims (before any value is
/// read), "<keyword> must be <type>, got <repr>" on a value of the wrong type and "unknown
/// <noun> '<name>'; known: …" on an unknown name. Returns the keywords read.
std::vector<std::string> ReadKeywords(const pybind11::dict& keywords,
                                      const std::function<void(OptionsVisitor&)>& fields,
                                      std::string_view what);

}  // namespace hosmid::python

#endif  // HOSMID_PYTHON_KEYWORDS_H_
