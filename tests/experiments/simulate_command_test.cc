// Tests of `hosmid simulate` through the real binary (build/bin/hosmid).
//
// "Done means": on a torque file and a parameter set nobody here has seen —
// another gyroscope, 2 kHz, a record that starts in motion at a non-zero time —
// `hosmid simulate` matches an independent high-accuracy integrator of docs/conventions.md §1 to
// ≤ 1e-9 rad in θ and ψ.

#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <cstdlib>
#include <fstream>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/recording.h"
#include "tests/support/command_line.h"
#include "tests/support/reference_integrator.h"

namespace hosmid {
namespace {

using ::testing::HasSubstr;
using testing::ReferenceGyroscope;
using testing::ReferenceState;

using testing::CommandRun;
using testing::RunHosmid;

// A gyroscope unlike the paper's, with D given, as an identify-style JSON result.
const ReferenceGyroscope kOther{0.2, 3e-4, 5e-4, 2.5e-3, 1.2e-3, 6e-3, 2e-3, 2.2e-4};

void WriteOtherParameters(const std::filesystem::path& path) {
  std::ofstream(path) << fmt::format(
      R"({{"estimator": "hand-written", "parameters": {{"h": {}, "Jy": {}, "Jz": {}, "k1": {},
      "k2": {}, "k3": {}, "k4": {}, "D": {}}}, "diagnostics": {{"note": "not the paper's"}}}})",
      kOther.h, kOther.Jy, kOther.Jz, kOther.k1, kOther.k2, kOther.k3, kOther.k4, kOther.D);
}

// Torques nobody tuned: random sines, random held steps and a chirp, 2 kHz from
// t = 3.7 s, as a torque-only CSV with an extra column.
struct TorqueFile {
  std::vector<double> t, tau1, tau2;
};
TorqueFile WriteTorqueFile(const std::filesystem::path& path) {
  std::mt19937_64 generator(20260613);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  struct Sine {
    double amplitude, frequency, phase;
  };
  std::vector<Sine> sines1, sines2;
  for (int i = 0; i < 5; ++i) {
    sines1.push_back({2e-3 * uniform(generator), 0.2 + 20.0 * uniform(generator),
                      6.28 * uniform(generator)});
    sines2.push_back({2e-3 * uniform(generator), 0.2 + 20.0 * uniform(generator),
                      6.28 * uniform(generator)});
  }
  TorqueFile u;
  double level1 = 0.0, level2 = 0.0;
  std::string text = "t,tau1,tau2,label\n";
  const std::size_t n = 8001;  // 4 s at 2 kHz
  for (std::size_t k = 0; k < n; ++k) {
    const double t = 3.7 + static_cast<double>(k) / 2000.0;
    const double s = t - 3.7;
    if (k % 357 == 0) level1 = 3e-3 * (uniform(generator) - 0.5);
    if (k % 211 == 0) level2 = 3e-3 * (uniform(generator) - 0.5);
    double tau1 = level1 + 1e-3 * std::sin(2.0 * std::numbers::pi * (1.0 + 3.0 * s) * s);
    double tau2 = level2;
    for (const Sine& w : sines1) tau1 += w.amplitude * std::sin(2 * std::numbers::pi * w.frequency * s + w.phase);
    for (const Sine& w : sines2) tau2 += w.amplitude * std::sin(2 * std::numbers::pi * w.frequency * s + w.phase);
    u.t.push_back(t);
    u.tau1.push_back(tau1);
    u.tau2.push_back(tau2);
    text += fmt::format("{},{},{},row{}\n", t, tau1, tau2, k);
  }
  std::ofstream(path) << text;
  return u;
}

double Column(const Recording& r, const std::string& name, std::size_t k) {
  for (const ExtraColumn& c : r.extra) {
    if (c.name == name) return std::stod(c.cells[k]);
  }
  ADD_FAILURE() << "no column " << name;
  return std::numeric_limits<double>::quiet_NaN();
}

