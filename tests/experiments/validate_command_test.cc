// `hosmid validate` end to end (docs/validation.md): the validation document of a good
// record, a mismatch on a wrong model, the figure (validate --plot, identify --plot), and
// every bad-input case: exit code 1 (2 for command-line misuse, which CLI11 reports), one
// stderr line naming the problem, and no output file.

#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/support/command_line.h"

namespace hosmid {
namespace {

namespace fs = std::filesystem;

using testing::CommandRun;
using testing::ReadText;

bool HaveGnuplot() { return std::system("gnuplot --version > /dev/null 2>&1") == 0; }

class ValidateCommandTest : public ::testing::Test {
 protected:
  static fs::path Directory() { return fs::temp_directory_path() / fmt::format("hosmid_validate_test_{}", ::getpid()); }
  // 2 s at 2 kHz of the paper's gyroscope, 1e-6 rad of noise.
  static fs::path GoodCsv() { return Directory() / "good.csv"; }

  static void SetUpTestSuite() {
    fs::create_directories(Directory());
    const CommandRun r =
        Hosmid(fmt::format("simulate --output {} --duration 2 --rate 2000 --noise 1e-6 --seed 3", GoodCsv().string()));
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() { fs::remove_all(Directory()); }

  static CommandRun Hosmid(const std::string& arguments) { return testing::RunHosmid(Directory(), arguments); }

  static std::vector<std::string> GoodLines() {
    std::vector<std::string> lines;
    std::ifstream in(GoodCsv());
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    return lines;
  }
  static fs::path Write(const std::string& name, const std::string& text) {
    const fs::path path = Directory() / name;
    std::ofstream(path) << text;
    return path;
  }
  static fs::path WriteLines(const std::string& name, const std::vector<std::string>& lines) {
    std::string text;
    for (const std::string& line : lines) text += line + "\n";
    return Write(name, text);
  }

  // validate with `arguments` (the output is <name>.json) must fail with `exit_code`,
  // one stderr line holding every fragment, and no output file.
  static void ExpectRejected(const std::string& name, const std::string& arguments,
                             const std::vector<std::string>& fragments, int exit_code = 1) {
    const fs::path output = Directory() / (name + ".json");
    const CommandRun r = Hosmid(fmt::format("validate {} --output {}", arguments, output.string()));
    EXPECT_EQ(r.exit_code, exit_code) << name << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << name << ": stderr: " << r.err;
    for (const std::string& fragment : fragments) {
      EXPECT_NE(r.err.find(fragment), std::string::npos) << name << ": stderr lacks '" << fragment << "': " << r.err;
    }
    EXPECT_FALSE(fs::exists(output)) << output;
    for (const auto& entry : fs::directory_iterator(Directory())) {
      EXPECT_NE(entry.path().filename().string().rfind(name + ".json", 0), 0u) << "left behind: " << entry.path();
    }
  }
};

TEST_F(ValidateCommandTest, TrueModelIsConsistentAndTheDocumentHasItsShape) {
  const fs::path output = Directory() / "paper.json";
  const CommandRun r =
      Hosmid(fmt::format("validate --params paper --input {} --output {}", GoodCsv().string(), output.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("paper: consistent on"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("residual tests: whiteness passed"), std::string::npos) << r.out;
  const nlohmann::json j = nlohmann::json::parse(ReadText(output));
  EXPECT_EQ(j["verdict"], "consistent") << j["message"];
  for (const char* c : {"theta", "psi"}) {
    EXPECT_GE(j["channels"][c]["fit_percent"].get<double>(), 99.9) << c;
    EXPECT_NEAR(j["channels"][c]["residual_rms_rad"].get<double>(), 1e-6, 0.1e-6) << c;
    EXPECT_NEAR(j["channels"][c]["noise_sigma_rad"].get<double>(), 1e-6, 0.15e-6) << c;
  }
  for (const char* t : {"whiteness", "input_correlation"}) {
    EXPECT_EQ(j["tests"][t]["passed"], true) << t;
    EXPECT_TRUE(j["tests"][t]["worst_lag"].is_number_integer()) << t;
    EXPECT_LT(j["tests"][t]["statistic"].get<double>(), j["tests"][t]["threshold"].get<double>()) << t;
  }
  EXPECT_TRUE(j["message"].is_string());
  EXPECT_EQ(j["samples"], 4001);
}

TEST_F(ValidateCommandTest, AWrongModelIsAMismatchNamingTheTest) {
  const fs::path params = Write("wrong_k2.json",
                                R"({"h": 0.44, "Jy": 7e-4, "Jz": 9e-4, "k1": 4e-3, "k2": 3.2e-3, "k3": 4e-3, "k4": 3.1e-3})");
  const fs::path output = Directory() / "wrong.json";
  const CommandRun r = Hosmid(
      fmt::format("validate --params {} --input {} --output {}", params.string(), GoodCsv().string(), output.string()));
  ASSERT_EQ(r.exit_code, 0) << "a mismatch is a result, not an error: " << r.err;
  const nlohmann::json j = nlohmann::json::parse(ReadText(output));
  EXPECT_EQ(j["verdict"], "mismatch");
  EXPECT_EQ(j["tests"]["whiteness"]["passed"], false);
  EXPECT_NE(j["message"].get<std::string>().find("whiteness"), std::string::npos) << j["message"];
  EXPECT_NE(r.out.find("mismatch"), std::string::npos) << r.out;
}

TEST_F(ValidateCommandTest, ValidatePlotWritesTheFigure) {
  if (!HaveGnuplot()) GTEST_SKIP() << "gnuplot not installed";
  const fs::path png = Directory() / "figure" / "validation.png";
  fs::create_directories(png.parent_path());
  const CommandRun r = Hosmid(fmt::format("validate --params paper --input {} --output {} --plot {}",
                                          GoodCsv().string(), (Directory() / "plotted.json").string(), png.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_TRUE(fs::exists(png)) << r.out << r.err;
  EXPECT_GT(fs::file_size(png), 20000u) << "a six-panel figure";
  EXPECT_TRUE(fs::exists(png.parent_path() / "validation_traces.csv"));
  EXPECT_TRUE(fs::exists(png.parent_path() / "validation_correlation.csv"));
  EXPECT_NE(r.out.find("wrote " + png.string()), std::string::npos) << r.out;
  // The title names the record; its '_' is literal, not gnuplot's subscript.
  fs::copy_file(GoodCsv(), Directory() / "held_out.csv", fs::copy_options::overwrite_existing);
  const CommandRun u = Hosmid(fmt::format("validate --params paper --input {} --output {} --plot {}",
                                          (Directory() / "held_out.csv").string(),
                                          (Directory() / "underscore.json").string(), png.string()));
  ASSERT_EQ(u.exit_code, 0) << u.err;
  EXPECT_NE(ReadText(png.parent_path() / "validation.gp").find("held\\\\_out.csv — consistent"), std::string::npos);
}

TEST_F(ValidateCommandTest, PlotThatWouldOverwriteTheRecordIsRejected) {
  // The figure's data file rec_traces.csv is the record itself: rejected before anything
  // is written, the record untouched.
  const fs::path record = Directory() / "rec_traces.csv";
  fs::copy_file(GoodCsv(), record, fs::copy_options::overwrite_existing);
  const std::string before = ReadText(record);
  ExpectRejected("overwrite", fmt::format("--params paper --input {} --plot {}", record.string(),
                                          (Directory() / "rec.png").string()),
                 {"would overwrite", "rec_traces.csv"});
  EXPECT_EQ(ReadText(record), before);
  EXPECT_FALSE(fs::exists(Directory() / "rec.png"));
}

TEST_F(ValidateCommandTest, IdentifyPlotWritesTheFigureOfTheFittedRecord) {
  if (!HaveGnuplot()) GTEST_SKIP() << "gnuplot not installed";
  const fs::path png = Directory() / "identify_fit.png";
  const CommandRun r = Hosmid(fmt::format("identify --input {} --output {} --plot {}", GoodCsv().string(),
                                          (Directory() / "identified.json").string(), png.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_TRUE(fs::exists(png)) << r.out << r.err;
  EXPECT_GT(fs::file_size(png), 20000u);
  const std::string script = ReadText(Directory() / "identify_fit.gp");
  EXPECT_NE(script.find("(fitted record)"), std::string::npos);
  EXPECT_NE(script.find("consistent"), std::string::npos) << "the fit on its own record passes";
}

// A multiple-shooting fit's figure shows what the fit saw: each segment from its own state
// (a free simulation over the whole record would show the drift the segments remove).
TEST_F(ValidateCommandTest, IdentifyPlotOfASegmentedFitSimulatesEachSegmentFromItsState) {
  if (!HaveGnuplot()) GTEST_SKIP() << "gnuplot not installed";
  const fs::path png = Directory() / "identify_segments.png";
  const CommandRun r =
      Hosmid(fmt::format("identify --input {} --output {} --segments 1 --model nominal --plot {}", GoodCsv().string(),
                         (Directory() / "identified_segments.json").string(), png.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_TRUE(fs::exists(png)) << r.out << r.err;
  const std::string script = ReadText(Directory() / "identify_segments.gp");
  EXPECT_NE(script.find("(fitted record, 2 segments, each from its fitted state)"), std::string::npos) << r.out;
  EXPECT_NE(script.find("consistent"), std::string::npos) << "the fit on its own record passes";
}

TEST_F(ValidateCommandTest, IdentifyResultIsAcceptedAsTheModel) {
  const fs::path result = Directory() / "id_result.json";
  ASSERT_EQ(Hosmid(fmt::format("identify --input {} --output {}", GoodCsv().string(), result.string())).exit_code, 0);
  const fs::path other = Directory() / "other.csv";
  ASSERT_EQ(Hosmid(fmt::format("simulate --output {} --duration 2 --rate 3000 --noise 1e-6 --seed 4 "
                               "--initial-state 1e-3,0,-1e-3,0",
                               other.string()))
                .exit_code,
            0);
  const fs::path output = Directory() / "held_out.json";
  const CommandRun r = Hosmid(
      fmt::format("validate --params {} --input {} --output {}", result.string(), other.string(), output.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(ReadText(output));
  EXPECT_EQ(j["verdict"], "consistent") << j["message"];
  EXPECT_NEAR(j["initial_state"]["theta"].get<double>(), 1e-3, 1e-6);
  EXPECT_NEAR(j["initial_state"]["psi"].get<double>(), -1e-3, 1e-6);
}

TEST_F(ValidateCommandTest, MissingParamsFile) {
  ExpectRejected("missing_params", fmt::format("--params {} --input {}", (Directory() / "nope.json").string(),
                                               GoodCsv().string()),
                 {"nope.json"});
}

TEST_F(ValidateCommandTest, ParamsMissingAKey) {
  const fs::path params = Write("params_no_k4.json", R"({"h": 0.44, "Jy": 7e-4, "Jz": 9e-4, "k1": 4e-3, "k2": 3.1e-3, "k3": 4e-3})");
  ExpectRejected("no_k4", fmt::format("--params {} --input {}", params.string(), GoodCsv().string()), {"k4"});
}

TEST_F(ValidateCommandTest, MissingInputFile) {
  ExpectRejected("missing_input", fmt::format("--params paper --input {}", (Directory() / "nope.csv").string()),
                 {"cannot open", "nope.csv"});
}

TEST_F(ValidateCommandTest, RecordWithAMissingColumn) {
  std::vector<std::string> lines = GoodLines();
  for (std::string& line : lines) line = line.substr(0, line.rfind(','));
  ASSERT_EQ(lines[0], "t,theta,psi,tau1");
  ExpectRejected("missing_column",
                 fmt::format("--params paper --input {}", WriteLines("missing_column.csv", lines).string()),
                 {"missing column 'tau2'"});
}

TEST_F(ValidateCommandTest, RowWithFewerCellsThanTheHeader) {
  std::vector<std::string> lines = GoodLines();
  lines[9] = lines[9].substr(0, lines[9].rfind(','));
  ExpectRejected("mismatched_columns",
                 fmt::format("--params paper --input {}", WriteLines("mismatched_columns.csv", lines).string()),
                 {"row 9"});
}

TEST_F(ValidateCommandTest, TooShortRecord) {
  std::vector<std::string> lines = GoodLines();
  lines.resize(31);  // header + 30 rows
  ExpectRejected("too_short", fmt::format("--params paper --input {}", WriteLines("too_short.csv", lines).string()),
                 {"too few samples"});
}

TEST_F(ValidateCommandTest, PlotIntoAMissingFolder) {
  ExpectRejected("plot_missing_folder",
                 fmt::format("--params paper --input {} --plot {}", GoodCsv().string(),
                             (Directory() / "no_such_folder" / "v.png").string()),
                 {"--plot", "no_such_folder"});
}

TEST_F(ValidateCommandTest, SignificanceOutOfRange) {
  ExpectRejected("bad_significance", fmt::format("--params paper --input {} --significance 1.5", GoodCsv().string()),
                 {"significance must be in (0, 1)"});
}

TEST_F(ValidateCommandTest, SignificanceNotANumberIsCommandLineMisuse) {
  ExpectRejected("nan_significance", fmt::format("--params paper --input {} --significance abc", GoodCsv().string()),
                 {"--significance"}, 2);
}

TEST_F(ValidateCommandTest, MissingRequiredOption) {
  ExpectRejected("no_params", fmt::format("--input {}", GoodCsv().string()), {"--params"}, 2);
}

}  // namespace
}  // namespace hosmid
