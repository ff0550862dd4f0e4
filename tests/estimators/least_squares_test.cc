#include "estimators/least_squares.h"

#include <cmath>
#include <random>

#include <Eigen/QR>
#include <Eigen/SVD>
#include <gtest/gtest.h>

namespace hosmid {
namespace {

// Regressors in mixed units (rad, rad/s, N·m) and a known solution with noise.
struct Problem {
  Eigen::MatrixXd X;
  Eigen::VectorXd y;
  Eigen::VectorXd truth;
};

Problem MakeProblem(Eigen::Index rows, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  Problem p;
  p.X.resize(rows, 4);
  p.truth = Eigen::Vector4d(3.0, -2e3, 0.5, 7e-4);
  for (Eigen::Index i = 0; i < rows; ++i) {
    const double t = 1e-3 * static_cast<double>(i);
    p.X(i, 0) = 1e-3 * std::sin(2.0 * t);
    p.X(i, 1) = 1e-6 * std::cos(5.0 * t);
    p.X(i, 2) = 1e-2 * std::sin(0.7 * t + 1.0);
    p.X(i, 3) = 10.0 * std::cos(3.1 * t);
  }
  p.y = p.X * p.truth;
  for (Eigen::Index i = 0; i < rows; ++i) p.y[i] += 1e-6 * normal(rng);
  return p;
}

TEST(LeastSquaresTest, AgreesWithDirectQrOnTheRows) {
  const Problem p = MakeProblem(20000, 1);
  const LeastSquaresSolution s = SolveScaledLeastSquares(p.X, p.y, 1e8);
  ASSERT_TRUE(s.usable());
  const Eigen::VectorXd direct = p.X.colPivHouseholderQr().solve(p.y);
  for (int j = 0; j < 4; ++j) EXPECT_NEAR(s.coefficients[j], direct[j], 1e-9 * std::abs(direct[j])) << j;
  const double rms = (p.X * direct - p.y).norm() / std::sqrt(20000.0);
  EXPECT_NEAR(s.residual_rms, rms, 1e-9 * rms);
  EXPECT_NEAR(s.residual_rms, 1e-6, 0.05e-6);  // the noise
  // The condition number is that of the unit-norm columns, not of the units.
  Eigen::MatrixXd unit = p.X;
  for (int j = 0; j < 4; ++j) unit.col(j).normalize();
  const Eigen::VectorXd sv = unit.jacobiSvd().singularValues();
  EXPECT_NEAR(s.condition_number, sv[0] / sv[3], 1e-9 * sv[0] / sv[3]);
  EXPECT_LT(s.condition_number, 10.0);
}

TEST(LeastSquaresTest, SeveralRightHandSidesAndTheirResidualNorms) {
  const Problem p = MakeProblem(5000, 2);
  Eigen::MatrixXd Y(5000, 2);
  Y.col(0) = p.y;
  Y.col(1) = 2.0 * p.X.col(0) - p.X.col(3) + Eigen::VectorXd::Constant(5000, 1e-3);
  const MultiLeastSquaresSolution s = SolveScaledLeastSquaresMulti(p.X, Y, 1e8);
  ASSERT_TRUE(s.well_conditioned);
  for (int j = 0; j < 2; ++j) {
    const Eigen::VectorXd direct = p.X.colPivHouseholderQr().solve(Y.col(j));
    EXPECT_LE((s.coefficients.col(j) - direct).norm(), 1e-9 * direct.norm()) << j;
    const double norm = (p.X * direct - Y.col(j)).norm();
    EXPECT_NEAR(s.residual_norms[j], norm, 1e-9 * norm) << j;
  }
}

TEST(LeastSquaresTest, FactorResidualOfAnyCoefficients) {
  const Problem p = MakeProblem(3000, 3);
  const Eigen::MatrixXd factor = AugmentedFactor(p.X, p.y);
  const Eigen::VectorXd c = p.truth * 1.01;
  const double direct = (p.X * c - p.y).norm();
  EXPECT_NEAR(ResidualNormFromFactor(factor, c), direct, 1e-10 * direct);
}

TEST(LeastSquaresTest, ZeroColumnAndIllConditioning) {
  Problem p = MakeProblem(1000, 4);
  Eigen::MatrixXd zero = p.X;
  zero.col(2).setZero();
  const LeastSquaresSolution z = SolveScaledLeastSquares(zero, p.y, 1e8);
  EXPECT_EQ(z.zero_column, 2);
  EXPECT_FALSE(z.usable());
  EXPECT_EQ(z.status().code, StatusCode::kInsufficientExcitation);
  EXPECT_NE(z.status().message.find("column 2"), std::string::npos) << z.status().message;
  Eigen::MatrixXd collinear = p.X;
  collinear.col(1) = 1e-3 * collinear.col(0) * (1.0 + 1e-13);
  const LeastSquaresSolution c = SolveScaledLeastSquares(collinear, p.y, 1e8);
  EXPECT_GT(c.condition_number, 1e8);
  EXPECT_FALSE(c.usable());
  EXPECT_EQ(c.status().code, StatusCode::kIllConditioned);
  EXPECT_TRUE(SolveScaledLeastSquares(p.X, p.y, 1e8).status().succeeded());
}

}  // namespace
}  // namespace hosmid
