#ifndef HOSMID_EXPERIMENTS_HOSMID_COMMANDS_H_
#define HOSMID_EXPERIMENTS_HOSMID_COMMANDS_H_

// Subcommands of the `hosmid` program (docs/conventions.md §5). Each Add*Command registers its
// options on `app` and sets a callback that runs it; errors are thrown as
// std::invalid_argument (bad input) or std::runtime_error, and main() turns them into
// one stderr line and a non-zero exit.

#include <cstddef>
#include <memory>
#include <utility>

#include <CLI/CLI.hpp>

namespace hosmid::cli {

/// What `identify`'s callback does: run the identification (the program), or only build
/// and validate its request from the flags, reading no file (the CLI fuzzer,
/// fuzz/fuzz_cli.cc: the program's own request logic).
enum class IdentifyAction { kRun, kRequestOnly };

void AddSimulateCommand(CLI::App& app);
void AddDifferentiateCommand(CLI::App& app);
void AddIdentifyCommand(CLI::App& app, IdentifyAction action = IdentifyAction::kRun);
void AddListCommand(CLI::App& app);
void AddTuneDifferentiatorCommand(CLI::App& app);
void AddValidateCommand(CLI::App& app);
void AddDesignExcitationCommand(CLI::App& app);

/// Ties a subcommand's argument struct to the subcommand itself, not only to its callback:
/// the options write into `arguments` while parsing, whatever callback is set later (the CLI
/// fuzzer replaces the callbacks, which otherwise freed the struct under the options —
/// a heap-use-after-free ASan found, fuzz/fuzz_cli.cc).
template <typename Arguments>
void KeepArgumentsAlive(CLI::App* command, std::shared_ptr<Arguments> arguments) {
  command->preparse_callback([kept = std::move(arguments)](std::size_t) {});
}

/// Every subcommand above on `app`, one of them required: the whole `hosmid` program
/// (main.cc; the CLI fuzzer parses the same app, fuzz/fuzz_cli.cc).
void AddCommands(CLI::App& app, IdentifyAction identify = IdentifyAction::kRun);

}  // namespace hosmid::cli

#endif  // HOSMID_EXPERIMENTS_HOSMID_COMMANDS_H_