TEST(SimulateCommandTest, UnseenGyroscopeAndTorqueFileMatchAnIndependentIntegrator) {
  const std::filesystem::path dir = testing::ScratchDirectory("simulate_unseen");
  WriteOtherParameters(dir / "other.json");
  const TorqueFile u = WriteTorqueFile(dir / "torques.csv");
  const ReferenceState x0 = {0.15, 0.8, -0.1, -1.2};  // in motion: rad, rad/s
  const CommandRun run = RunHosmid(dir, "simulate --output out.csv --params other.json --excitation "
                              "torques.csv --initial-state 0.15,0.8,-0.1,-1.2 --with-states");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_THAT(run.out, HasSubstr("simulated 8001 samples, 4 s at 2000 Hz from t = 3.7 s"));
  const Recording r = ReadRecordingCsv(dir / "out.csv");
  ASSERT_EQ(r.size(), u.t.size());
  EXPECT_EQ(r.t, u.t) << "the time grid comes from the file, every digit";
  EXPECT_EQ(r.tau1, u.tau1);
  EXPECT_EQ(r.tau2, u.tau2);

  double gap = 0.0;
  const std::vector<ReferenceState> ref =
      testing::ReferenceSolution(kOther, u.t, u.tau1, u.tau2, x0, 64, &gap);
  ASSERT_LT(gap, 1e-10) << "the reference itself must be far better than 1e-9 rad";
  double angle_error = 0.0, rate_error = 0.0, max_angle = 0.0;
  for (std::size_t k = 0; k < r.size(); ++k) {
    angle_error = std::max({angle_error, std::abs(r.theta[k] - ref[k][0]),
                            std::abs(r.psi[k] - ref[k][2])});
    rate_error = std::max({rate_error, std::abs(Column(r, "theta_d", k) - ref[k][1]),
                           std::abs(Column(r, "psi_d", k) - ref[k][3])});
    max_angle = std::max({max_angle, std::abs(ref[k][0]), std::abs(ref[k][2])});
  }
  RecordProperty("angle_error_rad", fmt::format("{:.3g}", angle_error));
  RecordProperty("rate_error_rad_s", fmt::format("{:.3g}", rate_error));
  EXPECT_LE(angle_error, 1e-9);
  EXPECT_LE(rate_error, 1e-7);
  EXPECT_GT(max_angle, 0.1) << "the motion must be large enough to test the nonlinear terms";
}

TEST(SimulateCommandTest, NamedExcitationOnAnUnseenGyroscopeAtTwoKilohertz) {
  const std::filesystem::path dir = testing::ScratchDirectory("simulate_named");
  WriteOtherParameters(dir / "other.json");
  const CommandRun run = RunHosmid(dir, "simulate --output ld.csv --params other.json --excitation "
                              "large-deflection --rate 2000 --duration 2.5 --start 1.25 "
                              "--initial-state 0.01,0,0,0.1");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const Recording r = ReadRecordingCsv(dir / "ld.csv");
  ASSERT_EQ(r.size(), 5001u);
  EXPECT_EQ(r.t.front(), 1.25);
  EXPECT_NEAR(r.sample_time_s(), 1.0 / 2000.0, 1e-15);
  const std::vector<ReferenceState> ref =
      testing::ReferenceSolution(kOther, r.t, r.tau1, r.tau2, {0.01, 0.0, 0.0, 0.1}, 64);
  double error = 0.0;
  for (std::size_t k = 0; k < r.size(); ++k) {
    error = std::max({error, std::abs(r.theta[k] - ref[k][0]), std::abs(r.psi[k] - ref[k][2])});
  }
  EXPECT_LE(error, 1e-9);
  // The manoeuvre reaches about +20° pitch and −20° yaw within ~1.5 s.
  const double degree = std::numbers::pi / 180.0;
  EXPECT_NEAR(r.theta[3000], 20.0 * degree, 1.0 * degree);
  EXPECT_NEAR(r.psi[3000], -20.0 * degree, 1.0 * degree);
}

