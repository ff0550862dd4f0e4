// Big and hostile inputs for `hosmid identify` and `hosmid simulate` (docs/conventions.md
// §5, "Limits"): a 1 GB CSV, 10^7 rows, a line of 10^6 characters, a header only,
// binary garbage, a folder, an endless device, and output paths that cannot be written
// (a missing folder, a parent that is a regular file, a read-only file, /proc, a folder).
// Each must end with exit code 1, one stderr line naming the problem and no output —
// never a crash, an unbounded allocation or a half-written file. The big files are made
// in a scratch folder at test time: the 1 GB one sparse, the 10^7-row one 100 MB; the
// readers reject both before parsing (size, newline count), so each case is fast.

#include <sys/stat.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/file_checks.h"
#include "core/recording.h"
#include "tests/support/command_line.h"

namespace hosmid {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::StartsWith;
using testing::CommandRun;

class HostileInputTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    dir_ = testing::ScratchDirectory("hostile_" + name);
  }
  void TearDown() override {
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }

  fs::path Write(const std::string& name, const std::string& text) const {
    std::ofstream(dir_ / name, std::ios::binary) << text;
    return dir_ / name;
  }
  // A short valid recording (0.1 s at 3 kHz) for the output-path cases.
  fs::path GoodCsv() const {
    const CommandRun r = testing::RunHosmid(dir_, "simulate --output good.csv --duration 0.1");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return dir_ / "good.csv";
  }

  // Runs hosmid and checks the contract: exit code 1, one stderr line "hosmid: …"
  // containing `fragment`, and neither `output` (unless it existed before) nor its
  // temporary left in the folder.
  void ExpectRejected(const std::string& arguments, const std::string& fragment,
                      const fs::path& output, bool output_existed = false) const {
    const CommandRun r = testing::RunHosmid(dir_, arguments);
    EXPECT_EQ(r.exit_code, 1) << arguments << "\nstderr: " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << arguments << "\nstderr: " << r.err;
    EXPECT_THAT(r.err, StartsWith("hosmid: ")) << arguments;
    EXPECT_THAT(r.err, HasSubstr(fragment)) << arguments;
    if (!output_existed) {
      EXPECT_FALSE(fs::exists(output)) << arguments;
    }
    fs::path temporary = output;
    temporary += ".tmp";
    EXPECT_FALSE(fs::exists(temporary)) << arguments;
  }
  // The same recording CSV through identify --input and simulate --excitation.
  void ExpectBothReject(const fs::path& csv, const std::string& fragment) const {
    ExpectRejected(fmt::format("identify --input '{}' --output out.json", csv.string()), fragment,
                   dir_ / "out.json");
    ExpectRejected(fmt::format("simulate --excitation '{}' --output out.csv", csv.string()),
                   fragment, dir_ / "out.csv");
  }

  fs::path dir_;
};

