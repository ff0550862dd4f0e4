// The third-party solvers stay quiet (solvers/solver_logging.h, docs/conventions.md §5),
// through the real binary (build/bin/hosmid). The record is one the output-error fit
// struggles with: a spring-free gyroscope (k1 = k3 = 0, small k2, k4) at 50 Hz for 60 s,
// its multisine clipped to 60 % of its peak, 1e-4 rad of noise. On it Ceres logs, through
// glog, "Error in evaluating the ResidualBlock" dumps (with "WARNING: Logging before
// InitGoogleLogging() is written to STDERR" first): before solvers/solver_logging.h
// `hosmid identify` printed both between its own lines. Now stderr holds none of glog's
// lines and glog writes no log file; --verbose shows the solvers' own output.

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/support/command_line.h"

namespace hosmid {
namespace {

namespace fs = std::filesystem;

using ::testing::HasSubstr;
using ::testing::Not;
using testing::CommandRun;
using testing::ReadText;

// A glog line: severity, date (glog 0.6 prints the year: W20260101, older glogs W0101),
// time, e.g. "W20261223 21:56:58.549896 18632 residual_block.cc:129] ".
const std::regex& GlogLine() {
  static const std::regex line(R"((^|\n)[IWEF]\d{4}(\d{4})? \d\d:\d\d:\d\d)");
  return line;
}

// Every trace of glog's on `err`, one description per kind found (empty: none).
std::vector<std::string> GlogTraces(const std::string& err) {
  std::vector<std::string> found;
  if (std::regex_search(err, GlogLine())) found.push_back("a glog line ([IWEF]date time ...)");
  for (const char* text : {"Logging before InitGoogleLogging", "Error in evaluating the ResidualBlock",
                           "residual_block.cc", "levenberg_marquardt_strategy.cc", "trust_region_minimizer.cc",
                           "covariance_impl.cc"}) {
    if (err.find(text) != std::string::npos) found.push_back(text);
  }
  return found;
}

// Files glog would have written to its log directory (name.host.user.log.SEVERITY.date…).
std::vector<std::string> LogFiles(const fs::path& dir) {
  std::vector<std::string> names;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name.find(".log.") != std::string::npos || name.find(".INFO") != std::string::npos ||
        name.find(".WARNING") != std::string::npos || name.find(".ERROR") != std::string::npos) {
      names.push_back(name);
    }
  }
  return names;
}

class QuietSolversTest : public ::testing::Test {
 protected:
  static fs::path Directory() { return directory_; }
  static fs::path LogDirectory() { return Directory() / "glog"; }