TEST(SimulateCommandTest, WithStatesAddsRatesAndAccelerations) {
  const std::filesystem::path dir = testing::ScratchDirectory("simulate_states");
  const CommandRun run = RunHosmid(dir, "simulate --output s.csv --duration 0.5 --with-states");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const Recording r = ReadRecordingCsv(dir / "s.csv");
  ASSERT_EQ(r.extra.size(), 4u);
  EXPECT_EQ(r.extra[0].name, "theta_d");
  EXPECT_EQ(r.extra[1].name, "psi_d");
  EXPECT_EQ(r.extra[2].name, "theta_dd");
  EXPECT_EQ(r.extra[3].name, "psi_dd");
  const double dt = r.sample_time_s();
  const ReferenceGyroscope paper{0.44, 7e-4, 9e-4, 4e-3, 3.1e-3, 4e-3, 3.1e-3, 7e-4};
  for (std::size_t k = 1; k + 1 < r.size(); k += 97) {
    // Rates: central differences of the angles, O(dt²). Accelerations: docs/conventions.md §1 at the
    // written state under the torque held from t_k.
    EXPECT_NEAR((r.theta[k + 1] - r.theta[k - 1]) / (2 * dt), Column(r, "theta_d", k), 1e-6);
    const ReferenceState x = {r.theta[k], Column(r, "theta_d", k), r.psi[k],
                              Column(r, "psi_d", k)};
    const ReferenceState d = testing::ReferenceDerivative(x, r.tau1[k], r.tau2[k], paper);
    EXPECT_NEAR(Column(r, "theta_dd", k), d[1], 1e-12 * (1.0 + std::abs(d[1])));
    EXPECT_NEAR(Column(r, "psi_dd", k), d[3], 1e-12 * (1.0 + std::abs(d[3])));
  }
  // Without the flag: exactly the five contract columns.
  ASSERT_EQ(RunHosmid(dir, "simulate --output plain.csv --duration 0.1").exit_code, 0);
  EXPECT_THAT(testing::ReadText(dir / "plain.csv"), ::testing::StartsWith("t,theta,psi,tau1,tau2\n"));
}

TEST(SimulateCommandTest, NoiseIsReproducibleBySeed) {
  const std::filesystem::path dir = testing::ScratchDirectory("simulate_noise");
  ASSERT_EQ(RunHosmid(dir, "simulate --output a.csv --duration 0.2 --noise 1e-6 --seed 7").exit_code, 0);
  ASSERT_EQ(RunHosmid(dir, "simulate --output b.csv --duration 0.2 --noise 1e-6 --seed 7").exit_code, 0);
  ASSERT_EQ(RunHosmid(dir, "simulate --output c.csv --duration 0.2 --noise 1e-6 --seed 8").exit_code, 0);
  EXPECT_EQ(testing::ReadText(dir / "a.csv"), testing::ReadText(dir / "b.csv"));
  EXPECT_NE(testing::ReadText(dir / "a.csv"), testing::ReadText(dir / "c.csv"));
}

struct BadCase {
  std::string arguments;
  std::string message;
};

void PrintTo(const BadCase& c, std::ostream* os) { *os << "hosmid " << c.arguments; }

class SimulateBadOptionTest : public ::testing::TestWithParam<BadCase> {};

