#include "experiments/hosmid/option_flags.h"

#include <stdexcept>
#include <string_view>

#include <fmt/format.h>

#include "core/check.h"

namespace hosmid::cli {

namespace {

// The parse-time check of a number field.
void AddCheck(CLI::Option* option, const FieldInfo& field) {
  if (field.check == FieldCheck::kPositive) option->check(CLI::PositiveNumber);
  if (field.check == FieldCheck::kNonNegative) option->check(CLI::NonNegativeNumber);
}

}  // namespace

// Registers one CLI11 option per field.
class OptionFlags::Registrar final : public OptionsVisitor {
 public:
  Registrar(CLI::App* command, OptionFlags* flags) : command_(command), flags_(flags) {}

  void Number(const char* key, double& value) override { Field(FieldInfo{.key = key}, value); }
  void Integer(const char* key, int& value) override { Field(FieldInfo{.key = key}, value); }
  void Boolean(const char* key, bool& value) override { Field(FieldInfo{.key = key}, value); }
  void String(const char* key, std::string& value) override {
    Slot& slot = Add(key, value);
    slot.option = command_->add_option(FlagOf(FieldInfo{.key = key}),
                                       std::get<std::string>(slot.value), "");
  }
  void Nested(const char*, const std::function<void(OptionsVisitor&)>&) override {
    // A bug in the caller's Fields(), not bad input.
    constexpr bool kNestedOptionsHaveFlags = false;
    HOSMID_CHECK(kNestedOptionsHaveFlags);
  }

  void Field(const FieldInfo& field, double& value) override {
    Slot& slot = Add(field.key, value);
    slot.option = command_->add_option(FlagOf(field), std::get<double>(slot.value), field.help);
    Finish(slot.option, field);
  }
  void Field(const FieldInfo& field, int& value) override {
    Slot& slot = Add(field.key, value);
    slot.option = command_->add_option(FlagOf(field), std::get<int>(slot.value), field.help);
    if (field.lowest < field.highest) slot.option->check(CLI::Range(field.lowest, field.highest));
    Finish(slot.option, field);
  }
  void Field(const FieldInfo& field, bool& value) override {
    Slot& slot = Add(field.key, value ? 1 : 0);
    const std::string flag = FlagOf(field);
    slot.turns_off = std::string_view(flag).starts_with("--no-");
    slot.option = command_->add_flag(flag, field.help);
  }
  void Field(const FieldInfo& field, std::vector<double>& values) override {
    Slot& slot = Add(field.key, values);
    slot.option = command_->add_option(FlagOf(field), std::get<std::vector<double>>(slot.value),
                                       field.help);
    slot.option->delimiter(',');
    Finish(slot.option, field);
  }
  void NumberOrNone(const FieldInfo& field, double& value) override {
    Slot& slot = Add(field.key, value);
    slot.option = command_->add_option(FlagOf(field), std::get<double>(slot.value), field.help);
    AddCheck(slot.option, field);  // none (NaN) has no default to show
  }
  void IntegerOrWord(const FieldInfo& field, int& number, std::span<const char* const> words,
                     std::size_t& word) override {
    const std::string current = word < words.size() ? words[word] : std::to_string(number);
    std::vector<std::string> accepted(words.begin(), words.end());
    for (int n = field.lowest; n <= field.highest; ++n) accepted.push_back(std::to_string(n));
    Slot& slot = Add(field.key, current);
    slot.option =
        command_->add_option(FlagOf(field), std::get<std::string>(slot.value), field.help);
    slot.option->check(CLI::IsMember(accepted));
    if (field.show_default) slot.option->default_str(current);
  }

 protected:
  void Choice(const char* key, std::span<const char* const> names, std::size_t& index) override {
    FieldChoice(FieldInfo{.key = key}, names, index);
  }
  void FieldChoice(const FieldInfo& field, std::span<const char* const> names,
                   std::size_t& index) override {
    const std::string current = index < names.size() ? names[index] : "";
    Slot& slot = Add(field.key, current);
    slot.option =
        command_->add_option(FlagOf(field), std::get<std::string>(slot.value), field.help);
    slot.option->check(CLI::IsMember(std::vector<std::string>(names.begin(), names.end())));
    if (field.show_default) slot.option->default_str(current);
  }

