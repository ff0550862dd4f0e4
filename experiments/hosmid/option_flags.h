#ifndef HOSMID_EXPERIMENTS_HOSMID_OPTION_FLAGS_H_
#define HOSMID_EXPERIMENTS_HOSMID_OPTION_FLAGS_H_

// The command-line flags of an options struct, one per field its Fields() visits
// (core/options_visitor.h): the flag is FlagOf(field) ("--" + key with '-' for '_', or the
// field's own), the help and the parse-time checks (positive, non-negative, an integer
// range, the names of an enumeration, the words of an order) are the field's FieldInfo.
// A boolean field is a flag without a value ("--no-…" turns it off). Used by the
// differentiator flags (experiments/hosmid/differentiator_flags.h).

#include <cstddef>
#include <deque>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <variant>
#include <vector>

#include <CLI/CLI.hpp>

#include "core/options_visitor.h"

namespace hosmid::cli {

class OptionFlags {
 public:
  /// Registers on `command` one flag per field `fields` visits; the values it sees are the
  /// defaults the help shows (FieldInfo::show_default). The flags write into storage of
  /// their own: this object must outlive the parse.
  OptionFlags(CLI::App* command, const std::function<void(OptionsVisitor&)>& fields);
  OptionFlags(const OptionFlags&) = delete;
  OptionFlags& operator=(const OptionFlags&) = delete;

  /// After parsing: writes the value of every flag given into its field of `fields` (in
  /// the order `fields` visits them); the other fields keep theirs.
  void Apply(const std::function<void(OptionsVisitor&)>& fields) const;
  /// After parsing: the keys of the fields whose flag was given.
  std::set<std::string> Given() const;

 private:
  class Registrar;
  class Applier;

  // One flag: what CLI11 parsed into (a number, an integer, numbers, or the text of a
  // name or an order).
  struct Slot {
    CLI::Option* option = nullptr;
    std::variant<double, int, std::vector<double>, std::string> value;
    bool turns_off = false;  // a boolean "--no-…" flag
  };

  std::deque<Slot> slots_;                    // stable addresses: CLI11 writes into them
  std::map<std::string, std::size_t> index_;  // key → slot
};

}  // namespace hosmid::cli

#endif  // HOSMID_EXPERIMENTS_HOSMID_OPTION_FLAGS_H_
