#include "tests/support/command_line.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <system_error>

#include <fmt/format.h>
#include <gtest/gtest.h>

namespace hosmid::testing {

std::string ReadText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream buffer;
  if (in) buffer << in.rdbuf();
  return buffer.str();
}

std::filesystem::path ScratchDirectory(const std::string& name) {
  // The process id keeps concurrent test runs (ctest -j, several worktrees) apart.
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) /
                                    ("hosmid_" + std::to_string(::getpid()) + "_" + name);
  std::error_code ignored;
  std::filesystem::remove_all(dir, ignored);
  std::filesystem::create_directories(dir);
  return dir;
}

CommandRun RunHosmid(const std::filesystem::path& dir, const std::string& arguments) {
  const std::string binary = std::string(HOSMID_BINARY_DIR) + "/bin/hosmid";
  const std::string command = fmt::format("cd '{}' && '{}' {} > stdout.txt 2> stderr.txt",
                                          dir.string(), binary, arguments);
  const int status = std::system(command.c_str());
  CommandRun run;
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  run.out = ReadText(dir / "stdout.txt");
  run.err = ReadText(dir / "stderr.txt");
  return run;
}

}  // namespace hosmid::testing
