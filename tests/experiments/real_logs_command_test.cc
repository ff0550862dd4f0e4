// Logs as they are recorded, end to end through `hosmid` (docs/model.md, "Time stamps as
// logged"; README, "A real gyroscope"): stamps printed with %.6f and %.9g identify as the
// exact ones do (within 0.1 Cramér–Rao standard deviations), jitter of 5 % of T and 1 %
// missed samples identify, a gap splits a log into two records of one log (their offsets
// shared), and a log in the Quanser 3-DOF layout (16 tab-separated columns, no header,
// degrees, volts, µs) loads with the README's command line. The stand-ins are simulated
// here (CVODE on the stamps' own grid), never copied from a real log.

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numbers>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/excitation.h"
#include "core/parameters.h"
#include "core/recording.h"
#include "tests/support/command_line.h"

namespace hosmid {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::CommandRun;

constexpr const char* kSeven[7] = {"h", "Jy", "Jz", "k1", "k2", "k3", "k4"};

// The Quanser layout's command line (README, "A real gyroscope").
constexpr const char* kQuanserColumns = "t=11:us,theta=4:deg,psi=-2:deg,tau1=10:V*0.030272,tau2=-9:V*0.045408";

class RealLogsCommandTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    dir_ = testing::ScratchDirectory("real_logs_" + name);
  }

  CommandRun Hosmid(const std::string& arguments) const { return testing::RunHosmid(dir_, arguments); }

  // identify on `input` (extra flags after it), expecting success: the result document.
  json Identify(const std::string& input, const std::string& flags = "") const {
    const std::string output = fs::path(input).stem().string() + "_result.json";
    const CommandRun r = Hosmid(fmt::format("identify --input {} --output {} {}", input, output, flags));
    EXPECT_EQ(r.exit_code, 0) << r.err << r.out;
    if (r.exit_code != 0) return json::object();
    return json::parse(testing::ReadText(dir_ / output));
  }

  // `hosmid simulate` of `params` (paper or a file) under a torque file `torques` or the
  // default multisine (rate, duration), noise 1e-5 rad: the record read back.
  Recording Simulate(const std::string& flags) const {
    const CommandRun r = Hosmid(fmt::format("simulate --output truth.csv --noise 1e-5 --seed 5 {}", flags));
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return ReadRecordingCsv(dir_ / "truth.csv");
  }

  // A torque file of the default multisine × `scale` on the stamps `t`, the torque of the
  // rows `held` that of the row before (rows a logger will miss: what it logs is then true).
  void WriteTorques(const std::string& name, const std::vector<double>& t, double scale = 1.0,
                    const std::set<std::size_t>& held = {}) const {
    TorqueProfile u = MultisineExcitation(t);
    for (std::size_t k : held) {
      u.tau1[k] = u.tau1[k - 1];
      u.tau2[k] = u.tau2[k - 1];
    }
    std::ofstream out(dir_ / name);
    out << "t,tau1,tau2\n";
    for (std::size_t k = 0; k < t.size(); ++k) {
      out << fmt::format("{},{},{}\n", t[k], scale * u.tau1[k], scale * u.tau2[k]);
    }
  }

  // The rows of `r` not in `missing`, as a recording CSV with the stamps formatted by `format`.
  void WriteCsv(const std::string& name, const Recording& r, const char* format,
                const std::set<std::size_t>& missing = {}) const {
    std::ofstream out(dir_ / name);
    out << "t,theta,psi,tau1,tau2\n";
    for (std::size_t k = 0; k < r.size(); ++k) {
      if (missing.count(k)) continue;
      out << fmt::format(fmt::runtime(format), r.t[k]) << fmt::format(",{},{},{},{}\n", r.theta[k], r.psi[k],
                                                                       r.tau1[k], r.tau2[k]);
    }
  }

  fs::path dir_;
};

// The largest |a − b| / crlb over the seven, crlb the exact record's.
double WorstInCrlbStd(const json& a, const json& b) {
  double worst = 0.0;
  for (const char* name : kSeven) {
    const double difference = a["parameters"][name].get<double>() - b["parameters"][name].get<double>();
    worst = std::max(worst, std::abs(difference) / b["crlb"][name].get<double>());
  }
  return worst;
}

