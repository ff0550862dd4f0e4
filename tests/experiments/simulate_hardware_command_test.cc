// Tests of `hosmid simulate --hardware` through the real binary (build/bin/hosmid): the
// record of the library's generator written as a recording CSV and in the raw Quanser
// layout, the options file, and the flags it refuses.

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "solvers/hardware_record.h"
#include "solvers/quanser_log.h"
#include "tests/support/command_line.h"

namespace hosmid {
namespace {

using ::testing::HasSubstr;
using testing::CommandRun;
using testing::RunHosmid;

// The rows of a CSV after its header, or of a tab-separated file, as numbers.
std::vector<std::vector<double>> Rows(const std::string& text, char separator, bool header) {
  std::vector<std::vector<double>> rows;
  std::istringstream lines(text);
  std::string line;
  if (header) std::getline(lines, line);
  while (std::getline(lines, line)) {
    std::vector<double> row;
    std::istringstream cells(line);
    std::string cell;
    while (std::getline(cells, cell, separator)) row.push_back(std::stod(cell));
    rows.push_back(row);
  }
  return rows;
}

// The options file given to the program, and the same options in the library: the CSV
// holds the library's record to the last digit, the raw layout its formatting.
TEST(SimulateHardwareCommandTest, OptionsFileGivesTheLibrarysRecordInBothFormats) {
  const std::filesystem::path dir = testing::ScratchDirectory("simulate_hardware");
  std::ofstream(dir / "rig.json") << R"({
      "sampling": {"rate_hz": 20, "duration_s": 12, "start_s": 74.913879},
      "actuator": {"input_delay": -0.03, "tau1_gain": 1.6},
      "rotor": {"spin_up_s": 2},
      "seed": 5})";
  HardwareRecordOptions options;
  options.sampling.rate_hz = 20.0;
  options.sampling.duration_s = 12.0;
  options.sampling.start_s = 74.913879;
  options.actuator.input_delay = -0.03;
  options.actuator.tau1_gain = 1.6;
  options.rotor.spin_up_s = 2.0;
  options.seed = 5;
  const HardwareRecord expected = Generate(options);

  const CommandRun csv = RunHosmid(dir, "simulate --hardware rig.json --output rig.csv");
  ASSERT_EQ(csv.exit_code, 0) << csv.err;
  EXPECT_THAT(csv.out, HasSubstr(fmt::format("generated {} rows ({} missed) over",
                                             expected.recording.size(), expected.missed_samples)));
  EXPECT_THAT(csv.out, HasSubstr("at 20 Hz from t = 74.9139 s, step tracking, seed 5"));
  EXPECT_THAT(csv.out, HasSubstr("delay -0.03 s (-0.6 samples), gains 1.6 / 1"));
  const std::string text = testing::ReadText(dir / "rig.csv");
  EXPECT_THAT(text, ::testing::StartsWith("t,theta,psi,tau1,tau2\n"));
  const std::vector<std::vector<double>> rows = Rows(text, ',', true);
  ASSERT_EQ(rows.size(), expected.recording.size());
  const Recording& r = expected.recording;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    ASSERT_EQ(rows[k], (std::vector<double>{r.t[k], r.theta[k], r.psi[k], r.tau1[k], r.tau2[k]}))
        << "row " << k;
  }

  const CommandRun raw = RunHosmid(dir, "simulate --hardware rig.json --output rig.txt --format quanser");
  ASSERT_EQ(raw.exit_code, 0) << raw.err;
  EXPECT_THAT(raw.out, HasSubstr("wrote rig.txt (Quanser layout)"));
  const std::string log = testing::ReadText(dir / "rig.txt");
  EXPECT_EQ(log, FormatQuanserLog(expected, options.quanser_log));
  const std::vector<std::vector<double>> cells = Rows(log, '\t', false);
  ASSERT_EQ(cells.size(), r.size());
  EXPECT_EQ(cells.front().size(), 16u);
  EXPECT_EQ(cells.front()[11], 74913879.0);  // µs, the first row not jittered
  EXPECT_NEAR(cells.back()[7], 0.116 / 5.54e-3 * 60.0 / (2.0 * std::numbers::pi), 1e-6);  // rpm
}

