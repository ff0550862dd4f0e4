#ifndef HOSMID_TESTS_SUPPORT_COMMAND_LINE_H_
#define HOSMID_TESTS_SUPPORT_COMMAND_LINE_H_

// Files and the real `hosmid` binary for the tests: scratch directories, whole-file
// reads, and running `build/bin/hosmid` with its output captured.

#include <filesystem>
#include <string>

namespace hosmid::testing {

/// The whole contents of a text file ("" if it cannot be opened).
std::string ReadText(const std::filesystem::path& path);

/// A fresh, empty directory for one test, under ::testing::TempDir(), unique to the
/// process.
std::filesystem::path ScratchDirectory(const std::string& name);

struct CommandRun {
  int exit_code = -1;  // -1 if the process did not exit normally
  std::string out;     // stdout
  std::string err;     // stderr
};

/// Runs `build/bin/hosmid <arguments>` (HOSMID_BINARY_DIR) with `dir` as its working
/// directory; stdout and stderr go through stdout.txt and stderr.txt in `dir`.
CommandRun RunHosmid(const std::filesystem::path& dir, const std::string& arguments);

}  // namespace hosmid::testing

#endif  // HOSMID_TESTS_SUPPORT_COMMAND_LINE_H_
