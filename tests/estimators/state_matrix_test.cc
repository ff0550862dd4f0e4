// Eqs. 9 and 11 on exact linear data (Eq. 7 simulated exactly).

#include "estimators/state_matrix.h"

#include <set>

#include <gtest/gtest.h>

#include "core/dynamics.h"
#include "core/excitation.h"
#include "tests/support/estimator_reference_problems.h"

namespace hosmid {
namespace {

::testing::AssertionResult MatricesNear(const Eigen::Matrix4d& actual, const Eigen::Matrix4d& expected,
                                        double relative_tolerance) {
  const double scale = expected.cwiseAbs().maxCoeff();
  if (((actual - expected).cwiseAbs().array() <= relative_tolerance * scale).all()) {
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure() << "\nactual:\n" << actual << "\nexpected:\n" << expected
                                       << "\n";
}

const EquationErrorData& LinearWindow() {
  static const EquationErrorData window = [] {
    const TorqueProfile u = PulseExcitation(UniformTimeGrid(3.0, 3000.0));
    return ExtractValidWindow(testing::LinearModelDataset(Parameters::Paper(), u,
                                                          Eigen::Vector4d(2e-3, 0.01, -1e-3, 0.0)));
  }();
  return window;
}

TEST(StateMatrixTest, Eq11RecoversAOnExactLinearData) {
  const Parameters p = Parameters::Paper();
  const LinearModel truth = Linearize(p);
  const StateMatrixSolution s = SolveStateMatrixPseudoInverse(LinearWindow(), truth.B, 1e10);
  ASSERT_TRUE(s.well_conditioned) << s.condition_number;
  EXPECT_TRUE(MatricesNear(s.A, truth.A, 1e-9));
  // The small entries too, relative to their own size: k's come out to 1e-7.
  const Parameters q = ParametersFromStateMatrix(s.A, p.h, p.Jy, p.Jz);
  EXPECT_LT(testing::WorstRelativeError(q, p), 1e-7) << testing::RelativeErrors(q, p);
  EXPECT_GT(s.condition_number_unscaled, s.condition_number);  // units inflate it
}

TEST(StateMatrixTest, Eq9RecoversAFromFourWellChosenSamples) {
  const Parameters p = Parameters::Paper();
  const LinearModel truth = Linearize(p);
  const std::array<Eigen::Index, 4> samples = SelectWellConditionedSamples(LinearWindow());
  EXPECT_EQ(std::set<Eigen::Index>(samples.begin(), samples.end()).size(), 4u);
  const StateMatrixSolution s = SolveStateMatrixExact(LinearWindow(), truth.B, samples, 1e8);
  ASSERT_TRUE(s.well_conditioned) << s.condition_number;
  EXPECT_LT(s.condition_number, 1e3);
  EXPECT_TRUE(MatricesNear(s.A, truth.A, 1e-9));
  const Parameters q = ParametersFromStateMatrix(s.A, p.h, p.Jy, p.Jz);
  EXPECT_LT(testing::WorstRelativeError(q, p), 1e-5) << testing::RelativeErrors(q, p);
}

TEST(StateMatrixTest, WellChosenSamplesBeatConsecutiveOnes) {
  const LinearModel truth = Linearize(Parameters::Paper());
  const StateMatrixSolution chosen = SolveStateMatrixExact(
      LinearWindow(), truth.B, SelectWellConditionedSamples(LinearWindow()), 1e30);
  const StateMatrixSolution consecutive =
      SolveStateMatrixExact(LinearWindow(), truth.B, {1000, 1001, 1002, 1003}, 1e30);
  EXPECT_LT(chosen.condition_number * 100, consecutive.condition_number);
}

TEST(StateMatrixTest, RepeatedSamplesAreSingular) {
  const LinearModel truth = Linearize(Parameters::Paper());
  const StateMatrixSolution s = SolveStateMatrixExact(LinearWindow(), truth.B, {5, 5, 9, 9}, 1e8);
  EXPECT_FALSE(s.well_conditioned);
  EXPECT_TRUE(std::isnan(s.A(0, 0)));
}

TEST(StateMatrixTest, ParametersFromTheLinearizationRoundTrip) {
  const Parameters p = Parameters::Paper();
  const Parameters q = ParametersFromStateMatrix(Linearize(p).A, p.h, p.Jy, p.Jz);
  EXPECT_LT(testing::WorstRelativeError(q, p), 1e-15);
}

}  // namespace
}  // namespace hosmid