TEST(SimulateHardwareCommandTest, QuanserDefaultsParamsAndSeedOverrides) {
  const std::filesystem::path dir = testing::ScratchDirectory("simulate_hardware_defaults");
  const CommandRun run = RunHosmid(dir, "simulate --hardware quanser --output a.csv");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_THAT(run.out, HasSubstr("at 50 Hz from t = 0 s, step tracking, seed 1"));
  const std::size_t rows = Rows(testing::ReadText(dir / "a.csv"), ',', true).size();
  EXPECT_EQ(rows + Generate(HardwareRecordOptions{}).missed_samples, 3001u);

  std::ofstream(dir / "spinning.json") << R"({"h": 0.1, "Jy": 0.0036, "Jz": 0.0234, "k1": 0,
                                            "k2": 2e-3, "k3": 0, "k4": 2e-3})";
  HardwareRecordOptions options;
  options.parameters = ReadParametersJson(dir / "spinning.json");
  options.seed = 8;
  const CommandRun other =
      RunHosmid(dir, "simulate --hardware quanser --output b.csv --params spinning.json --seed 8");
  ASSERT_EQ(other.exit_code, 0) << other.err;
  const std::vector<std::vector<double>> b = Rows(testing::ReadText(dir / "b.csv"), ',', true);
  const HardwareRecord expected = Generate(options);
  ASSERT_EQ(b.size(), expected.recording.size());
  EXPECT_EQ(b.back()[1], expected.recording.theta.back());
  EXPECT_EQ(b.back()[0], expected.recording.t.back());
}

struct BadCase {
  std::string arguments;
  std::string message;
};

void PrintTo(const BadCase& c, std::ostream* os) { *os << "hosmid " << c.arguments; }

class SimulateHardwareBadOptionTest : public ::testing::TestWithParam<BadCase> {};

// One clear stderr line, a non-zero exit, no output file.
TEST_P(SimulateHardwareBadOptionTest, EndsWithOneClearLineAndNoOutput) {
  std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
  std::replace(name.begin(), name.end(), '/', '_');
  const std::filesystem::path dir = testing::ScratchDirectory("simulate_hardware_bad_" + name);
  std::ofstream(dir / "unknown.json") << R"({"sampling": {"rate": 20}})";
  std::ofstream(dir / "invalid.json") << R"({"actuator": {"input_delay": 1.0}})";
  std::ofstream(dir / "lag.json") << R"({"h": 0.116, "Jy": 0.0037, "Jz": 0.0229, "k1": 0,
                                       "k2": 1e-3, "k3": 0, "k4": 3e-3, "actuator_lag": 0.01})";
  const BadCase& c = GetParam();
  const CommandRun run = RunHosmid(dir, c.arguments);
  EXPECT_NE(run.exit_code, 0);
  EXPECT_THAT(run.err, HasSubstr(c.message));
  EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "out.csv"));
}

INSTANTIATE_TEST_SUITE_P(
    Cases, SimulateHardwareBadOptionTest,
    ::testing::Values(
        BadCase{"simulate --hardware unknown.json --output out.csv",
                "--hardware: unknown.json: hardware record options 'sampling': unknown key "
                "'sampling.rate' (known keys: rate_hz, duration_s"},
        BadCase{"simulate --hardware invalid.json --output out.csv",
                "actuator.input_delay must be within ±10 sample periods"},
        BadCase{"simulate --hardware missing.json --output out.csv",
                "--hardware: cannot open hardware options file 'missing.json'"},
        BadCase{"simulate --hardware quanser --output out.csv --params lag.json",
                "--hardware: parameters: actuator_lag is not simulated through the model"},
        BadCase{"simulate --hardware quanser --output out.csv --rate 20",
                "--rate does not apply with --hardware (set sampling.rate_hz in the hardware "
                "options file)"},
        BadCase{"simulate --hardware quanser --output out.csv --noise 1e-6",
                "--noise does not apply with --hardware (set sensor.noise_sigma"},
        BadCase{"simulate --hardware quanser --output out.csv --excitation pulses",
                "--excitation does not apply with --hardware"},
        BadCase{"simulate --hardware quanser --output out.csv --glitches 2",
                "a hardware record has no glitches"},
        BadCase{"simulate --hardware quanser --output out.csv --format xml",
                "--format must be csv or quanser, got 'xml'"},
        BadCase{"simulate --output out.csv --format quanser", "--format quanser needs --hardware"},
        BadCase{"simulate --hardware quanser --output out.csv --seed 4294967296",
                "--seed must be at most 2147483647 with --hardware"}),
    [](const ::testing::TestParamInfo<BadCase>& param) { return "case" + std::to_string(param.index); });

}  // namespace
}  // namespace hosmid
