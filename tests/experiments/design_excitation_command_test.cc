// Tests of `hosmid design-excitation` through the real binary (build/bin/hosmid): the
// torques it writes replay in `hosmid simulate --excitation` within the limits it
// reports, and bad options give one clear stderr line, exit 1 and no file.

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/recording.h"
#include "tests/support/command_line.h"

namespace hosmid {
namespace {

using ::testing::HasSubstr;
using testing::CommandRun;
using testing::RunHosmid;

constexpr double kDegree = std::numbers::pi / 180.0;

TEST(DesignExcitationCommandTest, TorquesReplayInSimulateWithinTheReportedLimits) {
  const std::filesystem::path dir = testing::ScratchDirectory("design_excitation");
  const CommandRun run = RunHosmid(
      dir, "design-excitation --output torques.csv --report report.json --duration 2 --rate 1000 "
           "--max-torque 0.008 --max-angle-deg 0.5 --frequencies 6 --evaluations 30 "
           "--assess-at paper");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_THAT(run.out, HasSubstr("designed 2001 samples"));
  EXPECT_THAT(run.err, HasSubstr("evaluation 30"));
  const nlohmann::json report = nlohmann::json::parse(testing::ReadText(dir / "report.json"));
  EXPECT_EQ(report["options"]["criterion"], "minimax");
  EXPECT_NEAR(report["options"]["max_frequency_hz"].get<double>(), 1.5 * 554.0 / (2 * std::numbers::pi), 1.0);
  for (const char* key : {"design", "scaled_default_multisine"}) {
    EXPECT_EQ(report[key]["relative_crlb_per_rad"].size(), 7u) << key;
    EXPECT_GT(report[key]["worst_relative_crlb_per_rad"].get<double>(), 0.0) << key;
  }
  EXPECT_GT(report["design_time_s"].get<double>(), 0.0);
  EXPECT_FALSE(report["limiting_reason"].get<std::string>().empty());
  // --assess-at at the prior itself gives back the design's own bound.
  ASSERT_TRUE(report.contains("assessed_at"));
  EXPECT_NEAR(report["assessed_at"]["design"]["worst_relative_crlb_per_rad"].get<double>(),
              report["design"]["worst_relative_crlb_per_rad"].get<double>(),
              1e-9 * report["design"]["worst_relative_crlb_per_rad"].get<double>());
  EXPECT_THAT(run.out, HasSubstr("at paper: worst"));

  const CommandRun replay =
      RunHosmid(dir, "simulate --output replay.csv --excitation torques.csv --with-states");
  ASSERT_EQ(replay.exit_code, 0) << replay.err;
  const Recording r = ReadRecordingCsv(dir / "replay.csv");
  ASSERT_EQ(r.size(), 2001u);
  double torque = 0.0, angle = 0.0;
  for (std::size_t k = 0; k < r.size(); ++k) {
    torque = std::max({torque, std::abs(r.tau1[k]), std::abs(r.tau2[k])});
    angle = std::max({angle, std::abs(r.theta[k]), std::abs(r.psi[k])});
  }
  EXPECT_LE(torque, 0.008 * (1 + 1e-9));
  EXPECT_LE(angle, 0.5 * kDegree * (1 + 1e-9));
  const auto peaks = report["design"]["peak_angle_deg"];
  EXPECT_NEAR(std::max(peaks[0].get<double>(), peaks[1].get<double>()), angle / kDegree, 1e-6);
}

TEST(DesignExcitationCommandTest, BadOptionsGiveOneLineAndNoFile) {
  const std::filesystem::path dir = testing::ScratchDirectory("design_excitation_bad");
  const char* cases[][2] = {
      {"--max-torque -0.01", "--max-torque must be a positive number"},
      {"--max-angle-deg 0", "--max-angle-deg must be a positive number"},
      {"--duration 0.8", "must exceed the fade-in plus fade-out"},
      {"--criterion e-optimal", "unknown criterion 'e-optimal'"},
      {"--prior-spread 1.5", "--prior-spread must be a fraction"},
      {"--spacing -1", "--spacing must be 0 (automatic) or a positive time"},
      {"--assess-at missing.json", "--assess-at: "},
  };
  for (const auto& c : cases) {
    const CommandRun run =
        RunHosmid(dir, std::string("design-excitation --output out.csv --report r.json ") + c[0]);
    EXPECT_EQ(run.exit_code, 1) << c[0];
    EXPECT_THAT(run.err, HasSubstr(c[1])) << c[0];
    EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "out.csv")) << c[0];
    EXPECT_FALSE(std::filesystem::exists(dir / "r.json")) << c[0];
  }
}

}  // namespace
}  // namespace hosmid