// Every bad option: one clear stderr line, a non-zero exit, no output file.
TEST_P(SimulateBadOptionTest, EndsWithOneClearLineAndNoOutput) {
  // One folder per case: ctest runs the cases in parallel.
  std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
  std::replace(name.begin(), name.end(), '/', '_');
  const std::filesystem::path dir = testing::ScratchDirectory("simulate_bad_" + name);
  std::ofstream(dir / "bad_torques.csv") << "t,tau1,tau2\n0,0,0\n0.001,0,nan\n0.002,0,0\n";
  std::ofstream(dir / "one_row.csv") << "t,tau1,tau2\n0,0,0\n";
  std::ofstream(dir / "gap_torques.csv") << "t,tau1,tau2\n0,0,0\n1,0,0\n2,0,0\n4,0,0\n";
  std::ofstream(dir / "backwards_torques.csv") << "t,tau1,tau2\n0,0,0\n1,0,0\n2,0,0\n1.5,0,0\n";
  std::ofstream(dir / "bad.json") << R"({"h": 0.44, "Jy": -7e-4, "Jz": 9e-4, "k1": 0, "k2": 0,
                                          "k3": 0, "k4": 0})";
  const BadCase& c = GetParam();
  const CommandRun run = RunHosmid(dir, c.arguments);
  EXPECT_NE(run.exit_code, 0);
  EXPECT_THAT(run.err, HasSubstr(c.message));
  EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
  EXPECT_THAT(run.err, ::testing::StartsWith("hosmid: "));
  EXPECT_FALSE(std::filesystem::exists(dir / "out.csv"));
  EXPECT_FALSE(std::filesystem::exists(dir / "out.csv.tmp"));
}

INSTANTIATE_TEST_SUITE_P(
    Cases, SimulateBadOptionTest,
    ::testing::Values(
        BadCase{"simulate", "--output is required"},
        BadCase{"simulate --output out.csv --rate -3", "--rate must be a positive number (Hz), got '-3'"},
        BadCase{"simulate --output out.csv --rate 0", "--rate must be a positive number (Hz), got '0'"},
        BadCase{"simulate --output out.csv --rate fast", "--rate must be a positive number (Hz), got 'fast'"},
        BadCase{"simulate --output out.csv --duration -1", "--duration must be a positive number (s)"},
        BadCase{"simulate --output out.csv --duration 1e-6", "duration shorter than one sample"},
        BadCase{"simulate --output out.csv --start inf", "--start must be a finite number"},
        BadCase{"simulate --output out.csv --noise -1e-6", "--noise must be a non-negative number (rad)"},
        BadCase{"simulate --output out.csv --noise nan", "--noise must be a non-negative number"},
        BadCase{"simulate --output out.csv --quantization -1", "--quantization must be a non-negative"},
        BadCase{"simulate --output out.csv --seed -4", "--seed must be a non-negative integer"},
        BadCase{"simulate --output out.csv --initial-state 1,2,3", "--initial-state takes four comma-separated numbers"},
        BadCase{"simulate --output out.csv --excitation chirp",
                "unknown excitation 'chirp' (known: multisine, pulses, large-deflection, or a torque CSV file)"},
        BadCase{"simulate --output out.csv --excitation missing.csv", "cannot open recording 'missing.csv'"},
        BadCase{"simulate --output out.csv --excitation bad_torques.csv", "row 2: column 'tau2' is not finite"},
        BadCase{"simulate --output out.csv --excitation backwards_torques.csv",
                "row 4: time is not strictly increasing: it runs backwards"},
        BadCase{"simulate --output out.csv --excitation gap_torques.csv --columns 't=0:ms,tau1=1,tau2=2:V'",
                "--columns: column map entry 'tau2=2:V': a torque in V needs its torque constant as a scale"},
        BadCase{"simulate --output out.csv --columns 't=0,tau1=1,tau2=2'", "--columns applies to a torque CSV file"},
        BadCase{"simulate --output out.csv --excitation one_row.csv", "too few samples: 1"},
        BadCase{"simulate --output out.csv --excitation gap_torques.csv --rate 10", "do not apply with --excitation FILE.csv"},
        BadCase{"simulate --output out.csv --params missing.json", "--params: cannot open parameters file 'missing.json'"},
        BadCase{"simulate --output out.csv --params bad.json", "Jy must be positive"},
        BadCase{"simulate --output no/such/folder/out.csv", "the folder 'no/such/folder' does not exist"},
        BadCase{"simulate --output out.csv --bogus 1", "--bogus"}),
    [](const ::testing::TestParamInfo<BadCase>& param) { return "case" + std::to_string(param.index); });

}  // namespace
}  // namespace hosmid
