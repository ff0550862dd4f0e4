#ifndef HOSMID_CORE_OPTIONS_VISITOR_H_
#define HOSMID_CORE_OPTIONS_VISITOR_H_

// The field list of an options struct: one free function beside the struct,
//   void Fields(OptionsVisitor& v, MyMethod::Options& o) {
//     v.Number("max_condition_number", o.max_condition_number);
//     v.Enum("regressors", o.regressors, EnumNames<R>{{"exact", R::kExact}, {"linear", R::kLinear}});
//     v.Object("joint", o.joint);  // a nested struct with its own Fields()
//   }
// naming each field's JSON key, serves every representation of the struct: the visitor
// reads the field (rejecting the keys no field claims) or writes it. The JSON readers and
// writers: core/options_json.h, estimators/estimator_options.h (the estimators' options).
//
// Options a front end exposes (the differentiator options, core/differentiator_options.h)
// declare their fields with a FieldInfo — the help text and the parse-time checks of the
// command-line flag, the flag itself where it is not the key's — through Field():
//     v.Field({.key = "skip", .help = "…", .unit = "s", .check = FieldCheck::kNonNegative,
//              .show_default = true}, o.skip_s);
// so that the same Fields() also drives the command-line flags
// (experiments/hosmid/option_flags.h) and the Python keyword arguments
// (python/keywords.h). A visitor that does not override Field() sees the key alone (the
// basic methods below), so every visitor reads and writes every Fields()
// (docs/conventions.md, "Options").

#include <cstddef>
#include <functional>
#include <initializer_list>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace hosmid {

/// An enum's JSON names: {{"exact", R::kExact}, {"linear", R::kLinear}}.
template <typename E>
using EnumNames = std::initializer_list<std::pair<const char*, E>>;

/// What a command line checks when it parses a number (IsValid checks the rest).
enum class FieldCheck {
  kNone,
  kPositive,     // > 0
  kNonNegative,  // ≥ 0
};

/// A field's key and what the front ends show of it.
struct FieldInfo {
  const char* key = "";        // the JSON key and the Python keyword
  const char* help = "";       // the command-line help
  const char* flag = nullptr;  // the flag when it is not "--" + key with '-' for '_'; for a
                               // boolean, a flag "--no-…" turns the field off
  const char* noun = nullptr;  // what an enumerated field names: "unknown <noun> 'x'; known: …"
  const char* unit = nullptr;  // a number's unit, in messages ("s")
  FieldCheck check = FieldCheck::kNone;
  int lowest = 0;  // an integer's range [lowest, highest], checked on parsing when lowest < highest
  int highest = 0;
  bool show_default = false;  // the command-line help shows the default
};

/// The command-line flag of `field`: field.flag, else "--" + key with '-' for '_'.
std::string FlagOf(const FieldInfo& field);

/// Reads or writes the fields a Fields() function names.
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
    Field(FieldInfo{.key = key}, value, names);
  }

  /// A nested struct with its own Fields(OptionsVisitor&, T&).
  template <typename T>
  void Object(const char* key, T& value) {
    Nested(key, [&value](OptionsVisitor& nested) { Fields(nested, value); });
  }

  /// A nested object whose fields `fields` visits (Object() without a named type: the
  /// registry's rows).
  virtual void Nested(const char* key, const std::function<void(OptionsVisitor&)>& fields) = 0;

  // ---- Fields with a FieldInfo. Unless overridden: the basic methods above by the key. ----

  virtual void Field(const FieldInfo& field, double& value) { Number(field.key, value); }
  virtual void Field(const FieldInfo& field, int& value) { Integer(field.key, value); }
  virtual void Field(const FieldInfo& field, bool& value) { Boolean(field.key, value); }
  /// A list of numbers (comma-separated text for the basic String()).
  virtual void Field(const FieldInfo& field, std::vector<double>& values);
  /// A number or none (NaN): JSON null, Python None, the flag not given. Unless overridden
  /// Number() (a JSON writer writes NaN as null).
  virtual void NumberOrNone(const FieldInfo& field, double& value) { Number(field.key, value); }
  /// An integer or one of `words` (an order: 2 … 7, "auto" or "best"): `word` is the
  /// index of the word, or words.size() for the integer `number` (on entry the value's,
  /// on return the one read). Unless overridden the word or the integer as a String().
  virtual void IntegerOrWord(const FieldInfo& field, int& number,
                             std::span<const char* const> words, std::size_t& word);

  /// An enumerator, by its name in `names`.
  template <typename E>
  void Field(const FieldInfo& field, E& value, EnumNames<E> names) {
    std::vector<const char*> labels;
    std::size_t index = names.size();
    for (const auto& [label, enumerator] : names) {
      if (enumerator == value) index = labels.size();
      labels.push_back(label);
    }
    FieldChoice(field, labels, index);
    if (index < names.size()) value = names.begin()[index].second;
  }

 protected:
  /// One of `names`: `index` is the value's on entry (names.size() if it has none) and
  /// the one read on return.
  virtual void Choice(const char* key, std::span<const char* const> names, std::size_t& index) = 0;
  /// Choice() with the FieldInfo; unless overridden Choice() by the key.
  virtual void FieldChoice(const FieldInfo& field, std::span<const char* const> names,
                           std::size_t& index) {
    Choice(field.key, names, index);
  }
};

/// The fields `fields` visits, in order: their FieldInfo, or the key alone for those
/// visited by the basic methods (nested objects by their own key). The help texts and
/// flags point into `fields`' declarations (string literals).
std::vector<FieldInfo> FieldInfos(const std::function<void(OptionsVisitor&)>& fields);
/// The keys of FieldInfos(fields).
std::vector<std::string> FieldKeys(const std::function<void(OptionsVisitor&)>& fields);

}  // namespace hosmid

#endif  // HOSMID_CORE_OPTIONS_VISITOR_H_
