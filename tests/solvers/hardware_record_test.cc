// Tests of the hardware-like records (solvers/hardware_record.h, solvers/quanser_log.h):
// the actuator (delay, limits, gain) against an independent integration of the model
// over a grid built here from the log, the sensor, the logger's statistics, the closed
// loop, the raw layout read back, determinism and the options' checks.

#include "solvers/hardware_record.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/excitation.h"
#include "core/recording.h"
#include "core/time_axis.h"
#include "solvers/quanser_log.h"
#include "solvers/simulator.h"
#include "tests/support/command_line.h"
#include "tests/support/reference_integrator.h"

namespace hosmid {
namespace {

using ::testing::HasSubstr;
using testing::ReferenceGyroscope;
using testing::ReferenceSolution;
using testing::ReferenceState;

constexpr double kDegree = std::numbers::pi / 180.0;

ReferenceGyroscope Reference(const Parameters& p) {
  return {p.h, p.Jy, p.Jz, p.k1, p.k2, p.k3, p.k4, p.inertia_difference()};
}

double Clip(double v, double limit) { return limit > 0.0 ? std::clamp(v, -limit, limit) : v; }

// A short record with every hardware effect on: 8 s at 50 Hz, jitter, misses.
HardwareRecordOptions ShortOptions(HardwareExcitation excitation, double delay_periods) {
  HardwareRecordOptions o;
  o.sampling.duration_s = 8.0;
  o.sampling.jitter_fraction = 0.03;
  o.sampling.missed_sample_probability = 0.02;
  o.actuator.input_delay = delay_periods / o.sampling.rate_hz;
  o.excitation = excitation;
  o.step_tracking.step_interval_s = 2.0;
  if (excitation == HardwareExcitation::kMultisine) {
    // The multisine peaks at 0.05 N·m: amplifier limits below that, so that it clips.
    o.actuator.tau1_limit = 0.03;
    o.actuator.tau2_limit = 0.03;
  }
  o.initial_state << 0.01, 0.0, -0.02, 0.05;
  o.seed = 11;
  return o;
}

// The truth rebuilt from the log alone, as the documentation states it: the command of
// row k, clipped to its limit and multiplied by its gain, acts from t_k + d until the
// next command acts (zero torque before the first when d > 0); integrated by the
// independent RK4–Richardson reference over the sample instants and the switch instants.
std::vector<ReferenceState> TruthFromTheLog(const HardwareRecordOptions& o, const HardwareRecord& r,
                                            double delay_s) {
  const std::vector<double>& t = r.sample_times_s;
  const HardwareRecordOptions::Actuator& a = o.actuator;
  struct Switch {
    double t, tau1, tau2;
  };
  std::vector<Switch> switches;
  if (delay_s > 0.0) switches.push_back({t.front(), 0.0, 0.0});
  for (std::size_t k = 0; k < t.size(); ++k) {
    switches.push_back({t[k] + delay_s, a.tau1_gain * Clip(r.recording.tau1[k], a.tau1_limit),
                        a.tau2_gain * Clip(r.recording.tau2[k], a.tau2_limit)});
  }
  std::vector<double> grid = t;
  for (const Switch& s : switches) {
    if (s.t > t.front() && s.t < t.back()) grid.push_back(s.t);
  }
  std::sort(grid.begin(), grid.end());
  grid.erase(std::unique(grid.begin(), grid.end()), grid.end());
  std::vector<double> tau1(grid.size()), tau2(grid.size());
  std::size_t next = 0;
  Switch on{0.0, 0.0, 0.0};
  for (std::size_t i = 0; i < grid.size(); ++i) {
    while (next < switches.size() && switches[next].t <= grid[i]) on = switches[next++];
    tau1[i] = on.tau1;
    tau2[i] = on.tau2;
  }
  const Eigen::Vector4d& x0 = o.initial_state;
  const std::vector<ReferenceState> fine = ReferenceSolution(
      Reference(o.parameters), grid, tau1, tau2, {x0[0], x0[1], x0[2], x0[3]}, 24);
  std::vector<ReferenceState> at_rows;
  for (double tk : t) {
    at_rows.push_back(fine[std::lower_bound(grid.begin(), grid.end(), tk) - grid.begin()]);
  }
  return at_rows;
}

double MaxAngleError(const HardwareRecord& r, const std::vector<ReferenceState>& reference) {
  double error = 0.0;
  for (std::size_t k = 0; k < reference.size(); ++k) {
    error = std::max({error, std::abs(r.states[k][0] - reference[k][0]),
                      std::abs(r.states[k][2] - reference[k][2])});
  }
  return error;
}

// The applied torque switches exactly at t_k + d, open and closed loop, for a delay that
// leads its row, one that lags it, none, and one beyond a sample period.
class HardwareActuatorTest
    : public ::testing::TestWithParam<std::tuple<HardwareExcitation, double>> {};

TEST_P(HardwareActuatorTest, TruthMatchesTheLoggedCommandsDelayedClippedAndScaled) {
  const auto [excitation, delay_periods] = GetParam();
  const HardwareRecordOptions o = ShortOptions(excitation, delay_periods);
  const HardwareRecord r = Generate(o);
  ASSERT_GT(r.missed_samples, 0u);
  const double d = o.actuator.input_delay;
  EXPECT_LT(MaxAngleError(r, TruthFromTheLog(o, r, d)), 1e-9);
  // The same log read with the switch a tenth of a sample off is far from the truth: the
  // comparison sees the timing.
  EXPECT_GT(MaxAngleError(r, TruthFromTheLog(o, r, d + 0.1 / o.sampling.rate_hz)), 1e-6);
  // The applied profile lists those switches.
  ASSERT_EQ(r.applied.size(), r.recording.size() + (d > 0.0 ? 1 : 0));
  const std::size_t first = d > 0.0 ? 1 : 0;
  for (std::size_t k = 0; k < r.recording.size(); ++k) {
    EXPECT_EQ(r.applied.t[first + k], r.sample_times_s[k] + d);
    EXPECT_EQ(r.applied.tau1[first + k],
              o.actuator.tau1_gain * Clip(r.recording.tau1[k], o.actuator.tau1_limit));
  }
}

// The other way round: the model's actuator extensions (docs/conventions.md §1a) given the
// generator's actuator values reproduce its truth from the record as logged, stamps
// exact. From rest: before the first command acts (d > 0) the generator applies no torque,
// the model the first command — zero at rest in both excitations.
TEST_P(HardwareActuatorTest, ModelActuatorExtensionsReproduceTheTruth) {
  const auto [excitation, delay_periods] = GetParam();
  HardwareRecordOptions o = ShortOptions(excitation, delay_periods);
  o.sampling.stamp_resolution_s = 0.0;
  o.initial_state.setZero();
  const HardwareRecord r = Generate(o);
  Parameters p = o.parameters;
  p.input_delay = o.actuator.input_delay;
  p.tau1_gain = o.actuator.tau1_gain;
  p.tau2_gain = o.actuator.tau2_gain;
  p.tau1_limit = o.actuator.tau1_limit;
  p.tau2_limit = o.actuator.tau2_limit;
  ASSERT_EQ(r.recording.tau1.front(), 0.0);
  ASSERT_EQ(r.recording.tau2.front(), 0.0);
  const SimulationResult model = Simulate(p, ExcitationFromRecording(r.recording));
  ASSERT_EQ(model.states.size(), r.states.size());
  double error = 0.0, motion = 0.0;
  for (std::size_t k = 0; k < r.states.size(); ++k) {
    error = std::max({error, std::abs(model.states[k][0] - r.states[k][0]),
                      std::abs(model.states[k][2] - r.states[k][2])});
    motion = std::max({motion, std::abs(r.states[k][0]), std::abs(r.states[k][2])});
  }
  EXPECT_LT(error, 1e-9);
  EXPECT_GT(motion, 0.1);
}

INSTANTIATE_TEST_SUITE_P(
    DelaysAndExcitations, HardwareActuatorTest,
    ::testing::Combine(::testing::Values(HardwareExcitation::kMultisine,
                                         HardwareExcitation::kStepTracking),
                       ::testing::Values(-0.37, 0.61, 0.0, -1.4)));

TEST(HardwareRecordTest, CommandsAreClippedToTheLoggedRangeAndTheAmplifierLimits) {
  HardwareRecordOptions o = ShortOptions(HardwareExcitation::kMultisine, -0.5);
  // The multisine peaks at 0.05 N·m on each channel: a logged range and amplifier limits
  // below that.
  o.actuator.tau1_command_limit = 0.04;
  o.actuator.tau1_limit = 0.025;
  o.actuator.tau2_command_limit = 0.045;
  o.actuator.tau2_limit = 0.02;
  const HardwareRecord r = Generate(o);
  const HardwareRecordOptions::Actuator& a = o.actuator;
  std::size_t at_logged_limit = 0, saturated1 = 0, saturated2 = 0, linear1 = 0;
  const std::size_t first = 0;  // the delay leads: no leading zero row
  for (std::size_t k = 0; k < r.recording.size(); ++k) {
    const double c1 = r.recording.tau1[k], c2 = r.recording.tau2[k];
    ASSERT_LE(std::abs(c1), a.tau1_command_limit);
    ASSERT_LE(std::abs(c2), a.tau2_command_limit);
    at_logged_limit += std::abs(c1) == a.tau1_command_limit;
    if (std::abs(c1) > a.tau1_limit) {
      ++saturated1;
      EXPECT_EQ(std::abs(r.applied.tau1[first + k]), a.tau1_gain * a.tau1_limit);
    } else {
      ++linear1;
      EXPECT_EQ(r.applied.tau1[first + k], a.tau1_gain * c1);
    }
    if (std::abs(c2) > a.tau2_limit) {
      ++saturated2;
      EXPECT_EQ(std::abs(r.applied.tau2[first + k]), a.tau2_gain * a.tau2_limit);
    } else {
      EXPECT_EQ(r.applied.tau2[first + k], a.tau2_gain * c2);
    }
  }
  EXPECT_GT(at_logged_limit, 0u);
  EXPECT_GT(saturated1, 10u);
  EXPECT_GT(saturated2, 10u);
  EXPECT_GT(linear1, 10u);
}

TEST(HardwareRecordTest, AnglesAreQuantizedTruthPlusNoise) {
  HardwareRecordOptions o = ShortOptions(HardwareExcitation::kMultisine, -0.5);
  const double q = o.sensor.quantum;
  EXPECT_DOUBLE_EQ(q, 0.09 * kDegree);
  for (double sigma : {0.0, 2e-3}) {
    o.sensor.noise_sigma = sigma;
    const HardwareRecord r = Generate(o);
    double sum_squares = 0.0;
    for (std::size_t k = 0; k < r.recording.size(); ++k) {
      for (const auto& [measured, truth] : {std::pair{r.recording.theta[k], r.states[k][0]},
                                            std::pair{r.recording.psi[k], r.states[k][2]}}) {
        EXPECT_NEAR(measured / q, std::round(measured / q), 1e-9);
        if (sigma == 0.0) {
          EXPECT_LE(std::abs(measured - truth), 0.5 * q + 1e-15);
        }
        sum_squares += (measured - truth) * (measured - truth);
      }
    }
    // Quantization error uniform over ±q/2 (variance q²/12) plus the noise.
    const double rms = std::sqrt(sum_squares / (2.0 * r.recording.size()));
    EXPECT_NEAR(rms, std::sqrt(q * q / 12.0 + sigma * sigma), 0.1 * std::sqrt(q * q / 12.0 + sigma * sigma))
        << "sigma " << sigma;
  }
}

TEST(HardwareRecordTest, StampJitterAndMissedSamplesFollowTheOptions) {
  HardwareRecordOptions o;
  o.excitation = HardwareExcitation::kMultisine;
  o.sampling.duration_s = 200.0;
  o.sampling.jitter_fraction = 0.03;
  o.sampling.missed_sample_probability = 0.01;
  o.sampling.start_s = 321.76616;
  const HardwareRecord r = Generate(o);
  const double period = 1.0 / o.sampling.rate_hz;
  const std::size_t nominal = 10001;
  ASSERT_EQ(r.recording.size() + r.missed_samples, nominal);
  EXPECT_NEAR(r.recording.t.front(), o.sampling.start_s, 1e-12);  // the first row is not jittered
  EXPECT_NEAR(r.recording.t.back(), o.sampling.start_s + 200.0, 4.0 * 0.03 * period);
  // Misses: binomial over the 9999 inner samples, within 4σ.
  const double expected = 0.01 * 9999.0;
  EXPECT_NEAR(static_cast<double>(r.missed_samples), expected, 4.0 * std::sqrt(expected));
  // Each gap spans the nominal samples skipped; the other intervals vary by √2 σ T.
  std::size_t skipped = 0;
  std::vector<double> deviations;
  for (std::size_t k = 1; k < r.recording.size(); ++k) {
    const double step = r.recording.t[k] - r.recording.t[k - 1];
    const long periods = std::lround(step / period);
    ASSERT_GE(periods, 1);
    skipped += static_cast<std::size_t>(periods - 1);
    if (periods == 1) deviations.push_back(step - period);
  }
  EXPECT_EQ(skipped, r.missed_samples);
  double mean = 0.0, variance = 0.0, lag1 = 0.0;
  for (double v : deviations) mean += v / deviations.size();
  for (std::size_t i = 0; i < deviations.size(); ++i) {
    variance += (deviations[i] - mean) * (deviations[i] - mean) / deviations.size();
    if (i > 0) lag1 += (deviations[i] - mean) * (deviations[i - 1] - mean) / deviations.size();
  }
  EXPECT_NEAR(mean, 0.0, 1e-3 * period);
  EXPECT_NEAR(std::sqrt(variance), std::sqrt(2.0) * 0.03 * period, 0.05 * std::sqrt(2.0) * 0.03 * period);
  // Independent instants: successive intervals anticorrelated by −1/2.
  EXPECT_NEAR(lag1 / variance, -0.5, 0.05);
  // Stamps in whole µs, within half a µs of the true instants.
  for (std::size_t k = 0; k < r.recording.size(); ++k) {
    const double us = r.recording.t[k] * 1e6;
    ASSERT_NEAR(us, std::round(us), 1e-3);
    ASSERT_LE(std::abs(r.recording.t[k] - r.sample_times_s[k]), 0.5e-6 + 1e-12);
  }
}

TEST(HardwareRecordTest, WithoutJitterAndMissesTheRecordIsUniform) {
  HardwareRecordOptions o;
  o.sampling.duration_s = 4.0;
  o.sampling.jitter_fraction = 0.0;
  o.sampling.missed_sample_probability = 0.0;
  const HardwareRecord r = Generate(o);
  EXPECT_EQ(r.recording.size(), 201u);
  EXPECT_NO_THROW(r.recording.Validate());
  EXPECT_EQ(PiecesOfLog(r.recording, "log").front().time_axis.stamps, TimeStamps::kUniform);
  // With jitter the stamps are valid as logged, and the time axis says they are jittered.
  o.sampling.jitter_fraction = 0.017;
  const Recording jittered = Generate(o).recording;
  EXPECT_NO_THROW(jittered.Validate());
  EXPECT_EQ(PiecesOfLog(jittered, "log").front().time_axis.stamps, TimeStamps::kJittered);
}

// Settles near the reference over the last second before each step, every gimbal
// through 0 and ±60°, at both of the logs' rates.
class StepTrackingTest : public ::testing::TestWithParam<double> {};

TEST_P(StepTrackingTest, AnglesSettleAtTheirSteps) {
  HardwareRecordOptions o;
  o.sampling.rate_hz = GetParam();
  o.sampling.duration_s = 30.0;
  const HardwareRecord r = Generate(o);
  const double interval = o.step_tracking.step_interval_s;
  double worst = 0.0, theta_max = 0.0, psi_min = 0.0;
  for (std::size_t k = 0; k < r.recording.size(); ++k) {
    const double t = r.sample_times_s[k];
    const double since_step = std::fmod(t, interval);
    const Eigen::Vector2d ref(r.theta_reference[k], r.psi_reference[k]);
    EXPECT_EQ(ref, StepReference(o, t));
    theta_max = std::max(theta_max, ref[0]);
    psi_min = std::min(psi_min, ref[1]);
    if (since_step > interval - 1.0 && since_step < interval - 0.05) {
      worst = std::max({worst, std::abs(r.states[k][0] - ref[0]), std::abs(r.states[k][2] - ref[1])});
    }
  }
  EXPECT_EQ(theta_max, std::numbers::pi / 3.0);
  EXPECT_EQ(psi_min, -std::numbers::pi / 3.0);
  EXPECT_LT(worst, 0.5 * kDegree);
  // The steps drive the ψ command beyond the amplifier's limit now and then.
  std::size_t saturated = 0;
  for (double c : r.recording.tau2) saturated += std::abs(c) > o.actuator.tau2_limit;
  EXPECT_GT(saturated, 0u);
}

INSTANTIATE_TEST_SUITE_P(QuanserRates, StepTrackingTest, ::testing::Values(50.0, 20.0));

TEST(HardwareRecordTest, SpinUpRampsTheRotorMomentumRowByRow) {
  HardwareRecordOptions o = ShortOptions(HardwareExcitation::kMultisine, -0.5);
  o.sampling.missed_sample_probability = 0.0;
  o.actuator.input_delay = 0.0;  // switches at the rows: one held torque per row interval
  o.rotor.spin_up_s = 2.0;
  const HardwareRecord r = Generate(o);
  const double h = o.parameters.h;
  const std::vector<double>& t = r.sample_times_s;
  EXPECT_EQ(r.rotor_momentum.front(), 0.0);
  EXPECT_EQ(r.rotor_momentum.back(), h);
  // Each row interval under h at its middle (the documented staircase), integrated here.
  ReferenceState x{o.initial_state[0], o.initial_state[1], o.initial_state[2], o.initial_state[3]};
  double error = 0.0;
  for (std::size_t k = 0; k + 1 < t.size(); ++k) {
    EXPECT_NEAR(r.rotor_momentum[k], h * std::min(1.0, (t[k] - t[0]) / 2.0), 1e-15);
    ReferenceGyroscope g = Reference(o.parameters);
    g.h = h * std::min(1.0, (0.5 * (t[k] + t[k + 1]) - t[0]) / 2.0);
    const double u1 = o.actuator.tau1_gain * Clip(r.recording.tau1[k], o.actuator.tau1_limit);
    const double u2 = o.actuator.tau2_gain * Clip(r.recording.tau2[k], o.actuator.tau2_limit);
    x = ReferenceSolution(g, {t[k], t[k + 1]}, {u1, u1}, {u2, u2}, x, 24).back();
    error = std::max({error, std::abs(x[0] - r.states[k + 1][0]), std::abs(x[2] - r.states[k + 1][2])});
  }
  EXPECT_LT(error, 1e-9);
  // A gyroscope spinning up moves otherwise than one spinning from the start.
  o.rotor.spin_up_s = 0.0;
  EXPECT_GT(std::abs(Generate(o).states[50][2] - r.states[50][2]), 1e-3);
}

// Reads the raw layout back: every cell "%f", 16 per row, the units of the header comment.
TEST(QuanserLogTest, RawLayoutParsesBackToTheRecord) {
  HardwareRecordOptions o;
  o.sampling.duration_s = 12.0;
  o.sampling.start_s = 321.76616;
  o.rotor.spin_up_s = 2.0;
  const HardwareRecord r = Generate(o);
  const std::filesystem::path path = testing::ScratchDirectory("quanser_log") / "stand_in.txt";
  WriteQuanserLog(path, r, o.quanser_log);
  const std::string text = testing::ReadText(path);
  EXPECT_EQ(text, FormatQuanserLog(r, o.quanser_log));
  std::istringstream lines(text);
  std::string line;
  const std::regex cell(R"(-?\d+\.\d{6})");
  const HardwareRecordOptions::QuanserLog& layout = o.quanser_log;
  std::size_t k = 0;
  // Equal to the printed precision: half a unit of the sixth decimal.
  const double printed = 0.5e-6 + 1e-9;
  while (std::getline(lines, line)) {
    ASSERT_LT(k, r.recording.size());
    std::vector<double> v;
    std::istringstream cells(line);
    std::string c;
    while (std::getline(cells, c, '\t')) {
      ASSERT_TRUE(std::regex_match(c, cell)) << "row " << k << ": '" << c << "'";
      v.push_back(std::stod(c));
    }
    ASSERT_EQ(v.size(), 16u) << "row " << k;
    EXPECT_EQ(v[0], 0.0);
    EXPECT_EQ(v[1], 0.0);
    EXPECT_NEAR(v[2], -r.recording.psi[k] / kDegree, printed);
    EXPECT_NEAR(v[4], r.recording.theta[k] / kDegree, printed);
    EXPECT_NEAR(std::abs(v[4] / 0.09 - std::round(v[4] / 0.09)), 0.0, 1e-4);  // 0.09° steps
    EXPECT_NEAR(v[7], r.rotor_momentum[k] / layout.disk_inertia * 60.0 / (2.0 * std::numbers::pi),
                printed);
    EXPECT_EQ(v[8], 0.001387);
    EXPECT_NEAR(v[9], -r.recording.tau2[k] / layout.red_torque_constant, printed);
    EXPECT_NEAR(v[10], r.recording.tau1[k] / layout.blue_torque_constant, printed);
    EXPECT_EQ(v[11], std::round(r.recording.t[k] * 1e6));
    EXPECT_NEAR(v[12], -r.psi_reference[k] / kDegree, printed);
    EXPECT_NEAR(v[13], r.theta_reference[k] / kDegree, printed);
    // Back to hosmid's units with the nominal constants: the record to the printed digits.
    EXPECT_NEAR(v[4] * kDegree, r.recording.theta[k], printed * kDegree);
    EXPECT_NEAR(-v[9] * layout.red_torque_constant, r.recording.tau2[k], printed * layout.red_torque_constant);
    EXPECT_NEAR(v[11] * 1e-6, r.recording.t[k], 1e-9);
    ++k;
  }
  EXPECT_EQ(k, r.recording.size());
  EXPECT_THAT(text.substr(0, 20), ::testing::StartsWith("0.000000\t0.000000\t"));
  EXPECT_EQ(text.back(), '\n');
  EXPECT_EQ(text.find('\r'), std::string::npos);
}

TEST(HardwareRecordTest, SameSeedSameRecordOtherSeedOtherRecord) {
  HardwareRecordOptions o = ShortOptions(HardwareExcitation::kStepTracking, -0.5);
  o.sensor.noise_sigma = 1e-4;
  const HardwareRecord a = Generate(o);
  const HardwareRecord b = Generate(o);
  EXPECT_EQ(a.recording.t, b.recording.t);
  EXPECT_EQ(a.recording.theta, b.recording.theta);
  EXPECT_EQ(a.recording.psi, b.recording.psi);
  EXPECT_EQ(a.recording.tau1, b.recording.tau1);
  EXPECT_EQ(a.applied.tau2, b.applied.tau2);
  EXPECT_EQ(FormatQuanserLog(a, o.quanser_log), FormatQuanserLog(b, o.quanser_log));
  o.seed = 12;
  const HardwareRecord c = Generate(o);
  EXPECT_NE(a.recording.t, c.recording.t);
  EXPECT_NE(a.recording.theta, c.recording.theta);
}

// Each invalid option is refused with a message naming it.
TEST(HardwareRecordOptionsTest, InvalidOptionsAreRejectedByName) {
  struct Case {
    void (*change)(HardwareRecordOptions&);
    const char* message;
  };
  const Case cases[] = {
      {[](HardwareRecordOptions& o) { o.sampling.rate_hz = -50.0; }, "sampling.rate_hz must be a positive number (Hz)"},
      {[](HardwareRecordOptions& o) { o.sampling.duration_s = 0.01; }, "rows; 2 …"},
      {[](HardwareRecordOptions& o) { o.sampling.jitter_fraction = 0.2; }, "sampling.jitter_fraction must be in [0, 0.1]"},
      {[](HardwareRecordOptions& o) { o.sampling.missed_sample_probability = -0.1; }, "sampling.missed_sample_probability"},
      {[](HardwareRecordOptions& o) { o.sampling.stamp_resolution_s = 0.01; }, "sampling.stamp_resolution_s must be at most"},
      {[](HardwareRecordOptions& o) { o.actuator.input_delay = 0.5; }, "actuator.input_delay must be within ±10 sample periods"},
      {[](HardwareRecordOptions& o) { o.actuator.tau1_gain = 0.0; }, "actuator.tau1_gain must be a positive number"},
      {[](HardwareRecordOptions& o) { o.actuator.tau2_limit = -1.0; }, "actuator.tau2_limit must be a finite number ≥ 0"},
      {[](HardwareRecordOptions& o) { o.sensor.quantum = std::nan(""); }, "sensor.quantum"},
      {[](HardwareRecordOptions& o) { o.parameters.Jy = -1.0; }, "parameters: "},
      {[](HardwareRecordOptions& o) { o.parameters.actuator_lag = 0.01; }, "actuator_lag is not simulated"},
      {[](HardwareRecordOptions& o) { o.parameters.input_delay = -0.01; },
       "parameters: input_delay is not simulated through the model in a hardware record: its "
       "actuator is simulated here (set actuator.input_delay)"},
      {[](HardwareRecordOptions& o) { o.parameters.tau2_limit = 0.2; }, "set actuator.tau2_limit"},
      {[](HardwareRecordOptions& o) { o.parameters.tau1_gain = 1.8; }, "set actuator.tau1_gain"},
      {[](HardwareRecordOptions& o) { o.step_tracking.step_interval_s = 0.0; }, "step_tracking.step_interval_s"},
      {[](HardwareRecordOptions& o) { o.rotor.spin_up_s = -2.0; }, "rotor.spin_up_s"},
      {[](HardwareRecordOptions& o) { o.seed = -3; }, "seed must be ≥ 0"},
  };
  EXPECT_TRUE(HardwareRecordOptions{}.IsValid(nullptr));
  for (const Case& c : cases) {
    HardwareRecordOptions o;
    c.change(o);
    std::string why;
    EXPECT_FALSE(o.IsValid(&why)) << c.message;
    EXPECT_THAT(why, HasSubstr(c.message));
    try {
      Generate(o);
      ADD_FAILURE() << "accepted: " << c.message;
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), HasSubstr("hardware record options: "));
      EXPECT_THAT(e.what(), HasSubstr(c.message));
    }
  }
}