TEST_F(HostileInputTest, AOneGigabyteCsvIsRejectedBySize) {
  const fs::path csv = Write("gigabyte.csv", "t,theta,psi,tau1,tau2\n0,0,0,0,0\n");
  fs::resize_file(csv, 1'000'000'000);  // sparse: no gigabyte written
  ExpectBothReject(csv, fmt::format("file too large: 1000000000 bytes (the limit is {} bytes",
                                    kMaxRecordingFileBytes));
}

TEST_F(HostileInputTest, TenMillionRowsAreRejectedBeforeParsing) {
  const fs::path csv = dir_ / "rows.csv";
  {
    std::ofstream out(csv, std::ios::binary);
    out << "t,theta,psi,tau1,tau2\n";
    const std::string block = [] {
      std::string b;
      for (int i = 0; i < 100'000; ++i) b += "0,0,0,0,0\n";
      return b;
    }();
    for (int i = 0; i < 100; ++i) out << block;  // 10^7 rows, 100 MB
  }
  ExpectBothReject(csv, fmt::format("more than {} rows (the limit): the file has 10000001 lines",
                                    kMaxRecordingRows));
}

TEST_F(HostileInputTest, ALineOfAMillionCharactersIsRejected) {
  const fs::path csv =
      Write("long_line.csv", "t,theta,psi,tau1,tau2\n0,0,0,0,0\n" + std::string(1'000'000, '7') + "\n");
  ExpectBothReject(csv, fmt::format("row 2: line longer than {} characters", kMaxCsvLineLength));
  const fs::path header = Write("long_header.csv", std::string(1'000'000, 'x'));
  ExpectBothReject(header, "header: line longer than");
}

TEST_F(HostileInputTest, AHeaderOnlyIsTooFewSamples) {
  ExpectBothReject(Write("header_only.csv", "t,theta,psi,tau1,tau2\n"),
                   "too few samples: 0 (at least 2 needed)");
}

TEST_F(HostileInputTest, BinaryGarbageIsOneReadableLine) {
  std::mt19937 generator(15);
  std::string bytes(1 << 16, '\0');
  for (char& c : bytes) c = static_cast<char>(generator() & 0xff);
  ExpectBothReject(Write("garbage.csv", bytes), "missing column 't' (the header is '");
  // Zeros (no newline in the first 64 kB) and a valid header over garbage rows.
  const fs::path zeros = Write("zeros.csv", "");
  fs::resize_file(zeros, 1 << 20);
  ExpectBothReject(zeros, "header: line longer than");
  ExpectBothReject(Write("garbage_rows.csv", "t,theta,psi,tau1,tau2\n\x01\x02,\xff,\r\x7f,0,0\n"),
                   "row 1: column 't' is not a number ('\\x01\\x02')");
}

TEST_F(HostileInputTest, AnEndlessDeviceStopsAtTheLineLimit) {
  if (!fs::exists("/dev/zero")) GTEST_SKIP() << "no /dev/zero";
  ExpectBothReject("/dev/zero", "header: line longer than");
}

TEST_F(HostileInputTest, AFolderIsNamedAsOne) {
  fs::create_directory(dir_ / "folder.csv");
  ExpectBothReject(dir_ / "folder.csv", "folder.csv' is a directory, not a file");
  ExpectRejected("simulate --params folder.csv --output out.csv",
                 "--params: parameters file 'folder.csv' is a directory, not a file", dir_ / "out.csv");
  ExpectRejected(fmt::format("identify --input '{}' --config folder.csv --output out.json",
                             GoodCsv().string()),
                 "options file 'folder.csv' is a directory, not a file", dir_ / "out.json");
}

TEST_F(HostileInputTest, JsonInputsAreCappedAndGarbageIsOneLine) {
  const fs::path big = Write("big.json", "{");
  fs::resize_file(big, kMaxJsonFileBytes + 1);
  ExpectRejected("simulate --params big.json --output out.csv",
                 fmt::format("parameters file 'big.json' is larger than {} bytes", kMaxJsonFileBytes),
                 dir_ / "out.csv");
  ExpectRejected(fmt::format("identify --input '{}' --config big.json --output out.json",
                             GoodCsv().string()),
                 "larger than", dir_ / "out.json");
  if (fs::exists("/dev/zero")) {
    ExpectRejected("simulate --params /dev/zero --output out.csv", "larger than", dir_ / "out.csv");
  }
  std::mt19937 generator(16);
  std::string bytes(4096, '\0');
  for (char& c : bytes) c = static_cast<char>(generator() & 0xff);
  Write("garbage.json", bytes);
  ExpectRejected("simulate --params garbage.json --output out.csv", "garbage.json: ",
                 dir_ / "out.csv");
}

TEST_F(HostileInputTest, UnwritableOutputsFailBeforeAnyWork) {
  const fs::path good = GoodCsv();
  Write("plain.txt", "a regular file\n");
  const fs::path read_only = Write("ro.json", "keep me\n");
  fs::permissions(read_only, fs::perms::owner_read | fs::perms::group_read | fs::perms::others_read);
  fs::create_directory(dir_ / "folder");
  struct Case {
    std::string output;
    std::string fragment;
    bool existed = false;
  };
  std::vector<Case> cases = {
      {"no/such/folder/out.json", "--output: the folder 'no/such/folder' does not exist"},
      {"plain.txt/out.json", "--output: 'plain.txt' is not a folder"},
      {"ro.json", "--output: 'ro.json' is read-only", true},
      {"folder", "--output: 'folder' is a directory, not a file", true},
  };
  // /proc refuses new files even to root, whom the permission bits do not stop.
  if (fs::is_directory("/proc/self")) {
    cases.push_back({"/proc/self/out.json", "--output: cannot write a file in '/proc/self'"});
  }
  for (const Case& c : cases) {
    const fs::path output = c.output.starts_with("/") ? fs::path(c.output) : dir_ / c.output;
    ExpectRejected(fmt::format("identify --input '{}' --output '{}' --estimator separated",
                               good.string(), c.output),
                   c.fragment, output, c.existed);
    ExpectRejected(fmt::format("simulate --output '{}' --duration 0.1", c.output), c.fragment,
                   output, c.existed);
  }
  EXPECT_EQ(testing::ReadText(read_only), "keep me\n");
  EXPECT_TRUE(fs::is_directory(dir_ / "folder"));
}

TEST_F(HostileInputTest, SimulateBoundsTheSamplesItAllocates) {
  ExpectRejected("simulate --output out.csv --duration 1e300 --rate 1e300",
                 fmt::format("more than the {} a recording may hold", kMaxRecordingRows),
                 dir_ / "out.csv");
  ExpectRejected("simulate --output out.csv --duration 3000 --rate 3000",
                 "gives 9e+06 samples, more than", dir_ / "out.csv");
}

}  // namespace
}  // namespace hosmid
