// Multiple shooting in the output-error estimator and validation with a horizon
// (docs/output_error.md, "Segments"; docs/validation.md, "A horizon"): the `segments`
// option read and refused, "auto" choosing segments for a marginally stable model on a
// long record only, the identify request and the result document carrying the length
// used, and a horizon validation that follows a record whose free simulation drifts.

#include <cmath>
#include <span>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/differentiate_recording.h"
#include "core/excitation.h"
#include "core/model_structure.h"
#include "core/parameters.h"
#include "estimators/identification.h"
#include "estimators/identify.h"
#include "estimators/output_error.h"
#include "estimators/output_error_details.h"
#include "estimators/output_error_starts.h"
#include "estimators/structure_screening.h"
#include "estimators/validation.h"
#include "solvers/hardware_record.h"
#include "solvers/simulator.h"

namespace hosmid {
namespace {

Parameters SpringFree() { return Parameters{0.116, 0.0037, 0.0229, 0.0, 0.01, 0.0, 0.02, std::nullopt}; }

TEST(SegmentsOptionTest, ParsesAutoOffAndSecondsAndRefusesTheRest) {
  EXPECT_FALSE(ParseSegments("auto").has_value());
  EXPECT_EQ(*ParseSegments("off"), 0.0);
  EXPECT_EQ(*ParseSegments("2.5"), 2.5);
  for (const char* bad : {"", "0", "-1", "2s", "nan", "inf", "fast"}) {
    EXPECT_THROW(ParseSegments(bad), std::invalid_argument) << bad;
  }
  OutputErrorEstimator::Options o;
  o.segments = "two";
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("segments must be auto, off or a length"), std::string::npos) << why;
}

TEST(SegmentsOptionTest, AutoSegmentsMarginallyStableModelsOnLongRecordsOnly) {
  const double long_record = kAutoSegmentMinCount * kAutoSegmentS;
  EXPECT_EQ(SegmentLength("auto", true, long_record), kAutoSegmentS);
  EXPECT_EQ(SegmentLength("auto", true, 0.9 * long_record), 0.0);
  EXPECT_EQ(SegmentLength("auto", false, 100.0), 0.0);
  EXPECT_EQ(SegmentLength("off", true, 100.0), 0.0);
  EXPECT_EQ(SegmentLength("3", false, 100.0), 3.0);
  const ModelStructure nominal = ModelStructure::Parse("nominal");
  EXPECT_TRUE(HasNoSprings(ModelStructure::Parse("no-springs,gain"), {}));
  EXPECT_TRUE(HasNoSprings(nominal, {{"k1", 0.0}, {"k3", 0.0}}));
  EXPECT_FALSE(HasNoSprings(nominal, {{"k1", 0.0}}));
  EXPECT_FALSE(HasNoSprings(nominal, {}));
}

// A closed loop holding a spring-free gyroscope under torque biases the structure lacks (a
// Quanser-like stand-in in step tracking, 60 s at 50 Hz, its amplifier's gain, limits and
// delay; biases 4e-3 / −6e-3 N·m): the extended regression of a structure with springs,
// simulated in one piece from the first state, is worse than no motion at all (3.0 rad
// against 0.52), while in 2 s segments it follows the record (0.07 rad) — --segments auto
// then cuts the record whatever springs the regression reads (OneShootingIntervalDrifts).
// The paper gyroscope's multisine record does not drift.
TEST(SegmentsOptionTest, AStartThatDriftsOffInOnePieceAsksForSegments) {
  HardwareRecordOptions o;
  o.sampling.jitter_fraction = 0.0;
  o.sampling.missed_sample_probability = 0.0;
  o.sampling.stamp_resolution_s = 0.0;
  o.parameters.tau1_bias = 4e-3;
  o.parameters.tau2_bias = -6e-3;
  const DifferentiatedDataset looped =
      DifferentiateRecording(Generate(o).recording, DefaultIdentifyDifferentiatorOptions());
  const ModelStructure actuator = ModelStructure::Parse("delay,gain,saturation");
  const double v_s = Parameters::kDefaultFrictionVelocity;
  EXPECT_TRUE(OneShootingIntervalDrifts(looped, actuator, {{"h", o.parameters.h}}, v_s));

  SimulationOptions so;
  so.noise_sigma_rad = 1e-6;
  const DifferentiatedDataset paper =
      DifferentiateRecording(Simulate(Parameters::Paper(), MultisineExcitation(UniformTimeGrid(10.0, 3000.0)), so)
                                 .recording,
                             DefaultIdentifyDifferentiatorOptions());
  EXPECT_FALSE(OneShootingIntervalDrifts(paper, ModelStructure::Parse("nominal"), {}, v_s));
}

// identify --segments 2 on a noiseless spring-free record: exact, and the document says
// how it was fitted.
TEST(SegmentsIdentifyTest, RequestedSegmentsAreFittedAndReported) {
  const Recording record = Simulate(SpringFree(), MultisineExcitation(UniformTimeGrid(12.0, 50.0))).recording;
  IdentifyRequest request;
  request.model = "no-springs";
  request.segments = "2";
  request.fixed["h"] = 0.116;
  const std::string name = "spring-free";
  const Identification id =
      Identifier(request).Run(std::span<const Recording>(&record, 1), std::span<const std::string>(&name, 1));
  ASSERT_TRUE(id.usable()) << id.FailureMessage();
  EXPECT_NEAR(id.summary.estimate.parameters.Jy / 0.0037, 1.0, 1e-6);
  EXPECT_NEAR(id.summary.estimate.parameters.Jz / 0.0229, 1.0, 1e-6);
  EXPECT_EQ(id.summary.estimate.segment_starts.size(), 5u);
  const nlohmann::json doc = nlohmann::json::parse(id.ToJson());
  EXPECT_EQ(doc["model"]["segments"], 6);
  EXPECT_NEAR(doc["model"]["segment_s"].get<double>(), 2.0, 0.05);
  EXPECT_NE(id.Report().find("multiple shooting: 6 segments"), std::string::npos) << id.Report();

  request.segments = "sometimes";
  EXPECT_THROW(Identifier{request}, std::invalid_argument);
}

// One spring-free gimbal is enough to drift: a slow gyroscope with a yaw spring only (the
// Quanser's pitch has none, its yaw a restoring torque: docs/real_gyroscope.md), 20 s at
// 50 Hz, 1e-5 rad noise. The nominal regression sees the yaw spring clearly, the pitch's
// not at all; default identify (model and segments automatic, h fixed) cuts the record
// into 2 s segments — it used to treat the rig as sprung and fit one shooting interval.
// With both springs it does not.
TEST(SegmentsIdentifyTest, AutoSegmentsAGyroscopeWithOneSpringFreeGimbal) {
  const TorqueProfile u = MultisineExcitation(UniformTimeGrid(20.0, 50.0));
  SimulationOptions so;
  so.noise_sigma_rad = 1e-5;
  so.seed = 3;
  Parameters yaw_spring = SpringFree();
  yaw_spring.k3 = 0.03;
  Parameters both = yaw_spring;
  both.k1 = 0.02;
  const ModelStructure nominal = ModelStructure::Parse("nominal");
  const DifferentiatedDataset one = DifferentiateRecording(Simulate(yaw_spring, u, so).recording, DefaultIdentifyDifferentiatorOptions());
  const DifferentiatedDataset two = DifferentiateRecording(Simulate(both, u, so).recording, DefaultIdentifyDifferentiatorOptions());
  EXPECT_FALSE(RegressionSeesBothSprings(one, nominal, {}));
  EXPECT_TRUE(RegressionSeesBothSprings(two, nominal, {}));
  EXPECT_FALSE(RegressionSeesBothSprings(two, nominal, {{"k1", 0.0}}));

  IdentifyRequest request;
  request.fixed["h"] = 0.116;
  const std::string name = "yaw spring";
  const Recording record = Simulate(yaw_spring, u, so).recording;
  const Identification id =
      Identifier(request).Run(std::span<const Recording>(&record, 1), std::span<const std::string>(&name, 1));
  ASSERT_TRUE(id.usable()) << id.FailureMessage();
  EXPECT_FALSE(id.summary.estimate.segment_starts.empty()) << id.Report();
  EXPECT_NEAR(id.summary.estimate.parameters.Jy / 0.0037, 1.0, 0.02) << id.Report();
  EXPECT_NEAR(id.summary.estimate.parameters.k3 / 0.03, 1.0, 0.02) << id.Report();
}

// Model selection's next candidate starts from the current fit: a segmented fit (2 s
// segments, stopped short as a candidate is) warm-started into a structure with one more
// group (biases) begins where it ended — its segments' states carried over
// (WarmSegmentStates), the new group at its neutral value — and ends no worse. From the
// angles' states it began at many times that residual and, on a candidate's short budget,
// ended above its parent (Quanser NR002: 21.0 × against 20.5 × the floor). The states move
// with the sensor offsets a structure drops, and a start cut elsewhere is not carried over.
TEST(SegmentsIdentifyTest, AWarmStartIntoAnotherStructureKeepsTheSegmentsStates) {
  Parameters truth = SpringFree();
  truth.tau1_bias = 5e-4;  // N·m: the drift the first structure lacks
  truth.tau2_bias = -7e-4;
  SimulationOptions so;
  so.noise_sigma_rad = 1e-4;
  so.seed = 5;
  const DifferentiatedDataset data = DifferentiateRecording(
      Simulate(truth, MultisineExcitation(UniformTimeGrid(12.0, 50.0)), so).recording,
      DefaultIdentifyDifferentiatorOptions());
  OutputErrorEstimator::Options o;
  o.model = "no-springs";
  o.segments = "2";
  o.fixed["h"] = 0.116;
  o.fit.max_iterations = 4;
  const Summary first = OutputErrorEstimator(o).Estimate(data, nullptr);
  ASSERT_TRUE(first.IsUsable()) << first.BriefReport();
  ASSERT_EQ(first.estimate.segment_starts.size(), 5u);
  o.model = "no-springs,bias";
  const Summary next = OutputErrorEstimator(o).Estimate(data, &first.estimate);
  ASSERT_TRUE(next.IsUsable()) << next.BriefReport();
  const OutputErrorDetails* d = next.Details<OutputErrorDetails>();
  ASSERT_NE(d, nullptr);
  ASSERT_TRUE(d->start_residual_rms_rad.has_value());
  EXPECT_NEAR(*d->start_residual_rms_rad / first.residual_rms_rad, 1.0, 0.02);
  EXPECT_LE(next.residual_rms_rad, first.residual_rms_rad * (1.0 + 1e-9));

  const OutputErrorData whole = ToOutputErrorData(data);
  Estimate with_offsets = first.estimate;
  with_offsets.parameters.theta_offset = 0.02;
  with_offsets.parameters.psi_offset = -0.01;
  const std::vector<SegmentStart> moved = WarmSegmentStates(with_offsets, first.estimate.parameters, whole, 2.0);
  ASSERT_EQ(moved.size(), 5u);
  EXPECT_DOUBLE_EQ(moved[2].state[0], first.estimate.segment_starts[2].state[0] + 0.02);
  EXPECT_DOUBLE_EQ(moved[2].state[2], first.estimate.segment_starts[2].state[2] - 0.01);
  EXPECT_DOUBLE_EQ(moved[2].state[1], first.estimate.segment_starts[2].state[1]);
  EXPECT_TRUE(WarmSegmentStates(first.estimate, first.estimate.parameters, whole, 3.0).empty());
}

// A spring-free gyroscope under an unmeasured torque bias: simulated from one state the
// true model drifts away from the record; with a 2 s horizon each window follows it.
TEST(HorizonValidationTest, WindowsFollowARecordWhoseFreeSimulationDrifts) {
  Parameters truth = SpringFree();
  truth.tau1_bias = 5e-4;
  truth.tau2_bias = -7e-4;
  const Recording record = Simulate(truth, MultisineExcitation(UniformTimeGrid(30.0, 50.0))).recording;
  const Parameters model = SpringFree();  // the model without the disturbance
  const Validation whole = ValidateModel(model, std::nullopt, record);
  ValidationOptions o;
  o.horizon_s = 2.0;
  const Validation windows = ValidateModel(model, std::nullopt, record, o);
  ASSERT_TRUE(windows.status.succeeded()) << windows.status.message;
  EXPECT_EQ(windows.windows, 15);
  EXPECT_EQ(windows.window_starts.size(), 14u);
  // (Seen: 90.1 % and 90.1 % over the windows, 7.9 % and 9.3 % from one state.)
  EXPECT_GT(windows.theta.fit_percent, 85.0);
  EXPECT_GT(windows.psi.fit_percent, 85.0);
  EXPECT_GT(windows.theta.fit_percent, whole.theta.fit_percent + 50.0);
  EXPECT_GT(windows.psi.fit_percent, whole.psi.fit_percent + 50.0);
  const nlohmann::json doc = nlohmann::json::parse(ValidationToJson(windows, "r.csv", "m.json"));
  EXPECT_EQ(doc["horizon_s"], 2.0);
  EXPECT_EQ(doc["windows"], 15);

  // The true model on a record of itself: every window is exact.
  const Recording clean = Simulate(SpringFree(), MultisineExcitation(UniformTimeGrid(10.0, 50.0))).recording;
  const Validation exact = ValidateModel(SpringFree(), std::nullopt, clean, o);
  EXPECT_GT(exact.theta.fit_percent, 99.999);
  EXPECT_GT(exact.psi.fit_percent, 99.999);

  o.horizon_s = -1.0;
  EXPECT_THROW(ValidateModel(model, std::nullopt, record, o), std::invalid_argument);
}

}  // namespace
}  // namespace hosmid
