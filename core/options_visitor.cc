#include "core/options_visitor.h"

#include <algorithm>
#include <cstdlib>
#include <stdexcept>

#include <fmt/format.h>

namespace hosmid {

namespace {

// Collects the fields a Fields() function visits (FieldInfos): the basic ones by their key.
class InfoCollector final : public OptionsVisitor {
 public:
  void Number(const char* key, double&) override { Add(FieldInfo{.key = key}); }
  void Integer(const char* key, int&) override { Add(FieldInfo{.key = key}); }
  void Boolean(const char* key, bool&) override { Add(FieldInfo{.key = key}); }
  void String(const char* key, std::string&) override { Add(FieldInfo{.key = key}); }
  void Nested(const char* key, const std::function<void(OptionsVisitor&)>&) override {
    Add(FieldInfo{.key = key});
  }
  void Field(const FieldInfo& field, double&) override { Add(field); }
  void Field(const FieldInfo& field, int&) override { Add(field); }
  void Field(const FieldInfo& field, bool&) override { Add(field); }
  void Field(const FieldInfo& field, std::vector<double>&) override { Add(field); }
  void NumberOrNone(const FieldInfo& field, double&) override { Add(field); }
  void IntegerOrWord(const FieldInfo& field, int&, std::span<const char* const>,
                     std::size_t&) override {
    Add(field);
  }
  std::vector<FieldInfo>& fields() { return fields_; }

 protected:
  void Choice(const char* key, std::span<const char* const>, std::size_t&) override {
    Add(FieldInfo{.key = key});
  }
  void FieldChoice(const FieldInfo& field, std::span<const char* const>, std::size_t&) override {
    Add(field);
  }

 private:
  void Add(const FieldInfo& field) { fields_.push_back(field); }

  std::vector<FieldInfo> fields_;
};

}  // namespace

std::string FlagOf(const FieldInfo& field) {
  if (field.flag != nullptr) return field.flag;
  std::string flag = std::string("--") + field.key;
  std::replace(flag.begin(), flag.end(), '_', '-');
  return flag;
}

void OptionsVisitor::Field(const FieldInfo& field, std::vector<double>& values) {
  std::string text;
  for (std::size_t i = 0; i < values.size(); ++i) {
    text += fmt::format("{}{:.17g}", i == 0 ? "" : ",", values[i]);
  }
  String(field.key, text);
  std::vector<double> read;
  std::size_t begin = 0;
  while (begin < text.size()) {
    const std::size_t end = std::min(text.find(',', begin), text.size());
    const std::string item = text.substr(begin, end - begin);
    char* stop = nullptr;
    const double value = std::strtod(item.c_str(), &stop);
    if (item.empty() || stop != item.c_str() + item.size()) {
      throw std::invalid_argument(
          fmt::format("'{}' must be numbers separated by commas, got '{}'", field.key, text));
    }
    read.push_back(value);
    begin = end + 1;
  }
  values = std::move(read);
}

void OptionsVisitor::IntegerOrWord(const FieldInfo& field, int& number,
                                   std::span<const char* const> words, std::size_t& word) {
  std::string text = word < words.size() ? std::string(words[word]) : std::to_string(number);
  String(field.key, text);
  for (std::size_t i = 0; i < words.size(); ++i) {
    if (text == words[i]) {
      word = i;
      return;
    }
  }
  char* stop = nullptr;
  const long value = std::strtol(text.c_str(), &stop, 10);
  if (text.empty() || stop != text.c_str() + text.size() || value < -(1L << 30) ||
      value > (1L << 30)) {
    throw std::invalid_argument(fmt::format("'{}' must be an integer or one of {}, got '{}'",
                                            field.key, fmt::join(words, ", "), text));
  }
  number = static_cast<int>(value);
  word = words.size();
}

std::vector<FieldInfo> FieldInfos(const std::function<void(OptionsVisitor&)>& fields) {
  InfoCollector collector;
  fields(collector);
  return std::move(collector.fields());
}

std::vector<std::string> FieldKeys(const std::function<void(OptionsVisitor&)>& fields) {
  std::vector<std::string> keys;
  for (const FieldInfo& field : FieldInfos(fields)) keys.emplace_back(field.key);
  return keys;
}

}  // namespace hosmid
