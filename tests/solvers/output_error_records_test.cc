// FitOutputError over several FitRecords (solvers/output_error_fit.h): records of one
// gyroscope with different rates, lengths, start times, initial states and sensor offsets,
// fitted together — shared parameters recovered within the joint Cramér–Rao bound, each
// record's own x(t_0) and offsets, and standard errors at or below each record's alone;
// one record is the single-record fit; samples [begin, end) of a record fit as a record.

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/excitation.h"
#include "core/parameters.h"
#include "solvers/output_error_fit.h"
#include "solvers/simulator.h"

namespace hosmid {
namespace {

struct RecordSpec {
  double duration_s, rate_hz, start_s;
  State4d x0;
  double theta_offset, psi_offset;
  unsigned seed;
};

OutputErrorData Simulated(const RecordSpec& s, double sigma) {
  Parameters p = Parameters::Paper();
  p.theta_offset = s.theta_offset;
  p.psi_offset = s.psi_offset;
  SimulationOptions o;
  o.initial_state = s.x0;
  o.noise_sigma_rad = sigma;
  o.seed = s.seed;
  return OutputErrorDataOf(Simulate(p, MultisineExcitation(UniformTimeGrid(s.duration_s, s.rate_hz, s.start_s)), o).recording);
}

Parameters Perturbed() {
  Parameters p = Parameters::Paper();
  p.h *= 1.01;
  p.Jy *= 0.98;
  p.Jz *= 1.02;
  p.k1 *= 1.05;
  p.k2 *= 0.95;
  p.k3 *= 1.03;
  p.k4 *= 0.97;
  return p;
}

class OutputErrorJointTest : public ::testing::Test {
 protected:
  static constexpr double kSigma = 1e-6;
  const std::vector<RecordSpec> specs = {
      {4.0, 3000.0, 0.0, State4d::Zero(), 2e-3, -1.5e-3, 11},
      {3.0, 2000.0, 5.0, (State4d() << 1e-3, 0.0, -5e-4, 0.01).finished(), -1e-3, 5e-4, 12}};
};

TEST_F(OutputErrorJointTest, SharedParametersWithinTheJointBoundAndTighterThanEitherRecord) {
  std::vector<OutputErrorData> data;
  for (const RecordSpec& s : specs) data.push_back(Simulated(s, kSigma));
  OutputErrorFitOptions options;
  options.extensions = ModelStructure::Parse("offsets");
  std::vector<FitRecord> records(2);
  for (std::size_t r = 0; r < 2; ++r) {
    records[r].data = &data[r];
    records[r].log = static_cast<int>(r);  // two logs: two offset pairs
    records[r].weight = 1.0 / kSigma;      // start: at rest, offsets 0
    records[r].theta_offset = records[r].psi_offset = 0.0;
  }
  const OutputErrorFitResult joint = FitOutputError(records, Perturbed(), options);
  ASSERT_TRUE(joint.status.usable()) << joint.status.message;
  ASSERT_TRUE(joint.standard_errors && joint.crlb_standard_deviations) << joint.covariance_message;
  EXPECT_NEAR(joint.noise_sigma_rad, 1.0, 0.05);  // the weights are the true σ
  const ParameterVector truth = ToVector(Parameters::Paper());
  const ParameterVector estimate = ToVector(joint.parameters);
  for (int i = 0; i < 7; ++i) {
    EXPECT_LT(std::abs(estimate[i] - truth[i]), 4.0 * (*joint.crlb_standard_deviations)[i])
        << kParameterNames[i] << " " << estimate[i];
  }
  // Each record's own offsets and x(t_0).
  for (std::size_t r = 0; r < 2; ++r) {
    // The measured start θ(t_0) + offset is pinned by the first samples; the split between
    // the two only by the springs (the offset's own standard error is ~3e-6 rad here).
    const FitRecordResult& own = joint.records[r];
    EXPECT_NEAR(own.initial_state[0] + own.theta_offset, specs[r].x0[0] + specs[r].theta_offset, 2e-6) << r;
    EXPECT_NEAR(own.initial_state[2] + own.psi_offset, specs[r].x0[2] + specs[r].psi_offset, 2e-6) << r;
    EXPECT_NEAR(own.theta_offset, specs[r].theta_offset, 3e-5) << r;
    EXPECT_NEAR(own.psi_offset, specs[r].psi_offset, 3e-5) << r;
    EXPECT_NEAR(joint.records[r].initial_state[3], specs[r].x0[3], 1e-3) << r;
    EXPECT_NEAR(joint.records[r].residual_rms_rad, kSigma, 0.05 * kSigma) << r;
  }
  // The joint standard errors are at or below each record's alone (same model, same σ).
  for (std::size_t r = 0; r < 2; ++r) {
    Parameters start = Perturbed();
    start.theta_offset = 0.0;
    start.psi_offset = 0.0;
    const OutputErrorFitResult alone = FitOutputError(data[r], start, State4d::Zero(), options);
    ASSERT_TRUE(alone.status.usable() && alone.standard_errors) << r;
    for (int i = 0; i < 7; ++i) {
      EXPECT_LE((*joint.standard_errors)[i], (*alone.standard_errors)[i]) << kParameterNames[i] << " " << r;
    }
  }
}

// The single-record fit is the fit over records with one record, and its estimate and
// standard errors do not depend on the record's weight (a common scale of all residuals
// changes neither the optimum nor the σ̂-whitened covariance).
TEST_F(OutputErrorJointTest, OneRecordIsTheSingleRecordFit) {
  const OutputErrorData data = Simulated(specs[0], kSigma);
  std::vector<FitRecord> records(1);
  records[0].data = &data;
  records[0].weight = 1.0 / kSigma;
  const OutputErrorFitResult weighted = FitOutputError(records, Perturbed());
  const OutputErrorFitResult alone = FitOutputError(data, Perturbed(), State4d::Zero());
  ASSERT_TRUE(weighted.status.usable() && alone.status.usable());
  ASSERT_EQ(alone.records.size(), 1u);
  EXPECT_EQ(alone.records[0].initial_state, alone.initial_state);
  EXPECT_DOUBLE_EQ(alone.records[0].residual_rms_rad, alone.residual_rms_rad);
  const ParameterVector a = ToVector(weighted.parameters), b = ToVector(alone.parameters);
  for (int i = 0; i < 7; ++i) {
    EXPECT_NEAR(a[i], b[i], 1e-3 * (*alone.standard_errors)[i]) << kParameterNames[i];
    EXPECT_NEAR((*weighted.standard_errors)[i], (*alone.standard_errors)[i], 1e-3 * (*alone.standard_errors)[i])
        << kParameterNames[i];
  }
}

// A record's samples [begin, end) fit as the record of those samples alone.
TEST_F(OutputErrorJointTest, ARangeOfARecordIsThatRecord) {
  const OutputErrorData data = Simulated(specs[0], kSigma);
  const std::size_t begin = 1500, end = 9000;
  OutputErrorData piece;
  piece.t.assign(data.t.begin() + begin, data.t.begin() + end);
  piece.torque.assign(data.torque.begin() + begin, data.torque.begin() + end);
  piece.theta_measured.assign(data.theta_measured.begin() + begin, data.theta_measured.begin() + end);
  piece.psi_measured.assign(data.psi_measured.begin() + begin, data.psi_measured.begin() + end);
  FitRecord range;
  range.data = &data;
  range.begin = begin;
  range.end = end;
  const OutputErrorFitResult a = FitOutputError(std::span<const FitRecord>(&range, 1), Perturbed());
  const OutputErrorFitResult b = FitOutputError(piece, Perturbed(), State4d::Zero());
  ASSERT_TRUE(a.status.usable() && b.status.usable());
  EXPECT_EQ(ToVector(a.parameters), ToVector(b.parameters));
  EXPECT_EQ(a.initial_state, b.initial_state);
  EXPECT_EQ(a.residual_count, b.residual_count);
}

TEST_F(OutputErrorJointTest, RejectsBadRecords) {
  EXPECT_THROW(FitOutputError(std::span<const FitRecord>(), Parameters::Paper()), std::invalid_argument);
  const OutputErrorData data = Simulated(specs[0], kSigma);
  std::vector<FitRecord> records(1);
  records[0].data = &data;
  records[0].weight = 0.0;
  EXPECT_THROW(FitOutputError(records, Parameters::Paper()), std::invalid_argument);
  records[0].weight = 1.0;
  records[0].log = 1;  // logs are numbered from 0 in order
  EXPECT_THROW(FitOutputError(records, Parameters::Paper()), std::invalid_argument);
  records[0].log = 0;
  records[0].begin = data.size() - 1;  // one sample
  EXPECT_THROW(FitOutputError(records, Parameters::Paper()), std::invalid_argument);
  records[0].begin = 0;
  records[0].data = nullptr;
  EXPECT_THROW(FitOutputError(records, Parameters::Paper()), std::invalid_argument);
}

}  // namespace
}  // namespace hosmid
