// `hosmid identify` end to end (docs/conventions.md §5): every bad-input case ends with a non-zero exit,
// one stderr line naming the problem (and the row), and no output file; an unusable
// estimate is one line with the estimator's status and cause; a good record gives a
// result JSON that ParametersFromJson and EstimateFromResultJson read back, close to the
// truth.

#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/parameters.h"
#include "estimators/result_json.h"
#include "tests/support/command_line.h"
#include "tests/support/estimator_reference_problems.h"

namespace hosmid {
namespace {

namespace fs = std::filesystem;

using testing::CommandRun;
using testing::ReadText;

class IdentifyCommandTest : public ::testing::Test {
 protected:
  static fs::path Directory() {
    return fs::temp_directory_path() / fmt::format("hosmid_identify_test_{}", ::getpid());
  }
  // A noiseless 10 s recording of the paper's gyroscope under the default multisine.
  static fs::path GoodCsv() { return Directory() / "good.csv"; }

  static void SetUpTestSuite() {
    fs::create_directories(Directory());
    const CommandRun r = Hosmid(fmt::format("simulate --output {}", GoodCsv().string()));
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() { fs::remove_all(Directory()); }

  static CommandRun Hosmid(const std::string& arguments) {
    return testing::RunHosmid(Directory(), arguments);
  }

  // The good recording's lines (0 = header), to be edited into bad ones.
  static std::vector<std::string> GoodLines() {
    std::vector<std::string> lines;
    std::ifstream in(GoodCsv());
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    return lines;
  }
  static fs::path WriteLines(const std::string& name, const std::vector<std::string>& lines) {
    const fs::path path = Directory() / name;
    std::ofstream out(path);
    for (const std::string& line : lines) out << line << "\n";
    return path;
  }
  // Replaces cell `column` (0-based) of `line`.
  static std::string WithCell(const std::string& line, int column, const std::string& value) {
    std::vector<std::string> cells;
    std::stringstream s(line);
    for (std::string cell; std::getline(s, cell, ',');) cells.push_back(cell);
    cells.at(static_cast<std::size_t>(column)) = value;
    std::string joined;
    for (std::size_t i = 0; i < cells.size(); ++i) joined += (i ? "," : "") + cells[i];
    return joined;
  }

  // Runs identify on `input` and checks the docs/conventions.md §5 bad-input contract.
  static CommandRun ExpectRejected(const fs::path& input, const std::vector<std::string>& fragments,
                                   const std::string& extra = "") {
    const fs::path output = Directory() / (input.stem().string() + "_result.json");
    const CommandRun r = Hosmid(fmt::format("identify --input {} --output {} {}", input.string(),
                                     output.string(), extra));
    EXPECT_NE(r.exit_code, 0) << input;
    EXPECT_NE(r.exit_code, -1) << "crashed: " << input;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "stderr: " << r.err;
    for (const std::string& fragment : fragments) {
      EXPECT_NE(r.err.find(fragment), std::string::npos)
          << "stderr lacks '" << fragment << "': " << r.err;
    }
    EXPECT_FALSE(fs::exists(output)) << output;
    // No temporary left behind either.
    for (const auto& entry : fs::directory_iterator(Directory())) {
      EXPECT_EQ(entry.path().string().find(output.filename().string()), std::string::npos)
          << entry.path();
    }
    return r;
  }
};

TEST_F(IdentifyCommandTest, MissingFile) {
  ExpectRejected(Directory() / "does_not_exist.csv", {"cannot open", "does_not_exist.csv"});
}

TEST_F(IdentifyCommandTest, MissingColumn) {
  std::vector<std::string> lines = GoodLines();
  for (std::string& line : lines) line = line.substr(0, line.rfind(','));  // drop the last column
  ASSERT_EQ(lines[0], "t,theta,psi,tau1");
  ExpectRejected(WriteLines("missing_column.csv", lines), {"missing column 'tau2'"});
}

TEST_F(IdentifyCommandTest, NonNumericCell) {
  std::vector<std::string> lines = GoodLines();
  lines[5] = WithCell(lines[5], 1, "abc");
  ExpectRejected(WriteLines("non_numeric.csv", lines), {"row 5", "theta", "not a number"});
}

TEST_F(IdentifyCommandTest, NotANumber) {
  std::vector<std::string> lines = GoodLines();
  lines[7] = WithCell(lines[7], 2, "nan");
  ExpectRejected(WriteLines("nan.csv", lines), {"row 7", "psi", "not finite"});
}

TEST_F(IdentifyCommandTest, Infinity) {
  std::vector<std::string> lines = GoodLines();
  lines[12] = WithCell(lines[12], 3, "inf");
  ExpectRejected(WriteLines("inf.csv", lines), {"row 12", "tau1", "not finite"});
}

TEST_F(IdentifyCommandTest, TimeNotIncreasing) {
  std::vector<std::string> lines = GoodLines();
  lines[10] = WithCell(lines[10], 0, lines[9].substr(0, lines[9].find(',')));
  ExpectRejected(WriteLines("time_repeats.csv", lines), {"row 10", "not strictly increasing"});
}

// A missed sample is bridged and a gap splits the log (tests/experiments/real_logs_command_test.cc);
// time that runs backwards is an error naming its row.
TEST_F(IdentifyCommandTest, TimeRunningBackwards) {
  std::vector<std::string> lines = GoodLines();
  std::swap(lines[20], lines[21]);
  ExpectRejected(WriteLines("backwards.csv", lines), {"row 21", "time is not strictly increasing: it runs backwards"});
}

TEST_F(IdentifyCommandTest, TooFewSamples) {
  std::vector<std::string> lines = GoodLines();
  lines.resize(6);  // header + 5 rows
  ExpectRejected(WriteLines("too_few.csv", lines), {"too few samples"});
}

TEST_F(IdentifyCommandTest, TorquesThatDoNotExcite) {
  std::vector<std::string> lines = GoodLines();
  for (std::size_t k = 1; k < lines.size(); ++k) lines[k] = WithCell(WithCell(lines[k], 3, "0"), 4, "0");
  ExpectRejected(WriteLines("zero_torque.csv", lines), {"torques do not excite the system"});
}

// An estimate that is not usable is reported as "<input>: <estimator> <status>:
// <message>" with the estimator's own cause — here output-error's insufficient
// excitation from an (impossibly strict) standard-error limit, not the torques.
TEST_F(IdentifyCommandTest, AnUnusableEstimateIsReportedWithItsOwnCause) {
  const fs::path noisy = Directory() / "short_noisy.csv";
  ASSERT_EQ(Hosmid(fmt::format("simulate --output {} --duration 2 --noise 1e-6 --seed 5",
                               noisy.string()))
                .exit_code,
            0);
  const fs::path config =
      WriteLines("strict_config.json", {R"({"output_error": {"max_relative_standard_error": 1e-9}})"});
  const CommandRun r = ExpectRejected(
      noisy,
      {fmt::format("{}: output-error insufficient-excitation: ", noisy.string()), "standard error"},
      "--estimator output-error --config " + config.string());
  EXPECT_EQ(r.err.find("torques do not excite"), std::string::npos) << r.err;
}

TEST_F(IdentifyCommandTest, UnknownEstimator) {
  ExpectRejected(GoodCsv(), {"unknown estimator 'eq12'", "separated"}, "--estimator eq12");
}

TEST_F(IdentifyCommandTest, ConfigWithAnUnknownKey) {
  const fs::path config = WriteLines("bad_config.json", {R"({"separated": {"regresors": "exact"}})"});
  ExpectRejected(GoodCsv(), {"unknown key 'separated.regresors'"},
                 "--config " + config.string());
}

TEST_F(IdentifyCommandTest, GoodRecordGivesAResultCloseToTheTruth) {
  const fs::path output = Directory() / "good_result.json";
  const CommandRun r = Hosmid(fmt::format("identify --input {} --output {} --estimator separated",
                                   GoodCsv().string(), output.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_TRUE(fs::exists(output));
  const std::string json = ReadText(output);
  for (const char* key : {"\"estimator\": \"separated\"", "\"standard_errors\"", "\"diagnostics\"",
                          "\"converged\": true", "\"stages\"", "\"wall_time_s\"",
                          "\"law_of_gyroscope_h\"", "\"condition_number_joint\"", "\"residual_rms_rad\""}) {
    EXPECT_NE(json.find(key), std::string::npos) << key << " missing in " << json;
  }
  const Parameters p = ParametersFromJson(json);
  EXPECT_LT(testing::WorstRelativeError(p, Parameters::Paper()), 1e-3)
      << testing::RelativeErrors(p, Parameters::Paper());
  // The whole estimate reads back too (estimators/result_json.h), the same parameters.
  const Estimate e = EstimateFromResultJson(json);
  EXPECT_EQ(ToVector(e.parameters), ToVector(p));
  // The human table names every parameter.
  for (std::string_view name : kParameterNames) {
    EXPECT_NE(r.out.find(fmt::format("  {} ", name)), std::string::npos) << r.out;
  }
}

TEST_F(IdentifyCommandTest, NoisyRecordSeparatedBeatsThePaperByFar) {
  // This suite's target at the paper's Table 2 noise (1e-6 rad; measured figures in docs/estimators.md, "Measured accuracy"): separated worst ≤ 30 %
  // (the paper: 950 %), with identify's default differentiator.
  const fs::path noisy = Directory() / "noisy.csv";
  ASSERT_EQ(Hosmid(fmt::format("simulate --output {} --noise 1e-6 --seed 3", noisy.string())).exit_code, 0);
  const fs::path output = Directory() / "noisy_result.json";
  const CommandRun r = Hosmid(fmt::format("identify --input {} --output {} --estimator separated",
                                   noisy.string(), output.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Parameters p = ParametersFromJson(ReadText(output));
  EXPECT_LT(testing::WorstRelativeError(p, Parameters::Paper()), 0.3)
      << testing::RelativeErrors(p, Parameters::Paper());
}

TEST_F(IdentifyCommandTest, EveryEstimatorRunsFromTheCommandLine) {
  for (const char* name : {"eq9", "eq11", "joint"}) {
    const fs::path output = Directory() / fmt::format("result_{}.json", name);
    const CommandRun r = Hosmid(fmt::format("identify --input {} --output {} --estimator {}",
                                     GoodCsv().string(), output.string(), name));
    EXPECT_EQ(r.exit_code, 0) << name << ": " << r.err;
    EXPECT_TRUE(fs::exists(output)) << name;
  }
}

}  // namespace
}  // namespace hosmid

namespace hosmid {
namespace {

// Several --input: one joint fit, a "records" entry per record, the human summary names
// each; another estimator than output-error is refused in one line.
TEST_F(IdentifyCommandTest, SeveralRecordsAreFittedTogether) {
  const fs::path a = Directory() / "joint_a.csv", b = Directory() / "joint_b.csv";
  ASSERT_EQ(Hosmid(fmt::format("simulate --output {} --duration 3 --noise 1e-6 --seed 3", a.string())).exit_code, 0);
  ASSERT_EQ(Hosmid(fmt::format("simulate --output {} --duration 2 --rate 2000 --start 4 --noise 1e-6 --seed 4 "
                               "--initial-state 0.001,0,0,0",
                               b.string()))
                .exit_code,
            0);
  const fs::path output = Directory() / "joint.json";
  const CommandRun r = Hosmid(fmt::format("identify --input {} --input {} --output {} --model nominal", a.string(),
                                          b.string(), output.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("joint fit of 2 records"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("joint_b.csv: 4001 samples at 2000 Hz"), std::string::npos) << r.out;
  const std::string json = ReadText(output);
  for (const char* key : {"\"records\"", "\"own\"", "\"agrees\": true", "\"worst_disagreement_std\"",
                          "\"residual_tests\"", "joint_a.csv, "}) {
    EXPECT_NE(json.find(key), std::string::npos) << key << " missing in " << json;
  }
  // Every parameter within 4 of its joint standard error of the truth.
  const Estimate joint = EstimateFromResultJson(json);
  ASSERT_TRUE(joint.standard_errors.has_value());
  const ParameterVector error = ToVector(joint.parameters) - ToVector(Parameters::Paper());
  for (int i = 0; i < 7; ++i) {
    EXPECT_LT(std::abs(error[i]), 4.0 * (*joint.standard_errors)[i]) << kParameterNames[i];
  }

  // An equation-error strategy stacks the records' rows; eq9 (4 samples of one record)
  // refuses them, naming why, and writes nothing.
  const fs::path stacked = Directory() / "joint_separated.json";
  const CommandRun sep = Hosmid(fmt::format("identify --input {} --input {} --output {} --estimator separated",
                                            a.string(), b.string(), stacked.string()));
  EXPECT_EQ(sep.exit_code, 0) << sep.err;
  EXPECT_TRUE(fs::exists(stacked));
  const fs::path refused = Directory() / "joint_refused.json";
  const CommandRun e = Hosmid(fmt::format("identify --input {} --input {} --output {} --estimator eq9",
                                          a.string(), b.string(), refused.string()));
  EXPECT_EQ(e.exit_code, 1);
  EXPECT_NE(e.err.find("eq9 estimates from one record and cannot use 2 records together"), std::string::npos)
      << e.err;
  EXPECT_FALSE(fs::exists(refused));
}

// --friction-velocity: the v_s of every fit. A record whose friction rounds off at
// v_s = 0.02 rad/s is fitted with it, the Coulomb torques within 2 %; with the default
// 1e-3 the friction law is another one, and coulomb1 comes out 20 × too small (on this
// 2 s record at the noise all the same; on 4 s the fit misses it, 1.9 ×).
TEST_F(IdentifyCommandTest, FrictionVelocityIsTheFitsAndRecorded) {
  const fs::path params = Directory() / "friction_velocity_params.json";
  {
    std::ofstream out(params);
    out << R"({"h": 0.44, "Jy": 7e-4, "Jz": 9e-4, "k1": 4e-3, "k2": 3.1e-3, "k3": 4e-3, "k4": 3.1e-3, )"
        << R"("coulomb1": 3e-4, "coulomb2": 2e-4, "friction_velocity": 0.02})";
  }
  const fs::path csv = Directory() / "friction_velocity.csv";
  ASSERT_EQ(Hosmid(fmt::format("simulate --params {} --duration 2 --noise 1e-6 --seed 3 --output {}", params.string(),
                               csv.string()))
                .exit_code,
            0);
  const fs::path with = Directory() / "friction_velocity_with.json", without = Directory() / "friction_velocity.json";
  const CommandRun r = Hosmid(fmt::format("identify --input {} --model friction --friction-velocity 0.02 --output {}",
                                          csv.string(), with.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json a = nlohmann::json::parse(ReadText(with));
  EXPECT_EQ(a["status"], "success") << r.out;
  EXPECT_EQ(a["parameters"]["friction_velocity"].get<double>(), 0.02);
  EXPECT_NEAR(a["parameters"]["coulomb1"].get<double>(), 3e-4, 1.5e-5);
  EXPECT_NEAR(a["parameters"]["coulomb2"].get<double>(), 2e-4, 1e-5);
  ASSERT_EQ(Hosmid(fmt::format("identify --input {} --model friction --output {}", csv.string(), without.string()))
                .exit_code,
            0);
  const nlohmann::json b = nlohmann::json::parse(ReadText(without));
  EXPECT_EQ(b["parameters"]["friction_velocity"].get<double>(), Parameters::kDefaultFrictionVelocity);
  EXPECT_LT(b["parameters"]["coulomb1"].get<double>(), 0.5 * 3e-4);
  ExpectRejected(csv, {"friction-velocity"}, "--friction-velocity -1");
}

}  // namespace
}  // namespace hosmid