// %.6f at 3 kHz (steps 0.000333 / 0.000334) and %.9g: the exact grid comes back, and
// with it the estimate of the exact stamps.
TEST_F(RealLogsCommandTest, PrintedStampsEstimateAsTheExactOnes) {
  const Recording r = Simulate("--duration 2 --rate 3000");
  WriteCsv("exact.csv", r, "{}");
  WriteCsv("six.csv", r, "{:.6f}");
  WriteCsv("nine.csv", r, "{:.9g}");
  const json exact = Identify("exact.csv");
  ASSERT_EQ(exact.value("status", ""), "success");
  EXPECT_EQ(exact["diagnostics"]["time_axis"]["stamps"], "uniform");
  for (const char* name : {"six.csv", "nine.csv"}) {
    const json printed = Identify(name);
    ASSERT_EQ(printed.value("status", ""), "success") << name;
    const json& axis = printed["diagnostics"]["time_axis"];
    EXPECT_EQ(axis["stamps"], "rounded") << name;
    EXPECT_TRUE(axis["rounded"].get<bool>());
    const double worst = WorstInCrlbStd(printed, exact);
    EXPECT_LT(worst, 0.1) << name;
    std::cout << fmt::format("{}: largest difference from the exact stamps' estimate {:.3g} CRLB std\n", name, worst);
  }
}

// Stamps jittered by up to ±2.5 % of T (steps within 5 %) and 1 % of the samples missed:
// identified, the jitter reported, every missed sample bridged and counted.
TEST_F(RealLogsCommandTest, JitterAndMissedSamplesIdentify) {
  std::mt19937_64 generator(11);
  std::uniform_real_distribution<double> jitter(-0.025, 0.025);
  const double step = 1.0 / 2000.0;
  std::vector<double> t(6001);
  for (std::size_t k = 0; k < t.size(); ++k) t[k] = step * (static_cast<double>(k) + jitter(generator));
  std::set<std::size_t> missing;
  std::uniform_int_distribution<std::size_t> where(10, t.size() - 10);
  while (missing.size() < t.size() / 100) {
    const std::size_t k = where(generator);
    if (!missing.count(k - 1) && !missing.count(k + 1)) missing.insert(k);
  }
  WriteTorques("torques.csv", t, 1.0, missing);
  const Recording r = Simulate("--excitation torques.csv");
  WriteCsv("jittered.csv", r, "{}", missing);
  const json result = Identify("jittered.csv");
  ASSERT_EQ(result.value("status", ""), "success");
  const json& axis = result["diagnostics"]["time_axis"];
  EXPECT_EQ(axis["stamps"], "jittered");
  EXPECT_EQ(axis["bridged_samples"].get<std::size_t>(), missing.size());
  EXPECT_EQ(axis["bridged_steps"].get<std::size_t>(), missing.size());
  EXPECT_NEAR(axis["jitter_rms_s"].get<double>(), 0.05 * step / std::sqrt(6.0), 0.2 * 0.05 * step / std::sqrt(6.0));
  EXPECT_EQ(result["diagnostics"]["outliers"].get<std::size_t>(), 0u);  // the bridged samples are not glitches
  EXPECT_EQ(result["diagnostics"]["samples"].get<std::size_t>(), t.size());
  const Parameters truth = Parameters::Paper();
  const double values[7] = {truth.h, truth.Jy, truth.Jz, truth.k1, truth.k2, truth.k3, truth.k4};
  for (int i = 0; i < 7; ++i) {
    const double estimate = result["parameters"][kSeven[i]].get<double>();
    const double se = result["standard_errors"][kSeven[i]].get<double>();
    EXPECT_LT(std::abs(estimate - values[i]), 5.0 * se) << kSeven[i];
    std::cout << fmt::format("{}: {:+.2f} standard errors from the truth\n", kSeven[i], (estimate - values[i]) / se);
  }
}