 private:
  template <typename T>
  Slot& Add(const char* key, const T& value) {
    flags_->index_[key] = flags_->slots_.size();
    Slot& slot = flags_->slots_.emplace_back();
    slot.value = value;
    return slot;
  }
  static void Finish(CLI::Option* option, const FieldInfo& field) {
    AddCheck(option, field);
    if (field.show_default) option->capture_default_str();
  }

  CLI::App* command_;
  OptionFlags* flags_;
};

// Writes the flags given into the fields.
class OptionFlags::Applier final : public OptionsVisitor {
 public:
  explicit Applier(const OptionFlags& flags) : flags_(flags) {}

  void Number(const char* key, double& value) override { Field(FieldInfo{.key = key}, value); }
  void Integer(const char* key, int& value) override { Field(FieldInfo{.key = key}, value); }
  void Boolean(const char* key, bool& value) override { Field(FieldInfo{.key = key}, value); }
  void String(const char* key, std::string& value) override {
    if (const Slot* s = Given(key)) value = std::get<std::string>(s->value);
  }
  void Nested(const char*, const std::function<void(OptionsVisitor&)>&) override {
    constexpr bool kNestedOptionsHaveFlags = false;
    HOSMID_CHECK(kNestedOptionsHaveFlags);
  }
  void Field(const FieldInfo& field, double& value) override {
    if (const Slot* s = Given(field.key)) value = std::get<double>(s->value);
  }
  void Field(const FieldInfo& field, int& value) override {
    if (const Slot* s = Given(field.key)) value = std::get<int>(s->value);
  }
  void Field(const FieldInfo& field, bool& value) override {
    if (const Slot* s = Given(field.key)) value = !s->turns_off;
  }
  void Field(const FieldInfo& field, std::vector<double>& values) override {
    if (const Slot* s = Given(field.key)) values = std::get<std::vector<double>>(s->value);
  }
  void NumberOrNone(const FieldInfo& field, double& value) override { Field(field, value); }
  void IntegerOrWord(const FieldInfo& field, int& number, std::span<const char* const> words,
                     std::size_t& word) override {
    const Slot* s = Given(field.key);
    if (s == nullptr) return;
    const std::string& text = std::get<std::string>(s->value);
    for (std::size_t i = 0; i < words.size(); ++i) {
      if (text == words[i]) {
        word = i;
        return;
      }
    }
    number = std::stoi(text);  // CLI::IsMember accepted only the words and the integers
    word = words.size();
  }

 protected:
  void Choice(const char* key, std::span<const char* const> names, std::size_t& index) override {
    FieldChoice(FieldInfo{.key = key}, names, index);
  }
  void FieldChoice(const FieldInfo& field, std::span<const char* const> names,
                   std::size_t& index) override {
    const Slot* s = Given(field.key);
    if (s == nullptr) return;
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (std::get<std::string>(s->value) == names[i]) index = i;
    }
  }

 private:
  const Slot* Given(const char* key) const {
    const auto it = flags_.index_.find(key);
    HOSMID_CHECK(it != flags_.index_.end());  // Apply visits the fields registered
    const Slot& slot = flags_.slots_[it->second];
    return slot.option->count() > 0 ? &slot : nullptr;
  }

  const OptionFlags& flags_;
};

OptionFlags::OptionFlags(CLI::App* command, const std::function<void(OptionsVisitor&)>& fields) {
  Registrar registrar(command, this);
  fields(registrar);
}

void OptionFlags::Apply(const std::function<void(OptionsVisitor&)>& fields) const {
  Applier applier(*this);
  fields(applier);
}

std::set<std::string> OptionFlags::Given() const {
  std::set<std::string> given;
  for (const auto& [key, index] : index_) {
    if (slots_[index].option->count() > 0) given.insert(key);
  }
  return given;
}

}  // namespace hosmid::cli