  static void SetUpTestSuite() {
    directory_ = testing::ScratchDirectory("quiet_solvers");
    fs::create_directories(LogDirectory());
    // glog's default log directory (DefaultLogDir: GOOGLE_LOG_DIR, else TEST_TMPDIR, else
    // /tmp): log files, if any, land here where the tests look for them.
    ::setenv("GOOGLE_LOG_DIR", LogDirectory().c_str(), 1);
    std::ofstream(Directory() / "spring_free.json")
        << R"({"h": 0.116, "Jy": 0.0037, "Jz": 0.0229, "k1": 0, "k2": 1e-4, "k3": 0, "k4": 1e-4})";
    CommandRun r = Hosmid("simulate --params spring_free.json --duration 60 --rate 50 --output multisine.csv");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    WriteClippedTorques(Directory() / "multisine.csv", Directory() / "clipped_torques.csv", 0.6);
    r = Hosmid("simulate --params spring_free.json --excitation clipped_torques.csv --noise 1e-4 --output "
               "struggling.csv");
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() {
    ::unsetenv("GOOGLE_LOG_DIR");
    fs::remove_all(Directory());
  }

  static CommandRun Hosmid(const std::string& arguments) { return testing::RunHosmid(Directory(), arguments); }

  // The torques (t, tau1, tau2) of a recording CSV, clipped to `fraction` of their peak.
  static void WriteClippedTorques(const fs::path& recording, const fs::path& torques, double fraction) {
    std::ifstream in(recording);
    std::string header;
    std::getline(in, header);
    ASSERT_EQ(header.rfind("t,theta,psi,tau1,tau2", 0), 0u) << header;
    std::vector<std::vector<double>> rows;
    double peak = 0.0;
    for (std::string line; std::getline(in, line);) {
      std::vector<double> cells;
      std::stringstream s(line);
      for (std::string cell; std::getline(s, cell, ',');) cells.push_back(std::stod(cell));
      ASSERT_GE(cells.size(), 5u) << line;
      peak = std::max({peak, std::abs(cells[3]), std::abs(cells[4])});
      rows.push_back(cells);
    }
    ASSERT_GT(peak, 0.0);
    const double limit = fraction * peak;
    std::ofstream out(torques);
    out << "t,tau1,tau2\n";
    for (const std::vector<double>& r : rows) {
      out << fmt::format("{},{},{}\n", r[0], std::clamp(r[3], -limit, limit), std::clamp(r[4], -limit, limit));
    }
  }

  static inline fs::path directory_;
};

// A fit forced to fail on it: the nominal model with k2 held at 1 N·m·s/rad, four orders
// of magnitude off (Ceres' evaluations fail and it logs them).
constexpr const char* kForcedFailure = " --model nominal --fix k2=1";

TEST_F(QuietSolversTest, IdentifyPrintsNoSolverLogOnAStrugglingRecord) {
  for (const std::string extra : {"", kForcedFailure}) {
    const CommandRun run = Hosmid("identify --input struggling.csv --output result.json" + extra);
    // The fit may or may not be usable; whichever, stderr holds only hosmid's own lines.
    EXPECT_THAT(GlogTraces(run.err), ::testing::IsEmpty()) << extra << ": " << run.err.substr(0, 2000);
    EXPECT_THAT(LogFiles(LogDirectory()), ::testing::IsEmpty());
    EXPECT_THAT(LogFiles(Directory()), ::testing::IsEmpty());
    EXPECT_FALSE(run.out.empty() && run.err.empty()) << "identify said nothing";
  }
}

TEST_F(QuietSolversTest, IdentifyVerboseShowsTheSolversOwnWarnings) {
  const CommandRun run =
      Hosmid(std::string("identify --input struggling.csv --output verbose.json --verbose") + kForcedFailure);
  EXPECT_EQ(run.exit_code == 0, fs::exists(Directory() / "verbose.json")) << run.err.substr(0, 2000);
  // Ceres' own warnings and errors, as glog prints them, now that the user asked.
  EXPECT_TRUE(std::regex_search(run.err, GlogLine())) << run.err.substr(0, 2000);
  EXPECT_THAT(run.err, HasSubstr("evaluation failed"));
  // Ceres' own progress table and report of each solve.
  EXPECT_THAT(run.err, HasSubstr("iter      cost"));
  EXPECT_THAT(run.err, HasSubstr("Solver Summary"));
  EXPECT_THAT(run.err, HasSubstr("ceres: output-error fit"));
  // glog was initialized before Ceres logged (no "Logging before InitGoogleLogging"), and
  // logs to stderr only.
  EXPECT_THAT(run.err, Not(HasSubstr("Logging before InitGoogleLogging")));
  EXPECT_THAT(LogFiles(LogDirectory()), ::testing::IsEmpty());
  EXPECT_THAT(LogFiles(Directory()), ::testing::IsEmpty());
}

TEST_F(QuietSolversTest, ValidateTakesVerboseAndValidatesTheSame) {
  const std::string validate = "validate --params spring_free.json --input struggling.csv --output validation.json";
  const CommandRun quiet = Hosmid(validate);
  ASSERT_EQ(quiet.exit_code, 0) << quiet.err;
  EXPECT_THAT(GlogTraces(quiet.err), ::testing::IsEmpty()) << quiet.err.substr(0, 2000);
  const std::string quiet_validation = ReadText(Directory() / "validation.json");
  const CommandRun verbose = Hosmid(validate + " --verbose");
  ASSERT_EQ(verbose.exit_code, 0) << verbose.err;
  EXPECT_EQ(ReadText(Directory() / "validation.json"), quiet_validation);
  EXPECT_EQ(verbose.out, quiet.out);
}

TEST_F(QuietSolversTest, DesignExcitationVerboseShowsNloptsStagesAndDesignsTheSame) {
  const std::string design =
      "design-excitation --duration 2 --rate 1000 --max-torque 0.008 --max-angle-deg 0.5 --evaluations 30 ";
  const CommandRun quiet = Hosmid(design + "--output quiet_torques.csv");
  ASSERT_EQ(quiet.exit_code, 0) << quiet.err;
  EXPECT_THAT(quiet.err, Not(HasSubstr("nlopt:")));
  const CommandRun verbose = Hosmid(design + "--output verbose_torques.csv --verbose");
  ASSERT_EQ(verbose.exit_code, 0) << verbose.err;
  EXPECT_THAT(verbose.err, HasSubstr("nlopt: L-BFGS stage p-norms 8/32"));
  EXPECT_THAT(verbose.err, HasSubstr("nlopt: L-BFGS stage p-norms 128/512"));
  // hosmid's own progress is there either way.
  EXPECT_THAT(quiet.err, HasSubstr("evaluation 30"));
  EXPECT_THAT(verbose.err, HasSubstr("evaluation 30"));
  EXPECT_EQ(ReadText(Directory() / "verbose_torques.csv"), ReadText(Directory() / "quiet_torques.csv"));
}

}  // namespace
}  // namespace hosmid
