// libFuzzer target: the `hosmid` command line (experiments/hosmid/). The input is an
// argument vector, one argument per line. It is parsed by the real CLI11 app (every
// subcommand registered as main() does) with the commands' callbacks replaced: nothing
// is simulated or written, and no record is read. identify's callback builds its request
// exactly as the program does (--fix and --bound parsed, a --config file read) and
// validates it (estimators/identify.h Identifier: the model, the options, the
// estimator's construction, the differentiator); the differentiator flags are parsed once
// more into a DifferentiatorRequest, identify's rule applied and the result validated.
// Bad arguments must end in a
// CLI::Error or std::invalid_argument; anything else is a bug.

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "core/differentiator_options.h"
#include "estimators/differentiator_request.h"
#include "estimators/estimator_options.h"
#include "estimators/registry.h"
#include "experiments/hosmid/commands.h"
#include "experiments/hosmid/differentiator_flags.h"

namespace {

// argv for CLI11: "hosmid", then the input's lines.
std::vector<std::string> Arguments(const std::uint8_t* data, std::size_t size) {
  std::vector<std::string> arguments{"hosmid"};
  std::string current;
  for (std::size_t i = 0; i < size; ++i) {
    if (data[i] == '\n') {
      arguments.push_back(current);
      current.clear();
    } else {
      current.push_back(static_cast<char>(data[i]));
    }
  }
  if (!current.empty()) arguments.push_back(current);
  return arguments;
}

void Parse(CLI::App& app, const std::vector<std::string>& arguments) {
  std::vector<const char*> argv;
  for (const std::string& a : arguments) argv.push_back(a.c_str());
  app.parse(static_cast<int>(argv.size()), argv.data());
}

void ParseHosmid(const std::vector<std::string>& arguments) {
  CLI::App app{"hosmid"};
  // identify's callback builds and validates its request, as the program does, and reads
  // nothing; the other commands' callbacks do nothing.
  hosmid::cli::AddCommands(app, hosmid::cli::IdentifyAction::kRequestOnly);
  for (CLI::App* command : app.get_subcommands([](CLI::App*) { return true; })) {
    if (command->get_name() != "identify") command->callback([] {});
  }
  Parse(app, arguments);
}

// The differentiator flags alone, over the options identify starts from, then identify's
// rule and validation (IdentifyOptionsFor).
void ParseDifferentiatorFlags(std::vector<std::string> arguments) {
  if (arguments.size() > 1) arguments.erase(arguments.begin() + 1);  // the subcommand's name
  CLI::App app{"differentiator flags"};
  app.allow_extras();
  const hosmid::cli::DifferentiatorFlags flags(&app,
                                               hosmid::DefaultIdentifyDifferentiatorOptions());
  Parse(app, arguments);
  hosmid::IdentifyOptionsFor(flags.Request());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::vector<std::string> arguments = Arguments(data, size);
  try {
    ParseHosmid(arguments);
  } catch (const CLI::Error&) {
  } catch (const std::invalid_argument&) {
  }
  try {
    ParseDifferentiatorFlags(arguments);
  } catch (const CLI::Error&) {
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
