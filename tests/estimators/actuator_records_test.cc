// A real rig's actuator and logger through the default identify pipeline (docs/model.md,
// "Model extensions"; docs/output_error.md, "Model structure", "Records that cannot
// support the model"): hardware-like stand-ins (solvers/hardware_record.h) of a
// spring-free gyroscope with a torque gain, amplifier limits below the logged commands,
// a fractional input delay, jittered µs stamps, missed samples and an encoder; the
// structure is found (springs removed, delay + gain + saturation added) and every value
// comes back; a record whose logged commands chatter at the sample rate and do not
// describe the applied torque ends as insufficient data, with its reason.

#include <algorithm>
#include <cmath>
#include <random>
#include <span>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/excitation.h"
#include "core/parameters.h"
#include "core/recording.h"
#include "core/time_axis.h"
#include "estimators/identification.h"
#include "estimators/identify.h"
#include "solvers/hardware_record.h"
#include "solvers/simulator.h"
#include "tests/support/actuator_stand_ins.h"

namespace hosmid {
namespace {

using ::testing::Contains;
using ::testing::HasSubstr;

// The real-logs issue's bar for the actuator: gains within 2 %, limits within 5 %, the
// delay within 1 ms.
void ExpectTheActuator(const Parameters& p, const HardwareRecordOptions& o) {
  ASSERT_TRUE(p.tau1_gain && p.tau2_gain && p.tau1_limit && p.tau2_limit && p.input_delay);
  EXPECT_NEAR(*p.tau1_gain, o.actuator.tau1_gain, 0.02 * o.actuator.tau1_gain);
  EXPECT_NEAR(*p.tau2_gain, o.actuator.tau2_gain, 0.02 * o.actuator.tau2_gain);
  EXPECT_NEAR(*p.tau1_limit, o.actuator.tau1_limit, 0.05 * o.actuator.tau1_limit);
  EXPECT_NEAR(*p.tau2_limit, o.actuator.tau2_limit, 0.05 * o.actuator.tau2_limit);
  EXPECT_NEAR(*p.input_delay, o.actuator.input_delay, 1e-3);
}

// Default identify with h fixed, or with the structure `model` given.
Identification IdentifyWithH(const Recording& record, double h, const std::string& model = "") {
  IdentifyRequest request;
  request.fixed["h"] = h;
  if (!model.empty()) request.model = model;
  const Identifier identifier(request);
  const std::string name = "rig";
  return identifier.Run(std::span<const Recording>(&record, 1), std::span<const std::string>(&name, 1));
}

// The done case of the real-logs issue: spring-free, gain ≠ 1 on both channels, limits at
// 65 % and 80 % of the logged peaks, the command leading its row by half a sample, 1.7 %
// stamp jitter with missed samples, a 14-bit encoder and 1e-5 rad of noise; 50 Hz, 10 s.
TEST(ActuatorRecordsTest, SpringFreeGyroscopeWithGainSaturationAndALeadingHalfSampleDelay) {
  testing::ActuatorStandIn stand_in;
  stand_in.parameters = HardwareRecordOptions{}.parameters;  // spring-free, the Quanser's inertias
  stand_in.rate_hz = 50.0;
  stand_in.jitter_fraction = HardwareRecordOptions{}.sampling.jitter_fraction;
  stand_in.missed_sample_probability = 0.005;
  stand_in.input_delay_samples = -0.5;
  stand_in.tau1_gain = 1.2;
  stand_in.tau2_gain = 0.8;
  stand_in.tau1_limit_share = 0.65;
  stand_in.tau2_limit_share = 0.8;
  stand_in.encoder_bits = 14.0;
  stand_in.noise_sigma = 1e-5;
  stand_in.seed = 4;
  const HardwareRecordOptions o = testing::ActuatorStandInOptions(stand_in);
  const HardwareRecord record = Generate(o);

  const Identification r = IdentifyWithH(record.recording, o.parameters.h);
  const Summary& s = r.summary;
  ASSERT_EQ(s.status, StatusCode::kSuccess) << s.message;
  EXPECT_THAT(s.model_extensions, Contains("delay"));
  EXPECT_THAT(s.model_extensions, Contains("gain"));
  EXPECT_THAT(s.model_extensions, Contains("saturation"));
  EXPECT_THAT(s.model_removed, Contains("springs"));
  const Parameters& p = s.estimate.parameters;
  ExpectTheActuator(p, o);
  EXPECT_EQ(p.k1, 0.0);
  EXPECT_EQ(p.k3, 0.0);
  // The free physical parameters within 4 of their standard errors.
  ASSERT_TRUE(s.estimate.standard_errors.has_value());
  const ParameterVector se = *s.estimate.standard_errors;
  const Parameters& t = o.parameters;
  EXPECT_LE(std::abs(p.Jy - t.Jy), 4.0 * se[1]) << "Jy " << p.Jy << " ± " << se[1];
  EXPECT_LE(std::abs(p.Jz - t.Jz), 4.0 * se[2]) << "Jz " << p.Jz << " ± " << se[2];
  EXPECT_LE(std::abs(p.k2 - t.k2), 4.0 * se[4]) << "k2 " << p.k2 << " ± " << se[4];
  EXPECT_LE(std::abs(p.k4 - t.k4), 4.0 * se[6]) << "k4 " << p.k4 << " ± " << se[6];
  // The time axis as logged: jittered stamps kept, the missed samples bridged.
  ASSERT_FALSE(r.records.empty());
  EXPECT_EQ(r.records.front().time_axis.stamps, TimeStamps::kJittered);
  EXPECT_EQ(r.records.front().time_axis.bridged_samples, record.missed_samples);
}

// The paper's gyroscope at 3 kHz behind a 16-bit encoder, with unknown gains, heavy
// clipping on the yaw channel (44 % of its peak) and a 0.85-sample delay: the unfiltered
// regression's inertias are near zero (derivative noise), and its start used to send the
// fit to an aliased nutation. The prefiltered start (docs/output_error.md, "Starts and the
// global fallback") brings every value back.
TEST(ActuatorRecordsTest, PaperGyroscopeAt3kHzBehindA16BitEncoderWithHeavyClipping) {
  testing::ActuatorStandIn stand_in;
  stand_in.jitter_fraction = 0.03;
  stand_in.missed_sample_probability = 0.004;
  stand_in.input_delay_samples = 0.85;
  stand_in.tau1_gain = 0.68;
  stand_in.tau2_gain = 1.21;
  stand_in.tau1_limit_share = 0.88;
  stand_in.tau2_limit_share = 0.44;
  stand_in.seed = 525798;
  const HardwareRecordOptions o = testing::ActuatorStandInOptions(stand_in);
  const HardwareRecord record = Generate(o);

  const Summary s = IdentifyWithH(record.recording, o.parameters.h, "delay,gain,saturation").summary;
  ASSERT_EQ(s.status, StatusCode::kSuccess) << s.message;
  const Parameters& p = s.estimate.parameters;
  ExpectTheActuator(p, o);
  ASSERT_TRUE(s.estimate.standard_errors.has_value());
  const ParameterVector se = *s.estimate.standard_errors;
  const ParameterVector e = ToVector(p), t = ToVector(o.parameters);
  for (int i = 1; i < 7; ++i) EXPECT_LE(std::abs(e[i] - t[i]), 4.0 * se[i]) << "parameter " << i << " " << e[i];
}

// A limit just below the largest command (93 %): the start's scan keeps τ1's at the
// largest command, where it clips nothing and no residual depends on it, so the fit could
// not move it and stopped at 21 × the truth's residual; such a fit is now refitted with the
// limit just inside (docs/output_error.md "Model structure", "A limit left idle").
TEST(ActuatorRecordsTest, ALimitJustBelowTheLargestCommandIsFound) {
  testing::ActuatorStandIn stand_in;
  stand_in.parameters = HardwareRecordOptions{}.parameters;
  stand_in.parameters.k1 = 0.02;
  stand_in.parameters.k3 = 0.03;
  stand_in.rate_hz = 50.0;
  stand_in.duration_s = 60.0;
  stand_in.jitter_fraction = 0.024;
  stand_in.missed_sample_probability = 0.005;
  stand_in.input_delay_samples = -0.52;
  stand_in.tau1_gain = 0.72;
  stand_in.tau2_gain = 1.74;
  stand_in.tau1_limit_share = 0.93;
  stand_in.tau2_limit_share = 0.79;
  stand_in.seed = 108121;
  const HardwareRecordOptions o = testing::ActuatorStandInOptions(stand_in);
  const HardwareRecord record = Generate(o);

  const Summary s = IdentifyWithH(record.recording, o.parameters.h, "delay,gain,saturation").summary;
  ASSERT_EQ(s.status, StatusCode::kSuccess) << s.message;
  ExpectTheActuator(s.estimate.parameters, o);
}

// A stand-in for a loop chattering at the sample rate (the Quanser logs at 20 Hz): the
// gyroscope moves under a smooth torque, while the log holds commands at ±their extreme
// whose sign flips in about 30 % of the rows — nothing the model can follow. identify
// says the record cannot support the model instead of presenting a table.
TEST(ActuatorRecordsTest, ChatteringCommandsThatDoNotDescribeTheTorqueAreInsufficientData) {
  const Parameters p = QuanserLikeParameters();
  const std::vector<double> grid = UniformTimeGrid(30.0, 20.0);
  TorqueProfile applied = MultisineExcitation(grid);
  for (std::size_t k = 0; k < applied.size(); ++k) {
    applied.tau1[k] *= 2.0;
    applied.tau2[k] *= 2.0;
  }
  SimulationOptions so;
  so.noise_sigma_rad = 1e-4;
  so.seed = 3;
  Recording r = Simulate(p, applied, so).recording;
  std::mt19937_64 generator(5);
  std::bernoulli_distribution flip(0.3);
  double sign1 = 1.0, sign2 = -1.0;
  for (std::size_t k = 0; k < r.size(); ++k) {
    if (flip(generator)) sign1 = -sign1;
    if (flip(generator)) sign2 = -sign2;
    r.tau1[k] = sign1 * 0.30;
    r.tau2[k] = sign2 * 0.45;
  }
  const Identification result = IdentifyWithH(r, p.h);
  EXPECT_EQ(result.summary.status, StatusCode::kInsufficientData) << result.summary.message;
  EXPECT_FALSE(result.usable());
  EXPECT_THAT(result.summary.message, HasSubstr("chattering at the sample rate"));
  EXPECT_THAT(result.ToJson(), HasSubstr("\"status\": \"insufficient-data\""));
  EXPECT_THAT(result.Report(), HasSubstr("no usable estimate"));
}

}  // namespace
}  // namespace hosmid
