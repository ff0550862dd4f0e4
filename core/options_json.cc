#include "core/options_json.h"

#include <cmath>
#include <cstdint>
#include <limits>
#include <set>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace hosmid {
namespace {

using nlohmann::json;

// Reads the fields of one JSON object into a struct; Finish() rejects the keys no field
// claimed.
class Reader final : public OptionsVisitor {
 public:
  Reader(const json& object, std::string what, std::string path)
      : object_(object), what_(std::move(what)), path_(std::move(path)) {
    if (!object_.is_object()) {
      throw std::invalid_argument(fmt::format("{} must be a JSON object", Name()));
    }
  }

  void Number(const char* key, double& value) override {
    if (const json* v = Claim(key)) {
      if (!v->is_number()) throw TypeError(key, "a number");
      value = v->get<double>();
    }
  }
  void Integer(const char* key, int& value) override {
    if (const json* v = Claim(key)) value = IntegerOf(key, *v);
  }
  void Boolean(const char* key, bool& value) override {
    if (const json* v = Claim(key)) {
      if (!v->is_boolean()) throw TypeError(key, "true or false");
      value = v->get<bool>();
    }
  }
  void String(const char* key, std::string& value) override {
    if (const json* v = Claim(key)) {
      if (!v->is_string()) throw TypeError(key, "a string");
      value = v->get<std::string>();
    }
  }
  void Nested(const char* key, const std::function<void(OptionsVisitor&)>& fields) override {
    if (const json* v = Claim(key)) {
      Reader nested(*v, what_, Path(key));
      fields(nested);
      nested.Finish();
    }
  }

  void Field(const FieldInfo& field, double& value) override { Number(field.key, value); }
  void Field(const FieldInfo& field, int& value) override { Integer(field.key, value); }
  void Field(const FieldInfo& field, bool& value) override { Boolean(field.key, value); }
  void Field(const FieldInfo& field, std::vector<double>& values) override {
    if (const json* v = Claim(field.key)) {
      if (!v->is_array()) throw TypeError(field.key, "an array of numbers");
      std::vector<double> read;
      for (const json& item : *v) {
        if (!item.is_number()) throw TypeError(field.key, "an array of numbers");
        read.push_back(item.get<double>());
      }
      values = std::move(read);
    }
  }
  void NumberOrNone(const FieldInfo& field, double& value) override {
    if (const json* v = Claim(field.key)) {
      if (v->is_null()) {
        value = std::numeric_limits<double>::quiet_NaN();
        return;
      }
      if (!v->is_number()) throw TypeError(field.key, "a number or null");
      value = v->get<double>();
    }
  }
  void IntegerOrWord(const FieldInfo& field, int& number, std::span<const char* const> words,
                     std::size_t& word) override {
    if (const json* v = Claim(field.key)) {
      if (v->is_number_integer()) {
        number = IntegerOf(field.key, *v);
        word = words.size();
        return;
      }
      for (std::size_t i = 0; i < words.size() && v->is_string(); ++i) {
        if (v->get<std::string>() == words[i]) {
          word = i;
          return;
        }
      }
      throw std::invalid_argument(fmt::format("{}: '{}' must be an integer or one of {} (got {})",
                                              Name(), Path(field.key), fmt::join(words, ", "),
                                              v->dump()));
    }
  }

  void Finish() const {
    for (const auto& [key, unused] : object_.items()) {
      if (!claimed_.count(key)) {
        throw std::invalid_argument(fmt::format("{}: unknown key '{}' (known keys: {})", Name(),
                                                Path(key), fmt::join(declared_, ", ")));
      }
    }
  }
  // The keys read, in the order the fields were visited.
  const std::vector<std::string>& read() const { return read_; }

 protected:
  void Choice(const char* key, std::span<const char* const> names, std::size_t& index) override {
    if (const json* v = Claim(key)) {
      for (std::size_t i = 0; i < names.size(); ++i) {
        if (v->is_string() && v->get<std::string>() == names[i]) {
          index = i;
          return;
        }
      }
      throw std::invalid_argument(fmt::format("{}: '{}' must be one of {} (got {})", Name(),
                                              Path(key), fmt::join(names, ", "), v->dump()));
    }
  }
  void FieldChoice(const FieldInfo& field, std::span<const char* const> names,
                   std::size_t& index) override {
    Choice(field.key, names, index);
  }