// 50 rows missing in the middle (a step of 51 T): two records of one log, each its own
// initial state, the log's offsets shared.
TEST_F(RealLogsCommandTest, AGapSplitsTheLogIntoTwoRecordsOfOneLog) {
  Parameters p = Parameters::Paper();
  p.theta_offset = 1e-3;
  p.psi_offset = -5e-4;
  std::ofstream(dir_ / "offsets.json") << ParametersToJson(p);
  const Recording r = Simulate("--params offsets.json --duration 4 --rate 2000");
  std::set<std::size_t> missing;
  for (std::size_t k = 4000; k < 4050; ++k) missing.insert(k);
  WriteCsv("gap.csv", r, "{}", missing);
  const json result = Identify("gap.csv", "--model offsets");
  ASSERT_EQ(result.value("status", ""), "success");
  EXPECT_EQ(result["input"], "gap.csv");
  const json& axis = result["diagnostics"]["time_axis"];
  EXPECT_EQ(axis["gaps"], 1);
  EXPECT_EQ(axis["pieces"], 2);
  ASSERT_TRUE(result.contains("records"));
  const json& records = result["records"];
  ASSERT_EQ(records.size(), 2u);
  EXPECT_EQ(records[0]["log"], "gap.csv");
  EXPECT_EQ(records[1]["log"], "gap.csv");
  EXPECT_EQ(records[0]["input"], "gap.csv (rows 1-4000)");
  EXPECT_EQ(records[1]["rows"], json::array({4001, 7951}));
  EXPECT_EQ(records[0]["offsets"], records[1]["offsets"]);
  EXPECT_NEAR(records[0]["offsets"]["theta_offset"].get<double>(), 1e-3,
              3.0 * result["standard_errors"]["theta_offset"].get<double>());
  EXPECT_NEAR(records[1]["offsets"]["psi_offset"].get<double>(), -5e-4,
              3.0 * result["standard_errors"]["psi_offset"].get<double>());
  EXPECT_NE(records[0]["initial_state"], records[1]["initial_state"]);
}

