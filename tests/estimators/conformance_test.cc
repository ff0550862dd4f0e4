// The conformance suite: every registered estimator (the production registry's names,
// so a new registry row joins automatically, and the toy estimator of docs/estimators.md)
// on reference problems that know their truth.
//   - recovers the truth on noiseless data to its tolerance (table below);
//   - reports a failure status, never garbage numbers, on unexcited and non-finite data;
//   - fills the common Summary fields and lists its stages, the last one its result;
//   - uses a chained start estimate as its row declares, or provably ignores it.
// A registered name without a row in the table fails every test here.
// The reference datasets carry the simulator's true derivatives, so the figures are the
// estimators' own (the differentiator's error is exercised in tests/experiments/).

#include <cctype>
#include <cmath>
#include <map>
#include <ostream>
#include <span>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "estimators/equation_error_details.h"
#include "estimators/registry.h"
#include "tests/support/estimator_reference_problems.h"
#include "tests/support/registry_with_toy.h"

namespace hosmid {
namespace {

// What Estimate(data, start) does with `start`.
enum class StartUse {
  kIgnored,  // the estimate is, bit for bit, the one without a start
  // Newton–Raphson on Eq. 31 starts from the start's Jy, Jz (details
  // newton_initial_Jy/Jz); h, Jy, Jz come from the joint regression by default, so the
  // estimate is, bit for bit, the one without a start.
  kNewtonRaphson,
  kFit,  // the fit starts from it: the first stage, "start", is the start estimate
};

struct Expectation {
  // Worst relative parameter error allowed on noiseless reference data. eq9 solves from
  // four samples, eq11 has no structural zeros and drops cos θ (Eq. 7), and so does the
  // toy: they carry the small-angle linearization error into the small k's.
  double noiseless_tolerance;
  StartUse start;
};

// One row per registered estimator: a new one fails the suite until it has its row.
const Expectation* FindExpectation(const std::string& name) {
  static const std::map<std::string, Expectation> kExpectations = {
      {"eq9", {3e-2, StartUse::kNewtonRaphson}},
      {"eq11", {2e-3, StartUse::kNewtonRaphson}},
      {"separated", {1e-9, StartUse::kNewtonRaphson}},
      {"joint", {1e-9, StartUse::kIgnored}},
      {"output-error", {1e-6, StartUse::kFit}},
      {"toy-linear", {2e-3, StartUse::kIgnored}},
  };
  const auto it = kExpectations.find(name);
  return it == kExpectations.end() ? nullptr : &it->second;
}

// A registered estimator: its registry and name.
struct Registered {
  const EstimatorRegistry* registry;
  std::string name;
};
void PrintTo(const Registered& r, std::ostream* os) { *os << r.name; }

class EstimatorConformanceTest : public ::testing::TestWithParam<Registered> {
 protected:
  void SetUp() override {
    expectation_ = FindExpectation(GetParam().name);
    ASSERT_NE(expectation_, nullptr)
        << "'" << GetParam().name << "' is registered but has no row in kExpectations "
        << "(tests/estimators/conformance_test.cc): add its noiseless tolerance and start use";
    estimator_ = GetParam().registry->Make(GetParam().name);
  }
  const std::string& name() const { return GetParam().name; }

