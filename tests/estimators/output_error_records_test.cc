// Several records of one gyroscope through the one interface (estimators/estimator.h:
// Estimate of a span; estimators/output_error_records.cc): the joint estimate of records
// with friction and actuator lag at different rates, start times and initial states, a
// record of another gyroscope named as disagreeing, and records of one log sharing its
// offsets.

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
#include "estimators/output_error.h"
#include "estimators/output_error_details.h"
#include "estimators/registry.h"
#include "solvers/simulator.h"
#include "tests/support/extended_gyroscope.h"

namespace hosmid {
namespace {

DifferentiatedDataset Record(const Parameters& p, double duration_s, double rate_hz, double start_s,
                             const State4d& x0, std::uint64_t seed, const std::string& log = "") {
  SimulationOptions so;
  so.noise_sigma_rad = 1e-6;
  so.seed = seed;
  so.initial_state = x0;
  const Recording r =
      Simulate(p, MultisineExcitation(UniformTimeGrid(duration_s, rate_hz, start_s)), so).recording;
  DifferentiatedDataset d = DifferentiateScreened(r, DefaultIdentifyDifferentiatorOptions(), nullptr);
  d.log = log;
  return d;
}

// The output-error estimate of `records` with these options, and its details.
Summary EstimateTogether(const std::vector<DifferentiatedDataset>& records, const EstimatorOptions& options) {
  return MakeEstimator("output-error", options)->Estimate(records);
}

const OutputErrorDetails& DetailsOf(const Summary& s) {
  const OutputErrorDetails* d = s.Details<OutputErrorDetails>();
  EXPECT_NE(d, nullptr);
  static const OutputErrorDetails kNone;
  return d != nullptr ? *d : kNone;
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
  EstimatorOptions options;
  options.output_error.model = "friction,lag";
  const Summary joint = EstimateTogether(records, options);
  const OutputErrorDetails& details = DetailsOf(joint);
  const Estimate& e = joint.estimate;
  ASSERT_TRUE(joint.IsUsable()) << joint.BriefReport();
  ASSERT_TRUE(e.standard_errors && e.crlb_standard_deviations);
  EXPECT_EQ(joint.model_extensions, (std::vector<std::string>{"friction", "lag"}));
  const std::vector<std::string> shared = {"h", "Jy", "Jz", "k1", "k2", "k3", "k4", "coulomb1", "coulomb2",
                                           "actuator_lag"};
  for (const std::string& name : shared) {
    const double want = *FindParameter(truth, name);
    const double got = *FindParameter(e.parameters, name);
    EXPECT_LT(std::abs(got - want), 4.0 * Crlb(e, name)) << name << " " << got << " vs " << want;
    for (const RecordReport& r : details.records) {
      ASSERT_TRUE(r.own.IsUsable()) << r.input;
      EXPECT_LE(StandardError(e, name), StandardError(r.own.estimate, name)) << name << " vs " << r.input;
    }
  }
  ASSERT_EQ(details.records.size(), 2u);
  EXPECT_EQ(details.records[0].input, "record 1");
  for (const RecordReport& r : details.records) {
    EXPECT_TRUE(r.agrees) << r.input << " " << r.worst_parameter << " " << r.worst_disagreement_std;
    EXPECT_TRUE(r.residual_tests.passed()) << r.input << " " << r.residual_tests.Line();
    EXPECT_NEAR(r.residual_rms_rad, 1e-6, 5e-8) << r.input;
  }
  EXPECT_NEAR(details.records[1].initial_state[0], 1e-3, 1e-5);
}

TEST(MultiRecordTest, ARecordOfAnotherGyroscopeIsNamed) {
  Parameters other = Parameters::Paper();
  other.k2 *= 1.05;
  const std::vector<DifferentiatedDataset> records = {
      Record(Parameters::Paper(), 3.0, 3000.0, 0.0, State4d::Zero(), 41, "a.csv"),
      Record(Parameters::Paper(), 3.0, 3000.0, 0.0, State4d::Zero(), 42, "b.csv"),
      Record(other, 3.0, 3000.0, 0.0, State4d::Zero(), 43, "other.csv")};
  EstimatorOptions options;
  options.output_error.model = "nominal";
  const Summary joint = EstimateTogether(records, options);
  const OutputErrorDetails& details = DetailsOf(joint);
  ASSERT_TRUE(joint.IsUsable()) << joint.BriefReport();
  ASSERT_EQ(details.records.size(), 3u);
  EXPECT_FALSE(details.records[2].agrees);
  EXPECT_EQ(details.records[2].worst_parameter, "k2");
  EXPECT_NE(joint.message.find("other.csv (k2"), std::string::npos) << joint.message;
  EXPECT_FALSE(details.records[2].residual_tests.passed()) << details.records[2].residual_tests.Line();
}

// Two pieces of one log (as a log split at a gap) share its sensor offsets: one offset
// pair, within 4 CRLB std of the truth; the same pieces as two logs get one pair each.
TEST(MultiRecordTest, PiecesOfOneLogShareItsOffsets) {
  const Parameters truth = testing::ExtendedPaperGyroscope("offsets");
  std::vector<DifferentiatedDataset> records = {
      Record(truth, 3.0, 3000.0, 0.0, State4d::Zero(), 51, "log.csv"),
      Record(truth, 3.0, 3000.0, 4.0, (State4d() << 2e-4, 0.0, -1e-4, 0.0).finished(), 52, "log.csv")};
  EstimatorOptions options;
  options.output_error.model = "offsets";
  const Summary shared = EstimateTogether(records, options);
  ASSERT_TRUE(shared.IsUsable()) << shared.BriefReport();
  const OutputErrorDetails& one = DetailsOf(shared);
  ASSERT_EQ(one.records.size(), 2u);
  EXPECT_EQ(one.records[0].theta_offset, one.records[1].theta_offset);
  EXPECT_EQ(one.records[0].psi_offset, one.records[1].psi_offset);
  EXPECT_LT(std::abs(*shared.estimate.parameters.theta_offset - *truth.theta_offset),
            4.0 * shared.estimate.extension_crlb.at("theta_offset"));
  // Free offsets per record: they differ (by the noise), and their joint fit has two
  // more unknowns.
  records[1].log = "other.csv";
  const Summary apart = EstimateTogether(records, options);
  ASSERT_TRUE(apart.IsUsable()) << apart.BriefReport();
  const OutputErrorDetails& two = DetailsOf(apart);
  EXPECT_NE(two.records[0].theta_offset, two.records[1].theta_offset);
  EXPECT_EQ(two.free_unknowns, one.free_unknowns + 2);
}

// The equation-error strategies stack the rows of several records: a record given twice
// gives its own estimate again (the same normal equations, doubled).
TEST(MultiRecordTest, EquationErrorStrategiesStackTheRows) {
  const DifferentiatedDataset record = Record(Parameters::Paper(), 4.0, 3000.0, 0.0, State4d::Zero(), 71, "a");
  const std::vector<DifferentiatedDataset> twice = {record, record};
  for (const std::string& name : KnownEstimatorNames()) {
    const std::unique_ptr<Estimator> estimator = MakeEstimator(name);
    if (estimator->traits().refines_start || !estimator->traits().several_records) continue;
    const Summary one = estimator->Estimate(record);
    const Summary two = estimator->Estimate(twice);
    ASSERT_TRUE(one.IsUsable() && two.IsUsable()) << name << ": " << one.BriefReport() << " / " << two.BriefReport();
    EXPECT_EQ(two.samples_used, 2 * one.samples_used) << name;
    const ParameterVector a = ToVector(one.estimate.parameters), b = ToVector(two.estimate.parameters);
    for (int i = 0; i < 7; ++i) EXPECT_NEAR(b[i], a[i], 1e-8 * std::abs(a[i])) << name << " " << kParameterNames[i];
  }
}

}  // namespace
}  // namespace hosmid
