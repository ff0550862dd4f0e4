#include "solvers/row_block_qr.h"

#include <random>

#include <Eigen/QR>
#include <gtest/gtest.h>

namespace hosmid {
namespace {

// A tall matrix with columns of very different scales (like a Jacobian in physical units).
Eigen::MatrixXd RandomTall(Eigen::Index rows, Eigen::Index columns, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  Eigen::MatrixXd a(rows, columns);
  for (Eigen::Index j = 0; j < columns; ++j) {
    const double scale = std::pow(10.0, static_cast<double>(j % 5) - 2.0);
    for (Eigen::Index i = 0; i < rows; ++i) a(i, j) = scale * normal(rng);
  }
  return a;
}

// |R| with its rows' signs made positive on the diagonal (R is unique up to them).
Eigen::MatrixXd Normalized(const Eigen::MatrixXd& r) {
  Eigen::MatrixXd n = r;
  for (Eigen::Index i = 0; i < n.rows(); ++i) {
    if (n(i, i) < 0.0) n.row(i) *= -1.0;
  }
  return n;
}

void ExpectMatrixNear(const Eigen::MatrixXd& actual, const Eigen::MatrixXd& expected, double tol) {
  ASSERT_EQ(actual.rows(), expected.rows());
  ASSERT_EQ(actual.cols(), expected.cols());
  const double error = (actual - expected).norm() / expected.norm();
  EXPECT_LE(error, tol) << "actual:\n" << actual << "\nexpected:\n" << expected;
}

TEST(RowBlockQrTest, FactorIsThatOfHouseholderQrOnTheWholeMatrix) {
  const Eigen::MatrixXd a = RandomTall(1000, 6, 1);
  const Eigen::HouseholderQR<Eigen::MatrixXd> direct(a);
  const Eigen::MatrixXd expected =
      Normalized(direct.matrixQR().topRows(6).triangularView<Eigen::Upper>());
  // Block sizes that divide the rows, do not, exceed them, and fold at every row.
  for (int block : {1, 7, 256, 5000}) {
    RowBlockQr qr(6, block);
    qr.AddRows(a.topRows(400));
    for (Eigen::Index i = 400; i < a.rows(); ++i) qr.AddRow(a.row(i).eval().data());
    EXPECT_EQ(qr.rows(), 1000);
    const Eigen::MatrixXd r = qr.R();
    EXPECT_TRUE((r.triangularView<Eigen::StrictlyLower>().toDenseMatrix().array() == 0.0).all());
    ExpectMatrixNear(Normalized(r), expected, 1e-13);
  }
}

TEST(RowBlockQrTest, GramMatrixIsReproducedWithoutFormingIt) {
  const Eigen::MatrixXd a = RandomTall(3001, 11, 2);
  RowBlockQr qr(11);
  qr.AddRows(a);
  const Eigen::MatrixXd r = qr.R();
  ExpectMatrixNear(r.transpose() * r, a.transpose() * a, 1e-13);
}

TEST(RowBlockQrTest, MergingWeightedFactorsIsTheFactorOfTheWeightedStack) {
  const Eigen::MatrixXd a = RandomTall(500, 4, 3);
  const Eigen::MatrixXd b = RandomTall(300, 4, 4);
  RowBlockQr qa(4), qb(4), merged(4), stacked(4);
  qa.AddRows(a);
  qb.AddRows(b);
  merged.AddRows(2.0 * qa.R());
  merged.AddRows(0.5 * qb.R());
  stacked.AddRows(2.0 * a);
  stacked.AddRows(0.5 * b);
  ExpectMatrixNear(Normalized(merged.R()), Normalized(stacked.R()), 1e-13);
}

TEST(RowBlockQrTest, StaysAccurateWhereTheNormalMatrixWouldNot) {
  // κ(A) ≈ 1e9: AᵀA (κ ≈ 1e18) loses everything in double precision, R does not.
  Eigen::MatrixXd a(2000, 2);
  for (Eigen::Index i = 0; i < a.rows(); ++i) {
    const double t = static_cast<double>(i) / 2000.0;
    a(i, 0) = 1.0 + t;
    a(i, 1) = 1.0 + t + 1e-9 * std::sin(40.0 * t);
  }
  RowBlockQr qr(2, 64);
  qr.AddRows(a);
  const Eigen::MatrixXd r = Normalized(qr.R());
  const Eigen::HouseholderQR<Eigen::MatrixXd> direct(a);
  const Eigen::MatrixXd expected = Normalized(direct.matrixQR().topRows(2).triangularView<Eigen::Upper>());
  // The tiny pivot R(1,1) ≈ 1e-9 ‖a‖ is resolved to ~1e-6 relative.
  EXPECT_NEAR(r(1, 1), expected(1, 1), 1e-6 * std::abs(expected(1, 1)));
  EXPECT_GT(std::abs(r(1, 1)), 1e-11);
}

TEST(RowBlockQrTest, EmptyFactorIsZero) {
  RowBlockQr qr(3);
  EXPECT_EQ(qr.rows(), 0);
  EXPECT_TRUE((qr.R().array() == 0.0).all());
}

}  // namespace
}  // namespace hosmid
