#ifndef HOSMID_ESTIMATORS_STRATEGY_OPTIONS_H_
#define HOSMID_ESTIMATORS_STRATEGY_OPTIONS_H_

// What every strategy's nested Options uses besides its fields: the field list that
// serves both JSON reading and writing (estimators/estimator_options.h), and the checks
// its IsValid shares with the others.
//
// The field list is one free function beside the Options struct,
//   void Fields(OptionsVisitor& v, MyMethod::Options& o) {
//     v.Number("max_condition_number", o.max_condition_number);
//     v.Enum("regressors", o.regressors, EnumNames<R>{{"exact", R::kExact}, {"linear", R::kLinear}});
//     v.Object("joint", o.joint);  // a nested struct with its own Fields()
//   }
// naming each field's JSON key; the visitor reads the field (rejecting the keys no field
// claims) or writes it. No JSON header is needed to write one.

#include <cstddef>
#include <functional>
#include <initializer_list>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace hosmid {

/// An enum's JSON names: {{"exact", R::kExact}, {"linear", R::kLinear}}.
template <typename E>
using EnumNames = std::initializer_list<std::pair<const char*, E>>;

/// Reads or writes the fields a Fields() function names (estimator_options.cc has the
/// JSON reader and writer).
class OptionsVisitor {
 public:
  virtual ~OptionsVisitor() = default;

  virtual void Number(const char* key, double& value) = 0;
  virtual void Integer(const char* key, int& value) = 0;
  virtual void Boolean(const char* key, bool& value) = 0;
  virtual void String(const char* key, std::string& value) = 0;

  /// An enumerator, by its name in `names`.
  template <typename E>
  void Enum(const char* key, E& value, EnumNames<E> names) {
    std::vector<const char*> labels;
    std::size_t index = names.size();
    for (const auto& [label, enumerator] : names) {
      if (enumerator == value) index = labels.size();
      labels.push_back(label);
    }
    Choice(key, labels, index);
    if (index < names.size()) value = names.begin()[index].second;
  }

  /// A nested struct with its own Fields(OptionsVisitor&, T&).
  template <typename T>
  void Object(const char* key, T& value) {
    Nested(key, [&value](OptionsVisitor& nested) { Fields(nested, value); });
  }

  /// A nested object whose fields `fields` visits (Object() without a named type: the
  /// registry's rows).
  virtual void Nested(const char* key, const std::function<void(OptionsVisitor&)>& fields) = 0;

 protected:
  /// One of `names`: `index` is the value's on entry (names.size() if it has none) and
  /// the one read on return.
  virtual void Choice(const char* key, std::span<const char* const> names, std::size_t& index) = 0;
};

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