 private:
  const json* Claim(const char* key) {
    declared_.emplace_back(key);
    const auto it = object_.find(key);
    if (it == object_.end()) return nullptr;
    claimed_.insert(key);
    read_.emplace_back(key);
    return &*it;
  }
  int IntegerOf(const char* key, const json& v) const {
    if (!v.is_number_integer()) throw TypeError(key, "an integer");
    // Beyond int, get<int>() would wrap silently (4294967297 would read as 1).
    constexpr std::int64_t kLow = std::numeric_limits<int>::min();
    constexpr std::int64_t kHigh = std::numeric_limits<int>::max();
    const bool fits = v.is_number_unsigned()
                          ? v.get<std::uint64_t>() <= static_cast<std::uint64_t>(kHigh)
                          : v.get<std::int64_t>() >= kLow && v.get<std::int64_t>() <= kHigh;
    if (!fits) throw TypeError(key, "an integer within the range of int");
    return v.get<int>();
  }
  std::string Name() const { return path_.empty() ? what_ : what_ + " '" + path_ + "'"; }
  std::string Path(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }
  std::invalid_argument TypeError(const char* key, const char* expected) const {
    return std::invalid_argument(fmt::format("{}: '{}' must be {}", Name(), Path(key), expected));
  }

  const json& object_;
  std::string what_;
  std::string path_;
  std::set<std::string> claimed_;
  std::vector<std::string> declared_;
  std::vector<std::string> read_;
};

// Writes the fields of a struct into a JSON object (the same field lists as Reader).
class Writer final : public OptionsVisitor {
 public:
  void Number(const char* key, double& value) override { object_[key] = value; }
  void Integer(const char* key, int& value) override { object_[key] = value; }
  void Boolean(const char* key, bool& value) override { object_[key] = value; }
  void String(const char* key, std::string& value) override { object_[key] = value; }
  void Nested(const char* key, const std::function<void(OptionsVisitor&)>& fields) override {
    Writer nested;
    fields(nested);
    object_[key] = nested.object();
  }
  void Field(const FieldInfo& field, double& value) override { object_[field.key] = value; }
  void Field(const FieldInfo& field, int& value) override { object_[field.key] = value; }
  void Field(const FieldInfo& field, bool& value) override { object_[field.key] = value; }
  void Field(const FieldInfo& field, std::vector<double>& values) override {
    object_[field.key] = values;
  }
  void NumberOrNone(const FieldInfo& field, double& value) override {
    object_[field.key] = std::isnan(value) ? json(nullptr) : json(value);
  }
  void IntegerOrWord(const FieldInfo& field, int& number, std::span<const char* const> words,
                     std::size_t& word) override {
    object_[field.key] = word < words.size() ? json(words[word]) : json(number);
  }
  json& object() { return object_; }

 protected:
  void Choice(const char* key, std::span<const char* const> names, std::size_t& index) override {
    if (index < names.size()) object_[key] = names[index];
  }
  void FieldChoice(const FieldInfo& field, std::span<const char* const> names,
                   std::size_t& index) override {
    Choice(field.key, names, index);
  }

 private:
  json object_ = json::object();
};

}  // namespace

std::vector<std::string> ReadOptionsJson(std::string_view text,
                                         const std::function<void(OptionsVisitor&)>& fields,
                                         std::string_view what) {
  json document;
  try {
    document = json::parse(text);
  } catch (const json::exception& e) {  // parse_error; out_of_range: a number beyond a double
    throw std::invalid_argument(fmt::format("{} are not valid JSON: {}", what, e.what()));
  }
  Reader reader(document, std::string(what), "");
  fields(reader);
  reader.Finish();
  return reader.read();
}

std::string OptionsToJson(const std::function<void(OptionsVisitor&)>& fields) {
  Writer writer;
  fields(writer);
  return writer.object().dump(2);
}

}  // namespace hosmid
