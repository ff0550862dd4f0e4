#include "core/file_checks.h"

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/excitation.h"
#include "tests/support/command_line.h"

namespace hosmid {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

std::string OutputError(const fs::path& path) {
  try {
    CheckOutputFile(path, "--output");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no error";
}

TEST(FileChecksTest, OutputPathsThatCannotBeWrittenAreNamed) {
  const fs::path dir = testing::ScratchDirectory("file_checks_output");
  std::ofstream(dir / "plain.txt") << "x";
  std::ofstream(dir / "ro.json") << "x";
  fs::permissions(dir / "ro.json", fs::perms::owner_read);
  EXPECT_EQ(OutputError(dir / "new.json"), "no error");
  EXPECT_FALSE(fs::exists(dir / "new.json.tmp"));  // the probe is removed
  EXPECT_EQ(OutputError(dir / "plain.txt"), "no error");  // writable: replaced atomically
  EXPECT_THAT(OutputError(""), HasSubstr("--output must name a file"));
  EXPECT_THAT(OutputError(dir), HasSubstr("is a directory, not a file"));
  EXPECT_THAT(OutputError(dir / "missing" / "x.json"), HasSubstr("does not exist"));
  EXPECT_THAT(OutputError(dir / "plain.txt" / "x.json"), HasSubstr("is not a folder"));
  EXPECT_THAT(OutputError(dir / "ro.json"), HasSubstr("is read-only"));
  if (fs::is_directory("/proc/self")) {
    EXPECT_THAT(OutputError("/proc/self/x.json"), HasSubstr("cannot write a file in '/proc/self'"));
  }
}

TEST(FileChecksTest, SmallTextFilesAreCapped) {
  const fs::path dir = testing::ScratchDirectory("file_checks_text");
  std::ofstream(dir / "a.json") << "{\"h\": 1}";
  EXPECT_EQ(ReadSmallTextFile(dir / "a.json", "parameters file"), "{\"h\": 1}");
  EXPECT_THROW(ReadSmallTextFile(dir / "a.json", "parameters file", 3), std::invalid_argument);
  EXPECT_EQ(ReadSmallTextFile(dir / "a.json", "parameters file", 8), "{\"h\": 1}");
  EXPECT_THROW(ReadSmallTextFile(dir / "none.json", "parameters file"), std::invalid_argument);
  EXPECT_THROW(ReadSmallTextFile(dir, "parameters file"), std::invalid_argument);
}

TEST(FileChecksTest, QuotingEscapesAndCuts) {
  EXPECT_EQ(QuoteForMessage("abc"), "abc");
  EXPECT_EQ(QuoteForMessage(std::string("a\0b\n\xff", 5)), "a\\x00b\\x0a\\xff");
  EXPECT_EQ(QuoteForMessage("abcdef", 3), "abc…");
}

TEST(FileChecksTest, TheTimeGridIsBoundedBeforeItIsAllocated) {
  EXPECT_EQ(UniformTimeGrid(1.0, 1000.0, 0.0).size(), 1001u);
  EXPECT_THROW(UniformTimeGrid(1e300, 1e300, 0.0), std::invalid_argument);  // was UB in llround
  EXPECT_THROW(UniformTimeGrid(4000.0, 1000.0, 0.0), std::invalid_argument);
  EXPECT_EQ(UniformTimeGrid(3999.999, 1000.0, 0.0).size(), 4'000'000u);
}

}  // namespace
}  // namespace hosmid