TEST(HardwareRecordOptionsTest, JsonRoundTripsAndRejectsUnknownKeys) {
  HardwareRecordOptions o;
  o.sampling.rate_hz = 20.0;
  o.actuator.input_delay = -0.031;
  o.excitation = HardwareExcitation::kMultisine;
  o.initial_state[3] = 0.25;
  o.parameters.k4 = 5e-3;
  o.seed = 77;
  const HardwareRecordOptions back = HardwareRecordOptionsFromJson(HardwareRecordOptionsToJson(o));
  EXPECT_EQ(HardwareRecordOptionsToJson(back), HardwareRecordOptionsToJson(o));
  EXPECT_EQ(back.sampling.rate_hz, 20.0);
  EXPECT_EQ(back.actuator.input_delay, -0.031);
  EXPECT_EQ(back.excitation, HardwareExcitation::kMultisine);
  EXPECT_EQ(back.initial_state[3], 0.25);
  EXPECT_EQ(back.parameters.k4, 5e-3);
  EXPECT_EQ(back.seed, 77);
  // Missing keys keep their defaults.
  EXPECT_EQ(HardwareRecordOptionsFromJson(R"({"sampling": {"rate_hz": 20}})").actuator.tau1_gain, 1.8);

  auto message = [](const char* json) {
    try {
      HardwareRecordOptionsFromJson(json);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_THAT(message(R"({"sampling": {"rate": 20}})"),
              HasSubstr("unknown key 'sampling.rate' (known keys: rate_hz, duration_s"));
  EXPECT_THAT(message(R"({"actuator": {"tau1_gain": "1.8"}})"),
              HasSubstr("'actuator.tau1_gain' must be a number"));
  EXPECT_THAT(message(R"({"excitation": "chirp"})"),
              HasSubstr("'excitation' must be one of step-tracking, multisine"));
  EXPECT_THAT(message(R"({"sampling": {"jitter_fraction": 0.5}})"),
              HasSubstr("invalid hardware record options: sampling.jitter_fraction"));
  EXPECT_THAT(message(R"({"seed": 1.5})"), HasSubstr("'seed' must be an integer"));
  EXPECT_THAT(message("{"), HasSubstr("not valid JSON"));
}

}  // namespace
}  // namespace hosmid
