// Several records of one gyroscope identified together (estimators/multi_record.h): the
// joint estimate of records with friction and actuator lag at different rates, start
// times and initial states, and a record of another gyroscope named as disagreeing.

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/differentiate_recording.h"
#include "core/excitation.h"
#include "core/outlier_screening.h"
#include "estimators/differentiator_request.h"
#include "estimators/estimator_options.h"
#include "estimators/multi_record.h"
#include "solvers/simulator.h"
#include "tests/support/extended_gyroscope.h"

namespace hosmid {
namespace {

DifferentiatedDataset Record(const Parameters& p, double duration_s, double rate_hz, double start_s,
                             const State4d& x0, std::uint64_t seed) {
  SimulationOptions so;
  so.noise_sigma_rad = 1e-6;
  so.seed = seed;
  so.initial_state = x0;
  const Recording r =
      Simulate(p, MultisineExcitation(UniformTimeGrid(duration_s, rate_hz, start_s)), so).recording;
  return DifferentiateScreened(r, DefaultIdentifyDifferentiatorOptions(), nullptr);
}

double StandardError(const Estimate& e, const std::string& name) {
  for (int i = 0; i < 7; ++i) {
    if (kParameterNames[i] == name) return (*e.standard_errors)[i];
  }
  return e.extension_standard_errors.at(name);
}

double Crlb(const Estimate& e, const std::string& name) {
  for (int i = 0; i < 7; ++i) {
    if (kParameterNames[i] == name) return (*e.crlb_standard_deviations)[i];
  }
  return e.extension_crlb.at(name);
}

TEST(MultiRecordTest, FrictionAndLagRecordsAtDifferentRatesTogether) {
  const Parameters truth = testing::ExtendedPaperGyroscope("friction,lag");
  const std::vector<DifferentiatedDataset> records = {
      Record(truth, 4.0, 3000.0, 0.0, State4d::Zero(), 31),
      Record(truth, 4.0, 2000.0, 2.0, (State4d() << 1e-3, 0.0, -5e-4, 0.01).finished(), 32)};
  const std::vector<std::string> names = {"a.csv", "b.csv"};
  EstimatorOptions options;
  options.output_error.model = "friction,lag";
  const JointEstimate joint = EstimateJointly(records, names, options);
  const Estimate& e = joint.summary.estimate;
  ASSERT_TRUE(joint.summary.IsUsable()) << joint.summary.BriefReport();
  ASSERT_TRUE(e.standard_errors && e.crlb_standard_deviations);
  EXPECT_EQ(joint.summary.model_extensions, (std::vector<std::string>{"friction", "lag"}));
  const std::vector<std::string> shared = {"h", "Jy", "Jz", "k1", "k2", "k3", "k4", "coulomb1", "coulomb2",
                                           "actuator_lag"};
  for (const std::string& name : shared) {
    const double want = *FindParameter(truth, name);
    const double got = *FindParameter(e.parameters, name);
    EXPECT_LT(std::abs(got - want), 4.0 * Crlb(e, name)) << name << " " << got << " vs " << want;
    for (const JointRecordReport& r : joint.records) {
      ASSERT_TRUE(r.own.IsUsable()) << r.input;
      EXPECT_LE(StandardError(e, name), StandardError(r.own.estimate, name)) << name << " vs " << r.input;
    }
  }
  ASSERT_EQ(joint.records.size(), 2u);
  for (const JointRecordReport& r : joint.records) {
    EXPECT_TRUE(r.agrees) << r.input << " " << r.worst_parameter << " " << r.worst_disagreement_std;
    EXPECT_TRUE(r.residual_tests.passed()) << r.input << " " << r.residual_tests.Line();
    EXPECT_NEAR(r.residual_rms_rad, 1e-6, 5e-8) << r.input;
  }
  EXPECT_NEAR(joint.records[1].initial_state[0], 1e-3, 1e-5);
}

TEST(MultiRecordTest, ARecordOfAnotherGyroscopeIsNamed) {
  Parameters other = Parameters::Paper();
  other.k2 *= 1.05;
  const std::vector<DifferentiatedDataset> records = {
      Record(Parameters::Paper(), 3.0, 3000.0, 0.0, State4d::Zero(), 41),
      Record(Parameters::Paper(), 3.0, 3000.0, 0.0, State4d::Zero(), 42),
      Record(other, 3.0, 3000.0, 0.0, State4d::Zero(), 43)};
  const std::vector<std::string> names = {"a.csv", "b.csv", "other.csv"};
  EstimatorOptions options;
  options.output_error.model = "nominal";
  const JointEstimate joint = EstimateJointly(records, names, options);
  ASSERT_TRUE(joint.summary.IsUsable()) << joint.summary.BriefReport();
  ASSERT_EQ(joint.records.size(), 3u);
  EXPECT_FALSE(joint.records[2].agrees);
  EXPECT_EQ(joint.records[2].worst_parameter, "k2");
  EXPECT_NE(joint.summary.message.find("other.csv (k2"), std::string::npos) << joint.summary.message;
  EXPECT_FALSE(joint.records[2].residual_tests.passed()) << joint.records[2].residual_tests.Line();
}

TEST(MultiRecordTest, NeedsTwoRecordsAndOneNameEach) {
  const std::vector<DifferentiatedDataset> one = {
      Record(Parameters::Paper(), 1.0, 1000.0, 0.0, State4d::Zero(), 1)};
  const std::vector<std::string> name = {"a"};
  EXPECT_THROW(EstimateJointly(one, name, EstimatorOptions{}), std::invalid_argument);
  const std::vector<DifferentiatedDataset> two = {one[0], one[0]};
  EXPECT_THROW(EstimateJointly(two, name, EstimatorOptions{}), std::invalid_argument);
}

}  // namespace
}  // namespace hosmid
