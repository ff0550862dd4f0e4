// JSON of HardwareRecordOptions through its Fields() (solvers/hardware_record.h): the same
// rules as the estimators' options (estimators/estimator_options.cc) — each key optional,
// unknown keys rejected with their path and the known keys, values type-checked.
//
// The reader and writer here are visitors of the template Fields(); they stand in for the
// generic JSON reader of any options struct that is not on this branch's main yet
// (core/options_json.h on the differentiator-options branch), which can replace them.

#include <cstdint>
#include <initializer_list>
#include <limits>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/file_checks.h"
#include "solvers/hardware_record.h"

namespace hosmid {
namespace {

using nlohmann::json;

template <typename E>
using Names = std::initializer_list<std::pair<const char*, E>>;

// Reads the fields of one JSON object; Finish() rejects the keys no field claimed.
class Reader {
 public:
  Reader(const json& object, std::string path) : object_(object), path_(std::move(path)) {
    if (!object_.is_object()) throw std::invalid_argument(fmt::format("{} must be a JSON object", Name()));
  }

  void Number(const char* key, double& value) {
    if (const json* v = Claim(key)) {
      if (!v->is_number()) throw TypeError(key, "a number");
      value = v->get<double>();
    }
  }
  void Integer(const char* key, int& value) {
    if (const json* v = Claim(key)) {
      const bool fits = v->is_number_integer() &&
                        (v->is_number_unsigned()
                             ? v->get<std::uint64_t>() <= std::uint64_t{std::numeric_limits<int>::max()}
                             : v->get<std::int64_t>() >= std::numeric_limits<int>::min() &&
                                   v->get<std::int64_t>() <= std::numeric_limits<int>::max());
      if (!fits) throw TypeError(key, "an integer within the range of int");
      value = v->get<int>();
    }
  }
  template <typename E>
  void Enum(const char* key, E& value, Names<E> names) {
    if (const json* v = Claim(key)) {
      std::string known;
      for (const auto& [label, enumerator] : names) {
        if (v->is_string() && v->get<std::string>() == label) {
          value = enumerator;
          return;
        }
        known += (known.empty() ? "" : ", ") + std::string(label);
      }
      throw std::invalid_argument(
          fmt::format("{}: '{}' must be one of {} (got {})", Name(), Path(key), known, v->dump()));
    }
  }
  template <typename T>
  void Object(const char* key, T& value) {
    Nested(key, [&value](Reader& nested) { Fields(nested, value); });
  }
  template <typename F>
  void Nested(const char* key, F&& fields) {
    if (const json* v = Claim(key)) {
      Reader nested(*v, Path(key));
      fields(nested);
      nested.Finish();
    }
  }

  void Finish() const {
    for (const auto& [key, unused] : object_.items()) {
      if (claimed_.count(key) == 0) {
        std::string known;
        for (const std::string& k : declared_) known += (known.empty() ? "" : ", ") + k;
        throw std::invalid_argument(
            fmt::format("{}: unknown key '{}' (known keys: {})", Name(), Path(key), known));
      }
    }
  }

 private:
  const json* Claim(const char* key) {
    declared_.emplace_back(key);
    const auto it = object_.find(key);
    if (it == object_.end()) return nullptr;
    claimed_.insert(key);
    return &*it;
  }
  std::string Name() const {
    return path_.empty() ? "hardware record options" : "hardware record options '" + path_ + "'";
  }
  std::string Path(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }
  std::invalid_argument TypeError(const char* key, const char* expected) const {
    return std::invalid_argument(fmt::format("{}: '{}' must be {}", Name(), Path(key), expected));
  }

  const json& object_;
  std::string path_;
  std::set<std::string> claimed_;
  std::vector<std::string> declared_;
};

// Writes the fields into a JSON object (the same field lists as Reader).
class Writer {
  // ordered_json: the keys in the order Fields() visits them.
  using Json = nlohmann::ordered_json;

 public:
  void Number(const char* key, double& value) { object_[key] = value; }
  void Integer(const char* key, int& value) { object_[key] = value; }
  template <typename E>
  void Enum(const char* key, E& value, Names<E> names) {
    for (const auto& [label, enumerator] : names) {
      if (enumerator == value) object_[key] = label;
    }
  }
  template <typename T>
  void Object(const char* key, T& value) {
    Nested(key, [&value](Writer& nested) { Fields(nested, value); });
  }
  template <typename F>
  void Nested(const char* key, F&& fields) {
    Writer nested;
    fields(nested);
    object_[key] = nested.object_;
  }
  const Json& object() const { return object_; }

 private:
  Json object_ = Json::object();
};

}  // namespace

HardwareRecordOptions HardwareRecordOptionsFromJson(std::string_view json_text) {
  json document;
  try {
    document = json::parse(json_text);
  } catch (const json::exception& e) {  // parse_error; out_of_range: a number beyond a double
    throw std::invalid_argument(
        fmt::format("hardware record options are not valid JSON: {}", e.what()));
  }
  HardwareRecordOptions options;
  Reader reader(document, "");
  Fields(reader, options);
  reader.Finish();
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument("invalid hardware record options: " + why);
  return options;
}

HardwareRecordOptions ReadHardwareRecordOptionsJson(const std::string& path) {
  const std::string text = ReadSmallTextFile(path, "hardware options file");
  try {
    return HardwareRecordOptionsFromJson(text);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(fmt::format("{}: {}", path, e.what()));
  }
}

std::string HardwareRecordOptionsToJson(const HardwareRecordOptions& options) {
  HardwareRecordOptions copy = options;
  Writer writer;
  Fields(writer, copy);
  return writer.object().dump(2);
}

}  // namespace hosmid
