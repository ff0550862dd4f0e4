#include "python/keywords.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>

#include "core/check.h"
#include "python/bindings.h"

namespace hosmid::python {
namespace {

// `value` as a T, else std::invalid_argument naming the keyword and the type wanted.
template <typename T>
T As(py::handle value, std::string_view keyword, std::string_view wanted) {
  try {
    return value.cast<T>();
  } catch (const py::cast_error&) {
    throw std::invalid_argument(fmt::format("{} must be {}, got {}", keyword, wanted,
                                            py::str(py::repr(value)).cast<std::string>()));
  }
}

// 'a' or 'b', 'a', 'b' or 'c'.
std::string Alternatives(std::span<const char* const> words) {
  std::string s;
  for (std::size_t i = 0; i < words.size(); ++i) {
    s += fmt::format("{}'{}'", i == 0 ? "" : (i + 1 == words.size() ? " or " : ", "), words[i]);
  }
  return s;
}

// Reads the keywords its fields claim.
class KeywordReader final : public OptionsVisitor {
 public:
  explicit KeywordReader(const py::dict& keywords) : keywords_(keywords) {}

  // The keywords read, in the order the fields were visited.
  std::vector<std::string>& read() { return read_; }

  void Number(const char* key, double& value) override { Field(FieldInfo{.key = key}, value); }
  void Integer(const char* key, int& value) override { Field(FieldInfo{.key = key}, value); }
  void Boolean(const char* key, bool& value) override { Field(FieldInfo{.key = key}, value); }
  void String(const char* key, std::string& value) override {
    if (const py::handle v = Claim(key)) value = As<std::string>(v, key, "a string");
  }
  void Nested(const char*, const std::function<void(OptionsVisitor&)>&) override {
    // A bug in the caller's Fields(): keywords are flat.
    constexpr bool kNestedOptionsHaveKeywords = false;
    HOSMID_CHECK(kNestedOptionsHaveKeywords);
  }

  void Field(const FieldInfo& field, double& value) override {
    if (const py::handle v = Claim(field.key)) {
      const std::string wanted =
          field.unit != nullptr ? fmt::format("a number ({})", field.unit) : "a number";
      value = As<double>(v, field.key, wanted);
    }
  }
  void Field(const FieldInfo& field, int& value) override {
    if (const py::handle v = Claim(field.key)) value = As<int>(v, field.key, "an integer");
  }
  void Field(const FieldInfo& field, bool& value) override {
    if (const py::handle v = Claim(field.key)) value = As<bool>(v, field.key, "True or False");
  }
  void Field(const FieldInfo& field, std::vector<double>& values) override {
    if (const py::handle v = Claim(field.key)) values = VectorFromPython(v, field.key);
  }
  void NumberOrNone(const FieldInfo& field, double& value) override {
    if (const py::handle v = Claim(field.key)) {
      value = v.is_none() ? std::numeric_limits<double>::quiet_NaN()
                          : As<double>(v, field.key, "a number or None");
    }
  }
  void IntegerOrWord(const FieldInfo& field, int& number, std::span<const char* const> words,
                     std::size_t& word) override {
    const py::handle v = Claim(field.key);
    if (!v) return;
    if (py::isinstance<py::str>(v)) {
      const std::string text = v.cast<std::string>();
      const auto it = std::find(words.begin(), words.end(), text);
      if (it == words.end()) {
        throw std::invalid_argument(fmt::format("{}: expected an integer, {}, got '{}'", field.key,
                                                Alternatives(words), text));
      }
      word = static_cast<std::size_t>(it - words.begin());
      return;
    }
    number = As<int>(v, field.key, fmt::format("an integer, {}", Alternatives(words)));
    word = words.size();
  }

 protected:
  void Choice(const char* key, std::span<const char* const> names, std::size_t& index) override {
    FieldChoice(FieldInfo{.key = key}, names, index);
  }
  void FieldChoice(const FieldInfo& field, std::span<const char* const> names,
                   std::size_t& index) override {
    const py::handle v = Claim(field.key);
    if (!v) return;
    const std::string text = As<std::string>(v, field.key, "a string");
    const auto it = std::find(names.begin(), names.end(), text);
    if (it == names.end()) {
      throw std::invalid_argument(fmt::format("unknown {} '{}'; known: {}",
                                              field.noun != nullptr ? field.noun : field.key, text,
                                              fmt::join(names, ", ")));
    }
    index = static_cast<std::size_t>(it - names.begin());
  }

 private:
  // The keyword's value (borrowed: the dict holds it), or a null handle.
  py::handle Claim(const char* key) {
    const py::handle value(PyDict_GetItemString(keywords_.ptr(), key));
    if (value) read_.emplace_back(key);
    return value;
  }

  const py::dict& keywords_;
  std::vector<std::string> read_;
};

}  // namespace

std::vector<std::string> ReadKeywords(const py::dict& keywords,
                                      const std::function<void(OptionsVisitor&)>& fields,
                                      std::string_view what) {
  const std::vector<std::string> known = FieldKeys(fields);
  for (const auto& [key, unused] : keywords) {
    const std::string k = py::str(key).cast<std::string>();
    if (std::find(known.begin(), known.end(), k) == known.end()) {
      throw std::invalid_argument(
          fmt::format("unknown option '{}'; {}: {}", k, what, fmt::join(known, ", ")));
    }
  }
  KeywordReader reader(keywords);
  fields(reader);
  return std::move(reader.read());
}

}  // namespace hosmid::python
