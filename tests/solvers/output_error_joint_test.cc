// FitOutputErrorJoint (solvers/output_error_fit.h): several records of one gyroscope with
// different rates, lengths, start times, initial states and sensor offsets, fitted
// together — shared parameters recovered within the joint Cramér–Rao bound, each
// record's own x(t_0) and offsets, and standard errors at or below each record's alone.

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

OutputErrorData FromRecording(const Recording& r) {
  OutputErrorData d;
  d.t = r.t;
  d.theta_measured = r.theta;
  d.psi_measured = r.psi;
  d.torque.resize(r.size());
  for (std::size_t k = 0; k < r.size(); ++k) d.torque[k] = {r.tau1[k], r.tau2[k]};
  return d;
}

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
  return FromRecording(Simulate(p, MultisineExcitation(UniformTimeGrid(s.duration_s, s.rate_hz, s.start_s)), o).recording);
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
  std::vector<JointFitRecord> records(2);
  for (std::size_t r = 0; r < 2; ++r) {
    records[r].data = &data[r];
    records[r].noise_sigma_rad = kSigma;  // start: at rest, offsets 0
  }
  const JointOutputErrorFitResult joint = FitOutputErrorJoint(records, Perturbed(), options);
  ASSERT_TRUE(joint.fit.status.usable()) << joint.fit.status.message;
  ASSERT_TRUE(joint.fit.standard_errors && joint.fit.crlb_standard_deviations) << joint.fit.covariance_message;
  EXPECT_NEAR(joint.fit.noise_sigma_rad, 1.0, 0.05);  // the weights are the true σ
  const ParameterVector truth = ToVector(Parameters::Paper());
  const ParameterVector estimate = ToVector(joint.fit.parameters);
  for (int i = 0; i < 7; ++i) {
    EXPECT_LT(std::abs(estimate[i] - truth[i]), 4.0 * (*joint.fit.crlb_standard_deviations)[i])
        << kParameterNames[i] << " " << estimate[i];
  }
  // Each record's own offsets and x(t_0).
  for (std::size_t r = 0; r < 2; ++r) {
    // The measured start θ(t_0) + offset is pinned by the first samples; the split between
    // the two only by the springs (the offset's own standard error is ~3e-6 rad here).
    const JointFitRecordResult& own = joint.records[r];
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
      EXPECT_LE((*joint.fit.standard_errors)[i], (*alone.standard_errors)[i]) << kParameterNames[i] << " " << r;
    }
  }
}

TEST_F(OutputErrorJointTest, OneRecordIsTheSingleRecordFit) {
  const OutputErrorData data = Simulated(specs[0], kSigma);
  std::vector<JointFitRecord> records(1);
  records[0].data = &data;
  records[0].noise_sigma_rad = kSigma;
  const JointOutputErrorFitResult joint = FitOutputErrorJoint(records, Perturbed());
  const OutputErrorFitResult alone = FitOutputError(data, Perturbed(), State4d::Zero());
  ASSERT_TRUE(joint.fit.status.usable() && alone.status.usable());
  const ParameterVector a = ToVector(joint.fit.parameters), b = ToVector(alone.parameters);
  for (int i = 0; i < 7; ++i) {
    EXPECT_NEAR(a[i], b[i], 1e-3 * (*alone.standard_errors)[i]) << kParameterNames[i];
    EXPECT_NEAR((*joint.fit.standard_errors)[i], (*alone.standard_errors)[i], 1e-3 * (*alone.standard_errors)[i])
        << kParameterNames[i];
  }
}

TEST_F(OutputErrorJointTest, RejectsBadRecords) {
  EXPECT_THROW(FitOutputErrorJoint({}, Parameters::Paper()), std::invalid_argument);
  const OutputErrorData data = Simulated(specs[0], kSigma);
  std::vector<JointFitRecord> records(1);
  records[0].data = &data;
  records[0].noise_sigma_rad = 0.0;
  EXPECT_THROW(FitOutputErrorJoint(records, Parameters::Paper()), std::invalid_argument);
  records[0].noise_sigma_rad = kSigma;
  records[0].data = nullptr;
  EXPECT_THROW(FitOutputErrorJoint(records, Parameters::Paper()), std::invalid_argument);
}

}  // namespace
}  // namespace hosmid
