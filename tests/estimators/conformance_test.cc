// The conformance suite: every registered estimator (KnownEstimatorNames(), so a new
// registry row joins automatically) on reference problems that know their truth.
//   - recovers the truth on noiseless data to its tolerance (table below);
//   - reports a failure status, never garbage numbers, on unexcited and non-finite data;
//   - fills the common Summary fields and lists its stages, the last one its result;
//   - accepts a chained start estimate.
// The reference datasets carry the simulator's true derivatives, so the figures are the
// estimators' own (the differentiator's error is exercised in tests/experiments/).

#include <cctype>
#include <cmath>
#include <map>
#include <string>

#include <gtest/gtest.h>

#include "estimators/registry.h"
#include "tests/support/estimator_reference_problems.h"

namespace hosmid {
namespace {

// Worst relative parameter error allowed on noiseless reference data, per estimator.
// eq9 solves from four samples, eq11 has no structural zeros and drops cos θ (Eq. 7):
// both carry the small-angle linearization error into the small k's.
double NoiselessTolerance(const std::string& name) {
  static const std::map<std::string, double> kTolerance = {
      {"eq9", 3e-2}, {"eq11", 2e-3}, {"separated", 1e-9}, {"joint", 1e-9}, {"output-error", 1e-6},
  };
  const auto it = kTolerance.find(name);
  return it == kTolerance.end() ? 1e-2 : it->second;  // a new estimator: add its row
}

class EstimatorConformanceTest : public ::testing::TestWithParam<std::string> {
 protected:
  std::unique_ptr<Estimator> estimator_ = MakeEstimator(GetParam());
};

void ExpectRecovers(const Estimator& estimator, const testing::ReferenceProblem& problem,
                    double tolerance, const hosmid::Estimate* start = nullptr) {
  const Summary s = estimator.Estimate(problem.data, start);
  ASSERT_TRUE(s.IsUsable()) << problem.name << ": " << s.BriefReport();
  EXPECT_LE(testing::WorstRelativeError(s.estimate.parameters, problem.truth), tolerance)
      << problem.name << ": " << testing::RelativeErrors(s.estimate.parameters, problem.truth);
}

TEST_P(EstimatorConformanceTest, RecoversThePaperGyroscopeOnNoiselessData) {
  ExpectRecovers(*estimator_, testing::PaperMultisine(), NoiselessTolerance(GetParam()));
}

TEST_P(EstimatorConformanceTest, RecoversAnotherGyroscopeStartedInMotion) {
  ExpectRecovers(*estimator_, testing::OtherGyroscopePulses(), NoiselessTolerance(GetParam()));
}

TEST_P(EstimatorConformanceTest, AcceptsAChainedStartEstimate) {
  const testing::ReferenceProblem& problem = testing::PaperMultisine();
  hosmid::Estimate start;
  start.parameters = FromVector(ToVector(problem.truth) * 1.1);
  ExpectRecovers(*estimator_, problem, NoiselessTolerance(GetParam()), &start);
}

TEST_P(EstimatorConformanceTest, FillsTheCommonSummaryFields) {
  const Summary s = estimator_->Estimate(testing::PaperMultisine().data);
  EXPECT_EQ(s.estimator, GetParam());
  EXPECT_GE(s.wall_time_s, 0.0);
  EXPECT_GT(s.samples_used, 0u);
  ASSERT_FALSE(s.stages.empty());
  // Summary::stages lists every stage in order; the last is the final estimate.
  EXPECT_EQ(ToVector(s.stages.back().second.parameters), ToVector(s.estimate.parameters));
}

// A dataset of `size` samples at 3 kHz in which nothing moves.
DifferentiatedDataset Still(std::size_t size, double tau1, double tau2) {
  DifferentiatedDataset d;
  for (std::size_t k = 0; k < size; ++k) {
    d.t.push_back(static_cast<double>(k) / 3000.0);
    d.x.push_back(State4d::Zero());
    d.acceleration.push_back(Eigen::Vector2d::Zero());
    d.torque.emplace_back(tau1, tau2);
    d.theta_measured.push_back(0.0);
    d.psi_measured.push_back(0.0);
  }
  d.valid_end = size;
  d.differentiator = "none";
  return d;
}

void ExpectFailureStatus(const Summary& s, const std::string& what) {
  EXPECT_FALSE(s.IsUsable()) << what << ": " << s.BriefReport();
  EXPECT_NE(s.status, EstimatorStatus::kSuccess) << what;
  EXPECT_NE(s.status, EstimatorStatus::kNotConverged) << what;
  EXPECT_FALSE(s.message.empty()) << what;
}

TEST_P(EstimatorConformanceTest, ZeroTorqueAtRestIsAFailureStatus) {
  ExpectFailureStatus(estimator_->Estimate(Still(3000, 0.0, 0.0)), "zero torque, at rest");
}

TEST_P(EstimatorConformanceTest, TorqueWithoutMotionIsAFailureStatus) {
  // Inconsistent data (the gimbals locked): torques, but every angle and rate zero.
  ExpectFailureStatus(estimator_->Estimate(Still(3000, 1e-3, -2e-3)), "torque, no motion");
}

TEST_P(EstimatorConformanceTest, ZeroTorqueFreeMotionIsAFailureStatus) {
  // Free nutation from an initial rate: the motion fixes ratios, but without torque no
  // parameter scale is identifiable.
  const testing::ReferenceProblem& problem = testing::PaperMultisine();
  DifferentiatedDataset d = problem.data;
  for (Eigen::Vector2d& torque : d.torque) torque.setZero();
  ExpectFailureStatus(estimator_->Estimate(d), "zero torque, in motion");
}

TEST_P(EstimatorConformanceTest, NonFiniteDataIsInvalidData) {
  DifferentiatedDataset d = testing::PaperMultisine().data;
  d.x[d.valid_begin + 100][1] = std::numeric_limits<double>::quiet_NaN();
  Summary s = estimator_->Estimate(d);
  EXPECT_EQ(s.status, EstimatorStatus::kInvalidData) << s.BriefReport();
  EXPECT_FALSE(s.IsUsable());
  d = testing::PaperMultisine().data;
  d.torque[d.valid_begin + 7][0] = std::numeric_limits<double>::infinity();
  s = estimator_->Estimate(d);
  EXPECT_EQ(s.status, EstimatorStatus::kInvalidData) << s.BriefReport();
}

TEST_P(EstimatorConformanceTest, TooFewSamplesIsInvalidData) {
  DifferentiatedDataset d = testing::PaperMultisine().data;
  d.valid_begin = d.valid_end - 3;
  const Summary s = estimator_->Estimate(d);
  EXPECT_FALSE(s.IsUsable()) << s.BriefReport();
  EXPECT_EQ(s.status, EstimatorStatus::kInvalidData) << s.BriefReport();
}

INSTANTIATE_TEST_SUITE_P(AllRegistered, EstimatorConformanceTest,
                         ::testing::ValuesIn(KnownEstimatorNames()),
                         [](const ::testing::TestParamInfo<std::string>& param_info) {
                           std::string name = param_info.param;
                           for (char& c : name) {
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           }
                           return name;
                         });

}  // namespace
}  // namespace hosmid
