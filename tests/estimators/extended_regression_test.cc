// The extended equation-error regression's prefilter (estimators/extended_regression.h;
// docs/output_error.md, "Starts and the global fallback"): exact on exact data at any
// cutoff, and what removes the bias that derivative noise puts on the inertias — the
// paper's gyroscope at 3 kHz with a 16-bit encoder, unknown gains and heavy clipping,
// where the unfiltered regression puts Jy and Jz near zero.

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <utility>

#include <gtest/gtest.h>

#include "core/differentiate_recording.h"
#include "core/differentiated_dataset.h"
#include "core/excitation.h"
#include "core/model_structure.h"
#include "core/parameters.h"
#include "estimators/differentiator_request.h"
#include "estimators/equation_error_data.h"
#include "estimators/extended_regression.h"
#include "estimators/output_error_starts.h"
#include "solvers/hardware_record.h"
#include "solvers/simulator.h"
#include "tests/support/actuator_stand_ins.h"

namespace hosmid {
namespace {

double RelativeError(double estimate, double truth) { return std::abs(estimate - truth) / std::abs(truth); }

ModelStructure StructureOf(std::initializer_list<ModelExtension> groups) {
  ModelStructure s;
  for (ModelExtension e : groups) s.Set(e);
  return s;
}

TEST(ExtendedRegressionTest, APrefilterLeavesExactDataExact) {
  const Parameters truth = Parameters::Paper();
  const SimulationResult sim = Simulate(truth, MultisineExcitation(UniformTimeGrid(4.0, 3000.0)));
  const DifferentiatedDataset data = DatasetFromStates(sim.recording, sim.states, sim.accelerations);
  const EquationErrorData window = ExtractValidWindow(data, TorqueAlignment::kHeld);
  const std::map<std::string, double> known{{"h", truth.h}};
  const ModelStructure gain = StructureOf({ModelExtension::kGain});
  for (const double fraction : {0.0, 0.03, 0.003}) {
    const ExtendedRegressionResult r =
        SolveExtendedRegression(window, gain, Parameters::kDefaultFrictionVelocity, 1e12, known, fraction * 3000.0);
    ASSERT_TRUE(r.status.usable()) << r.status.ToString();
    const Parameters& p = r.parameters;
    EXPECT_LT(RelativeError(p.Jy, truth.Jy), 1e-6) << "cutoff " << fraction << " fs";
    EXPECT_LT(RelativeError(p.Jz, truth.Jz), 1e-6) << "cutoff " << fraction << " fs";
    EXPECT_LT(RelativeError(p.k2, truth.k2), 1e-5) << "cutoff " << fraction << " fs";
    ASSERT_TRUE(p.tau1_gain && p.tau2_gain);
    EXPECT_NEAR(*p.tau1_gain, 1.0, 1e-7);
    EXPECT_NEAR(*p.tau2_gain, 1.0, 1e-7);
  }
}

TEST(ExtendedRegressionTest, ACutoffAtOrAboveTheNyquistFrequencyIsRefused) {
  const SimulationResult sim = Simulate(Parameters::Paper(), MultisineExcitation(UniformTimeGrid(1.0, 1000.0)));
  const EquationErrorData window =
      ExtractValidWindow(DatasetFromStates(sim.recording, sim.states, sim.accelerations), TorqueAlignment::kHeld);
  const ExtendedRegressionResult r =
      SolveExtendedRegression(window, ModelStructure{}, Parameters::kDefaultFrictionVelocity, 1e12, {}, 500.0);
  EXPECT_EQ(r.status.code, StatusCode::kInvalidData);
}

// The paper's gyroscope under a 16-bit encoder (9.6e-5 rad steps) at 3 kHz: the
// accelerations of the record's own differentiator are noise-dominated, so the unfiltered
// regression's Jy and Jz collapse toward zero (and the gains with them); prefiltered at
// 0.003 of the sampling rate (9 Hz) every value comes back.
TEST(ExtendedRegressionTest, APrefilterRemovesTheBiasOfNoisyAccelerations) {
  testing::ActuatorStandIn stand_in;
  stand_in.tau1_gain = 0.68;
  stand_in.tau2_gain = 1.21;
  stand_in.tau1_limit_share = 0.88;
  stand_in.tau2_limit_share = 0.44;
  stand_in.seed = 7;
  const HardwareRecordOptions o = testing::ActuatorStandInOptions(stand_in);
  const HardwareRecord record = Generate(o);
  const DifferentiatedDataset data = DifferentiateRecording(record.recording, DefaultIdentifyDifferentiatorOptions());
  const EquationErrorData window = ExtractValidWindow(data, TorqueAlignment::kAutomatic);
  const std::map<std::string, double> known{{"h", o.parameters.h}};
  const ModelStructure structure = StructureOf({ModelExtension::kGain, ModelExtension::kSaturation});
  const double fs = o.sampling.rate_hz;

  const ExtendedRegressionResult raw =
      SolveExtendedRegression(window, structure, Parameters::kDefaultFrictionVelocity, 1e12, known);
  ASSERT_TRUE(raw.status.usable()) << raw.status.ToString();
  EXPECT_GT(RelativeError(raw.parameters.Jy, o.parameters.Jy), 0.5) << "Jy " << raw.parameters.Jy;

  const ExtendedRegressionResult r =
      SolveExtendedRegression(window, structure, Parameters::kDefaultFrictionVelocity, 1e12, known, 0.003 * fs);
  ASSERT_TRUE(r.status.usable()) << r.status.ToString();
  const Parameters& p = r.parameters;
  EXPECT_LT(RelativeError(p.Jy, o.parameters.Jy), 0.05) << "Jy " << p.Jy;
  EXPECT_LT(RelativeError(p.Jz, o.parameters.Jz), 0.05) << "Jz " << p.Jz;
  ASSERT_TRUE(p.tau1_gain && p.tau2_gain && p.tau1_limit && p.tau2_limit);
  EXPECT_LT(RelativeError(*p.tau1_gain, o.actuator.tau1_gain), 0.01) << *p.tau1_gain;
  EXPECT_LT(RelativeError(*p.tau2_gain, o.actuator.tau2_gain), 0.01) << *p.tau2_gain;
  EXPECT_LT(RelativeError(*p.tau1_limit, o.actuator.tau1_limit), 0.02) << *p.tau1_limit;
  EXPECT_LT(RelativeError(*p.tau2_limit, o.actuator.tau2_limit), 0.02) << *p.tau2_limit;

  // The start candidates: the unfiltered estimate first, the prefiltered ones after.
  const std::vector<Parameters> starts =
      ExtendedRegressionStarts(window, structure, Parameters::kDefaultFrictionVelocity, known);
  ASSERT_EQ(starts.size(), std::size(kStartPrefilterFractions));
  EXPECT_EQ(starts.front().Jy, raw.parameters.Jy);
}

}  // namespace
}  // namespace hosmid
