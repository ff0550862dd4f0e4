#include "estimators/least_squares.h"

#include <cmath>

#include <Eigen/QR>
#include <Eigen/SVD>

#include "estimators/check.h"

namespace hosmid {


MultiLeastSquaresSolution SolveScaledLeastSquaresMulti(const Eigen::MatrixXd& X,
                                                       const Eigen::MatrixXd& Y,
                                                       double max_condition_number) {
  HOSMID_CHECK(X.rows() >= X.cols() && X.cols() > 0);
  HOSMID_CHECK(Y.rows() == X.rows());
  MultiLeastSquaresSolution s;
  const Eigen::Index n = X.cols();
  Eigen::VectorXd scale(n);
  for (Eigen::Index j = 0; j < n; ++j) {
    scale[j] = X.col(j).norm();
    if (!(scale[j] > 0.0) || !std::isfinite(scale[j])) {
      s.zero_column = static_cast<int>(j);
      s.condition_number = std::numeric_limits<double>::infinity();
      s.coefficients = Eigen::MatrixXd::Constant(n, Y.cols(), std::numeric_limits<double>::quiet_NaN());
      return s;
    }
  }
  const Eigen::MatrixXd scaled = X * scale.cwiseInverse().asDiagonal();
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(scaled);
  // The singular values of X·S⁻¹ are those of R (Q orthogonal, P a permutation).
  const Eigen::MatrixXd r = qr.matrixR().topLeftCorner(n, n).triangularView<Eigen::Upper>();
  const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(r).singularValues();
  s.condition_number = sv[n - 1] > 0.0 ? sv[0] / sv[n - 1] : std::numeric_limits<double>::infinity();
  s.well_conditioned = std::isfinite(s.condition_number) && s.condition_number <= max_condition_number;
  s.coefficients = scale.cwiseInverse().asDiagonal() * qr.solve(Y);
  return s;
}

LeastSquaresSolution SolveScaledLeastSquares(const Eigen::MatrixXd& X, const Eigen::VectorXd& y,
                                             double max_condition_number) {
  const MultiLeastSquaresSolution m = SolveScaledLeastSquaresMulti(X, y, max_condition_number);
  LeastSquaresSolution s;
  s.coefficients = m.coefficients.col(0);
  s.condition_number = m.condition_number;
  s.zero_column = m.zero_column;
  s.well_conditioned = m.well_conditioned;
  if (s.zero_column < 0) {
    s.residual_rms = (X * s.coefficients - y).norm() / std::sqrt(static_cast<double>(X.rows()));
  }
  return s;
}

}  // namespace hosmid