  const Expectation* expectation_ = nullptr;
  std::unique_ptr<Estimator> estimator_;
};

void ExpectRecovers(const Summary& s, const testing::ReferenceProblem& problem, double tolerance) {
  ASSERT_TRUE(s.IsUsable()) << problem.name << ": " << s.BriefReport();
  EXPECT_LE(testing::WorstRelativeError(s.estimate.parameters, problem.truth), tolerance)
      << problem.name << ": " << testing::RelativeErrors(s.estimate.parameters, problem.truth);
}

TEST_P(EstimatorConformanceTest, RecoversThePaperGyroscopeOnNoiselessData) {
  const testing::ReferenceProblem& problem = testing::PaperMultisine();
  ExpectRecovers(estimator_->Estimate(problem.data), problem, expectation_->noiseless_tolerance);
}

TEST_P(EstimatorConformanceTest, RecoversAnotherGyroscopeStartedInMotion) {
  const testing::ReferenceProblem& problem = testing::OtherGyroscopePulses();
  ExpectRecovers(estimator_->Estimate(problem.data), problem, expectation_->noiseless_tolerance);
}

TEST_P(EstimatorConformanceTest, UsesAChainedStartEstimateAsDeclared) {
  const testing::ReferenceProblem& problem = testing::PaperMultisine();
  hosmid::Estimate start;
  start.parameters = FromVector(ToVector(problem.truth) * 1.1);
  const Summary with = estimator_->Estimate(problem.data, &start);
  ExpectRecovers(with, problem, expectation_->noiseless_tolerance);
  if (expectation_->start == StartUse::kFit) {
    ASSERT_FALSE(with.stages.empty());
    EXPECT_EQ(with.stages.front().first, "start");
    EXPECT_EQ(ToVector(with.stages.front().second.parameters), ToVector(start.parameters));
    return;
  }
  const Summary without = estimator_->Estimate(problem.data);
  ASSERT_TRUE(without.IsUsable()) << without.BriefReport();
  EXPECT_EQ(ToVector(with.estimate.parameters), ToVector(without.estimate.parameters))
      << "with the start: " << with.BriefReport() << "\nwithout: " << without.BriefReport();
  if (expectation_->start == StartUse::kNewtonRaphson) {
    const EquationErrorDetails* a = with.Details<EquationErrorDetails>();
    const EquationErrorDetails* b = without.Details<EquationErrorDetails>();
    ASSERT_TRUE(a != nullptr && b != nullptr && a->newton_initial_Jy && a->newton_initial_Jz && b->newton_initial_Jy);
    EXPECT_EQ(*a->newton_initial_Jy, start.parameters.Jy);
    EXPECT_EQ(*a->newton_initial_Jz, start.parameters.Jz);
    EXPECT_NE(*b->newton_initial_Jy, start.parameters.Jy);
  } else {
    EXPECT_EQ(with.stages.size(), without.stages.size());
    // The same figures (the details of whatever type the strategy reports).
    std::map<std::string, double> figures_with, figures_without;
    with.details.VisitFigures([&](std::string_view k, double v) { figures_with[std::string(k)] = v; });
    without.details.VisitFigures([&](std::string_view k, double v) { figures_without[std::string(k)] = v; });
    for (auto* figures : {&figures_with, &figures_without}) {
      for (const char* timing : {"solver_time_s", "covariance_time_s", "start_estimator_wall_time_s"}) figures->erase(timing);
    }
    EXPECT_EQ(figures_with, figures_without);
  }
}

TEST_P(EstimatorConformanceTest, FillsTheCommonSummaryFields) {
  const Summary s = estimator_->Estimate(testing::PaperMultisine().data);
  EXPECT_EQ(s.estimator, name());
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
  EXPECT_NE(s.status, StatusCode::kSuccess) << what;
  EXPECT_NE(s.status, StatusCode::kNotConverged) << what;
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
  EXPECT_EQ(s.status, StatusCode::kInvalidData) << s.BriefReport();
  EXPECT_FALSE(s.IsUsable());
  d = testing::PaperMultisine().data;
  d.torque[d.valid_begin + 7][0] = std::numeric_limits<double>::infinity();
  s = estimator_->Estimate(d);
  EXPECT_EQ(s.status, StatusCode::kInvalidData) << s.BriefReport();
}

TEST_P(EstimatorConformanceTest, TooFewSamplesIsInvalidData) {
  DifferentiatedDataset d = testing::PaperMultisine().data;
  d.valid_begin = d.valid_end - 3;
  const Summary s = estimator_->Estimate(d);
  EXPECT_FALSE(s.IsUsable()) << s.BriefReport();
  EXPECT_EQ(s.status, StatusCode::kInvalidData) << s.BriefReport();
}

// Several records of one gyroscope (estimators/estimator.h): a strategy that takes them
// recovers the gyroscope from the two records together; one that cannot refuses them with
// kInvalidData naming why. No record at all is invalid data.
TEST_P(EstimatorConformanceTest, UsesOrRefusesSeveralRecords) {
  const testing::ReferenceProblem& problem = testing::PaperMultisine();
  std::vector<DifferentiatedDataset> two = {problem.data, problem.data};
  two[0].log = "a";
  two[1].log = "b";
  const Summary s = estimator_->Estimate(two);
  if (estimator_->traits().several_records) {
    ExpectRecovers(s, problem, expectation_->noiseless_tolerance);
  } else {
    EXPECT_EQ(s.status, StatusCode::kInvalidData) << s.BriefReport();
    EXPECT_NE(s.message.find("cannot use 2 records"), std::string::npos) << s.message;
  }
  const Summary none = estimator_->Estimate(std::span<const DifferentiatedDataset>());
  EXPECT_EQ(none.status, StatusCode::kInvalidData);
  EXPECT_EQ(none.message, "no record given");
}

std::vector<Registered> Production() {
  std::vector<Registered> all;
  for (const std::string& name : ProductionRegistry().Names()) all.push_back({&ProductionRegistry(), name});
  return all;
}

std::string TestName(const ::testing::TestParamInfo<Registered>& param_info) {
  std::string name = param_info.param.name;
  for (char& c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  }
  return name;
}

INSTANTIATE_TEST_SUITE_P(AllRegistered, EstimatorConformanceTest, ::testing::ValuesIn(Production()),
                         TestName);

// The toy of docs/estimators.md, from the production rows plus the page's one row.
INSTANTIATE_TEST_SUITE_P(DocsToyEstimator, EstimatorConformanceTest,
                         ::testing::Values(Registered{&testing::RegistryWithToyEstimator(),
                                                      testing::kToyEstimatorName}),
                         TestName);

}  // namespace
}  // namespace hosmid
