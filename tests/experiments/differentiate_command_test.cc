// Tests of `hosmid differentiate`, `hosmid list` and `hosmid tune-differentiator` through
// the real binary (build/bin/hosmid).

#include <cmath>
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/differentiator_options.h"
#include "core/recording.h"
#include "tests/support/command_line.h"

namespace hosmid {
namespace {

using ::testing::HasSubstr;

using testing::CommandRun;
using testing::RunHosmid;

// θ = sin(3t), ψ = 1e-2 t² on 2 s at 1 kHz (torques zero: differentiate does not need them).
void WriteRecording(const std::filesystem::path& path) {
  Recording r;
  for (int k = 0; k <= 2000; ++k) {
    const double t = 0.5 + k * 1e-3;
    r.t.push_back(t);
    r.theta.push_back(std::sin(3 * t));
    r.psi.push_back(1e-2 * t * t);
    r.tau1.push_back(0.0);
    r.tau2.push_back(0.0);
  }
  WriteRecordingCsv(path, r);
}

TEST(DifferentiateCommandTest, WritesTheSevenColumnsWithAccurateEstimates) {
  const std::filesystem::path dir = testing::ScratchDirectory("differentiate_columns");
  WriteRecording(dir / "in.csv");
  for (const std::string flags :
       {"", "--order 3 --mode forward-backward", "--mode offline", "--order auto", "--differentiator filtering --order 3",
        "--differentiator savitzky-golay", "--differentiator central-difference", "--differentiator rts-smoother",
        "--differentiator kalman", "--order best",
        "--discretization euler --lipschitz 300 --order 4"}) {
    const CommandRun run = RunHosmid(dir, "differentiate --input in.csv --output out.csv " + flags);
    ASSERT_EQ(run.exit_code, 0) << flags << ": " << run.err;
    EXPECT_THAT(run.out, HasSubstr("valid window")) << flags;
    const std::string text = testing::ReadText(dir / "out.csv");
    ASSERT_THAT(text, ::testing::StartsWith("t,theta,theta_d,theta_dd,psi,psi_d,psi_dd\n"));
    // Row 1500 (t = 2.0 s): θ̇ = 3 cos 6, ψ̈ = 0.02.
    std::size_t line_start = 0;
    for (int line = 0; line < 1501; ++line) line_start = text.find('\n', line_start) + 1;
    double v[7];
    ASSERT_EQ(std::sscanf(text.c_str() + line_start, "%lf,%lf,%lf,%lf,%lf,%lf,%lf", &v[0], &v[1],
                          &v[2], &v[3], &v[4], &v[5], &v[6]),
              7);
    EXPECT_NEAR(v[0], 2.0, 1e-12);
    EXPECT_NEAR(v[2], 3 * std::cos(6.0), 2e-3) << flags;
    EXPECT_NEAR(v[6], 0.02, 2e-3) << flags;
  }
}

// The default differentiator is auto and says per channel what it chose, on stdout and in
// OUTPUT.json; --order auto is the levant differentiator at the automatic order (said
// too); an explicit --order wins; --mode offline says what it chose.
TEST(DifferentiateCommandTest, SaysTheOrderItChoseInTheMetadata) {
  const std::filesystem::path dir = testing::ScratchDirectory("differentiate_metadata");
  WriteRecording(dir / "in.csv");
  const CommandRun by_default = RunHosmid(dir, "differentiate --input in.csv --output def.csv");
  ASSERT_EQ(by_default.exit_code, 0) << by_default.err;
  EXPECT_THAT(by_default.out, HasSubstr("with auto"));
  EXPECT_THAT(by_default.out, HasSubstr("(theta: "));  // what it chose, per channel
  const std::string meta_default = testing::ReadText(dir / "def.csv.json");
  EXPECT_THAT(meta_default, HasSubstr("\"name\": \"auto\""));
  EXPECT_THAT(meta_default, HasSubstr("\"theta_setting\""));
  EXPECT_THAT(meta_default, HasSubstr("\"psi_setting\""));
  const CommandRun automatic =
      RunHosmid(dir, "differentiate --input in.csv --output out.csv --order auto");
  ASSERT_EQ(automatic.exit_code, 0) << automatic.err;
  EXPECT_THAT(automatic.out, HasSubstr("chosen from the record"));
  const std::string meta = testing::ReadText(dir / "out.csv.json");
  EXPECT_THAT(meta, HasSubstr("\"order_chosen_automatically\": true"));
  EXPECT_THAT(meta, HasSubstr("\"order_predictions\""));
  EXPECT_THAT(meta, HasSubstr("chosen automatically"));
  const CommandRun explicit_order =
      RunHosmid(dir, "differentiate --input in.csv --output out3.csv --order 3");
  ASSERT_EQ(explicit_order.exit_code, 0) << explicit_order.err;
  EXPECT_THAT(explicit_order.out, ::testing::Not(HasSubstr("chosen from the record")));
  const std::string meta3 = testing::ReadText(dir / "out3.csv.json");
  EXPECT_THAT(meta3, HasSubstr("\"order\": 3"));
  EXPECT_THAT(meta3, HasSubstr("\"order_chosen_automatically\": false"));
  EXPECT_THAT(meta3, HasSubstr("levant order 3"));
  const CommandRun offline =
      RunHosmid(dir, "differentiate --input in.csv --output off.csv --mode offline");
  ASSERT_EQ(offline.exit_code, 0) << offline.err;
  EXPECT_THAT(offline.out, HasSubstr("held-out prediction residual"));
  EXPECT_THAT(testing::ReadText(dir / "off.csv.json"), HasSubstr("\"mode\": \"offline\""));
  EXPECT_THAT(testing::ReadText(dir / "off.csv"),
              ::testing::StartsWith("t,theta,theta_d,theta_dd,psi,psi_d,psi_dd\n"));
  const CommandRun best =
      RunHosmid(dir, "differentiate --input in.csv --output best.csv --order best");
  ASSERT_EQ(best.exit_code, 0) << best.err;
  EXPECT_THAT(best.out, HasSubstr("order best: closest to the record's RTS-smoothed"));
  const std::string meta_best = testing::ReadText(dir / "best.csv.json");
  EXPECT_THAT(meta_best, HasSubstr("\"best_chosen\""));
  EXPECT_THAT(meta_best, HasSubstr("\"best_reference_scores\""));
  EXPECT_THAT(meta_best, HasSubstr("\"order_chosen_automatically\": true"));
  const CommandRun best_offline = RunHosmid(
      dir, "differentiate --input in.csv --output bo.csv --order best --mode offline");
  EXPECT_NE(best_offline.exit_code, 0);
  EXPECT_THAT(best_offline.err, HasSubstr("order best"));
  EXPECT_FALSE(std::filesystem::exists(dir / "bo.csv"));
  // A HOSM setting without --differentiator asks for levant; auto itself rejects an order.
  const CommandRun hosm = RunHosmid(dir, "differentiate --input in.csv --output e.csv "
                                         "--discretization euler --lipschitz 300");
  ASSERT_EQ(hosm.exit_code, 0) << hosm.err;
  EXPECT_THAT(testing::ReadText(dir / "e.csv.json"), HasSubstr("\"name\": \"levant\""));
  const CommandRun auto_order = RunHosmid(
      dir, "differentiate --input in.csv --output ao.csv --differentiator auto --order 3");
  EXPECT_NE(auto_order.exit_code, 0);
  EXPECT_THAT(auto_order.err, HasSubstr("auto chooses its own order"));
}

TEST(DifferentiateCommandTest, BadInputFailsWithOneLineAndNoOutput) {
  const std::filesystem::path dir = testing::ScratchDirectory("differentiate_bad");
  WriteRecording(dir / "in.csv");
  const CommandRun missing = RunHosmid(dir, "differentiate --input nowhere.csv --output out.csv");
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_THAT(missing.err, HasSubstr("nowhere.csv"));
  const CommandRun unknown = RunHosmid(dir, "differentiate --input in.csv --output out.csv --differentiator magic");
  EXPECT_NE(unknown.exit_code, 0);
  const CommandRun too_high =
      RunHosmid(dir, "differentiate --input in.csv --output out.csv --differentiator filtering --order 6");
  EXPECT_NE(too_high.exit_code, 0);
  EXPECT_THAT(too_high.err, HasSubstr("exceeds"));
  EXPECT_EQ(std::count(too_high.err.begin(), too_high.err.end(), '\n'), 1);
  const CommandRun bad_profile =
      RunHosmid(dir, "differentiate --input in.csv --output out.csv --lipschitz-profile sometimes");
  EXPECT_NE(bad_profile.exit_code, 0);
  const CommandRun profile_with_constant = RunHosmid(
      dir, "differentiate --input in.csv --output out.csv --lipschitz-profile on --lipschitz 300");
  EXPECT_NE(profile_with_constant.exit_code, 0);
  EXPECT_THAT(profile_with_constant.err, HasSubstr("automatic L"));
  EXPECT_FALSE(std::filesystem::exists(dir / "out.csv"));
}

// The differentiator flags are Fields()' (core/differentiator_options.h): every field has
// its flag, with its help, in differentiate and identify alike.
TEST(DifferentiateCommandTest, EveryDifferentiatorFieldHasAFlag) {
  const std::filesystem::path dir = testing::ScratchDirectory("differentiate_flags");
  DifferentiatorOptions o;
  const std::vector<FieldInfo> fields = FieldInfos([&o](OptionsVisitor& v) { Fields(v, o); });
  ASSERT_EQ(fields.size(), 15u);
  for (const char* command : {"differentiate", "identify"}) {
    const CommandRun help = RunHosmid(dir, std::string(command) + " --help");
    ASSERT_EQ(help.exit_code, 0) << help.err;
    for (const FieldInfo& f : fields) {
      EXPECT_THAT(help.out, HasSubstr("  " + FlagOf(f) + " ")) << command << " " << f.key;
      EXPECT_THAT(help.out, HasSubstr(std::string(f.help).substr(0, 40))) << command << " " << f.key;
    }
  }
  // Each command's own defaults.
  EXPECT_THAT(RunHosmid(dir, "differentiate --help").out, HasSubstr("kalman,auto}=auto\n"));
  EXPECT_THAT(RunHosmid(dir, "identify --help").out, HasSubstr("kalman,auto}=levant\n"));
}

// --config: a JSON object of the same fields under the flags; its keys count as given (an
// order asks for levant), unknown keys are rejected in one line.
TEST(DifferentiateCommandTest, ConfigJsonIsReadUnderTheFlags) {
  const std::filesystem::path dir = testing::ScratchDirectory("differentiate_config");
  WriteRecording(dir / "in.csv");
  auto write = [&](const char* name, const char* text) {
    std::FILE* f = std::fopen((dir / name).c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs(text, f);
    std::fclose(f);
  };
  write("order3.json", R"({"order": 3, "lipschitz": null, "skip": 0.5})");
  const CommandRun order3 =
      RunHosmid(dir, "differentiate --input in.csv --output c3.csv --config order3.json");
  ASSERT_EQ(order3.exit_code, 0) << order3.err;
  EXPECT_THAT(order3.out, HasSubstr("with levant order 3"));
  EXPECT_THAT(order3.out, HasSubstr("t in [1, "));  // skip 0.5 s from t = 0.5
  const CommandRun flag_wins = RunHosmid(
      dir, "differentiate --input in.csv --output c4.csv --config order3.json --order 4");
  ASSERT_EQ(flag_wins.exit_code, 0) << flag_wins.err;
  EXPECT_THAT(flag_wins.out, HasSubstr("with levant order 4"));
  write("unknown.json", R"({"ordre": 3})");
  const CommandRun unknown =
      RunHosmid(dir, "differentiate --input in.csv --output cu.csv --config unknown.json");
  EXPECT_NE(unknown.exit_code, 0);
  EXPECT_THAT(unknown.err, HasSubstr("unknown.json: differentiator options: unknown key 'ordre'"));
  EXPECT_EQ(std::count(unknown.err.begin(), unknown.err.end(), '\n'), 1);
  EXPECT_FALSE(std::filesystem::exists(dir / "cu.csv"));
}

TEST(ListCommandTest, NamesEveryDifferentiator) {
  const std::filesystem::path dir = testing::ScratchDirectory("list");
  const CommandRun run = RunHosmid(dir, "list");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  for (const char* name : {"levant", "filtering", "savitzky-golay", "central-difference", "rts-smoother",
                           "kalman"}) {
    EXPECT_THAT(run.out, HasSubstr(name));
  }
}

TEST(TuneDifferentiatorCommandTest, ReportsTunedGainsNextToPublished) {
  const std::filesystem::path dir = testing::ScratchDirectory("tune");
  const CommandRun run =
      RunHosmid(dir, "tune-differentiator --order 2 --signals 2 --duration 30 --skip 10 "
               "--max-evaluations 30 --output tuned.json");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_THAT(run.out, HasSubstr("published levant-yu2018"));
  EXPECT_THAT(run.out, HasSubstr("tuned"));
  EXPECT_THAT(testing::ReadText(dir / "tuned.json"), HasSubstr("\"non_recursive\""));
}

}  // namespace
}  // namespace hosmid