// The Quanser 3-DOF gyroscope's raw layout: 16 tab-separated columns, no header; column 2
// the red (outer) gimbal in degrees (ψ = −red), 4 the blue (inner) one (θ = blue), 7 the
// disk's rpm, 9 and 10 the red and blue commands in volts (τ2 = −0.045408 u_red,
// τ1 = 0.030272 u_blue), 11 the stamp in µs; 50 Hz with 0.5 ms of jitter and missed samples.
TEST_F(RealLogsCommandTest, TheQuanserLayoutLoadsWithTheReadmeCommandLine) {
  Parameters p;  // a Quanser-like gyroscope, without springs
  p.h = 0.116;
  p.Jy = 2.0e-3;
  p.Jz = 4.0e-3;
  p.k1 = 0.0;
  p.k2 = 2.0e-3;
  p.k3 = 0.0;
  p.k4 = 3.0e-3;
  std::ofstream(dir_ / "quanser.json") << ParametersToJson(p);
  std::mt19937_64 generator(2);
  std::normal_distribution<double> jitter(0.0, 0.5e-3 / std::sqrt(2.0));  // steps: 0.5 ms RMS
  std::vector<double> t(1500);  // 30 s at 50 Hz, integer µs stamps
  for (std::size_t k = 0; k < t.size(); ++k) {
    t[k] = std::round(321766160.0 + 20000.0 * static_cast<double>(k) + 1e6 * jitter(generator)) / 1e6;
  }
  const std::set<std::size_t> missing = {400, 777, 1201};
  WriteTorques("torques.csv", t, 4.0, missing);
  const Recording r = Simulate("--params quanser.json --excitation torques.csv");
  {
    std::ofstream out(dir_ / "NR002.txt");
    for (std::size_t k = 0; k < r.size(); ++k) {
      if (missing.count(k)) continue;
      double cells[16] = {};
      cells[2] = -r.psi[k] * 180.0 / std::numbers::pi;
      cells[4] = r.theta[k] * 180.0 / std::numbers::pi;
      cells[7] = k < 50 ? 4.0 * static_cast<double>(k) : 200.0 + (k % 2 == 0 ? 0.3 : -0.3);  // a 1 s spin-up
      cells[9] = -r.tau2[k] / 0.045408;
      cells[10] = r.tau1[k] / 0.030272;
      cells[11] = std::round(r.t[k] * 1e6);
      for (int c = 0; c < 16; ++c) out << fmt::format("{:.6f}{}", cells[c], c < 15 ? '\t' : '\n');
    }
  }
  const CommandRun run = Hosmid(
      fmt::format("identify --input NR002.txt --columns '{}' --fix h=0.116 --output nr002.json", kQuanserColumns));
  ASSERT_EQ(run.exit_code, 0) << run.err << run.out;
  EXPECT_NE(run.out.find("time axis: stamps jittered"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("3 missed samples bridged"), std::string::npos) << run.out;
  const json result = json::parse(testing::ReadText(dir_ / "nr002.json"));
  EXPECT_EQ(result["diagnostics"]["time_axis"]["bridged_samples"], 3);
  EXPECT_EQ(result["model"]["fixed"], json::array({"h"}));
  EXPECT_NEAR(result["parameters"]["Jy"].get<double>(), p.Jy, 0.05 * p.Jy);
  EXPECT_NEAR(result["parameters"]["Jz"].get<double>(), p.Jz, 0.05 * p.Jz);
  // The rotor column and its inertia instead of --fix h.
  const CommandRun rotor = Hosmid(fmt::format(
      "identify --input NR002.txt --columns '{},rotor=7:rpm' --rotor-inertia 5.54e-3 --output rotor.json",
      kQuanserColumns));
  ASSERT_EQ(rotor.exit_code, 0) << rotor.err << rotor.out;
  const json with_rotor = json::parse(testing::ReadText(dir_ / "rotor.json"));
  EXPECT_NEAR(with_rotor["parameters"]["h"].get<double>(), 5.54e-3 * 200.0 * 2.0 * std::numbers::pi / 60.0, 3e-4);
  EXPECT_NEAR(with_rotor["diagnostics"]["rotor"]["speed_rpm"].get<double>(), 200.0, 0.5);
  EXPECT_EQ(with_rotor["diagnostics"]["rotor"]["spin_up_rows"], json::array({48}));  // 190 rpm and up kept
  EXPECT_EQ(with_rotor["diagnostics"]["samples"], r.size() - 48);  // three missed, three bridged
  EXPECT_NE(rotor.out.find("rotor: h = "), std::string::npos) << rotor.out;
  // Every command that reads a record takes the map.
  const CommandRun validate = Hosmid(
      fmt::format("validate --params nr002.json --input NR002.txt --columns '{}' --output v.json", kQuanserColumns));
  EXPECT_EQ(validate.exit_code, 0) << validate.err;
  EXPECT_EQ(json::parse(testing::ReadText(dir_ / "v.json"))["time_axis"]["bridged_samples"], 3);
  const CommandRun differentiate = Hosmid(
      fmt::format("differentiate --input NR002.txt --columns '{}' --output d.csv", kQuanserColumns));
  ASSERT_EQ(differentiate.exit_code, 0) << differentiate.err;
  const std::string rows = testing::ReadText(dir_ / "d.csv");
  EXPECT_EQ(static_cast<std::size_t>(std::count(rows.begin(), rows.end(), '\n')),
            1 + r.size() - missing.size());  // the header and the logged rows: the bridged ones dropped again
  std::ofstream(dir_ / "u.txt") << "0\t0.1\t0.2\n20000\t0.1\t0.3\n40000\t0.2\t0.1\n";
  const CommandRun simulate =
      Hosmid("simulate --output s.csv --excitation u.txt --columns 't=0:us,tau1=1:V*0.03,tau2=2'");
  EXPECT_EQ(simulate.exit_code, 0) << simulate.err;
}

// Bad maps and layouts: one stderr line naming the problem, no output.
TEST_F(RealLogsCommandTest, BadColumnMapsAreOneClearLine) {
  std::ofstream(dir_ / "log.txt") << "0\t1\t2\t3\t4\n1000\t1\t2\t3\t4\n2000\t1\t2\t3\t4\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"", "log.txt: no header row (the first row is numbers): say which column is which with a column map"},
      {"--columns 't=0:us,theta=1:dg'", "--columns: column map entry 'theta=1:dg': unknown unit 'dg'"},
      {"--columns 't=0:us,theta=1,psi=2,tau1=3:V,tau2=4'", "a torque in V needs its torque constant as a scale"},
      {"--columns 't=0:us,theta=1,psi=2,tau1=3,tau2=9'", "log.txt: column map entry 'tau2=9': column 9 does not exist"},
      {"--columns 't=0:us,theta=1,psi=2,tau1=3'", "the column map must name tau2"},
      {"--columns 't=0:us,theta=1,psi=1,tau1=3,tau2=4'", "columns theta and psi both read column 1"},
  };
  for (const auto& [flags, message] : cases) {
    const CommandRun r = Hosmid("identify --input log.txt --output out.json " + flags);
    EXPECT_EQ(r.exit_code, 1) << flags;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_NE(r.err.find(message), std::string::npos) << flags << ": " << r.err;
    EXPECT_FALSE(fs::exists(dir_ / "out.json"));
  }
  std::ofstream(dir_ / "config.json") << R"({"columns": "t=0:us,theta=1:rad,psi=2,tau1=3,tau2=4:Nm*2"})";
  const CommandRun config = Hosmid("identify --input log.txt --output out.json --config config.json");
  EXPECT_NE(config.err.find("too few samples: 3 rows"), std::string::npos) << config.err;  // read, then too short
}

}  // namespace
}  // namespace hosmid
