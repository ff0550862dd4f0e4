#include "estimators/least_squares.h"

#include <algorithm>
#include <cmath>

#include <Eigen/QR>
#include <Eigen/SVD>
#include <fmt/format.h>

#include "core/check.h"
#include "solvers/row_block_qr.h"

namespace hosmid {

Status LeastSquaresSolution::status() const {
  if (zero_column >= 0) {
    return {StatusCode::kInsufficientExcitation,
            fmt::format("regressor column {} is identically zero", zero_column)};
  }
  if (!well_conditioned) {
    return {StatusCode::kIllConditioned,
            fmt::format("the regressor is singular (column-scaled condition number {:.3g})",
                        condition_number)};
  }
  if (!coefficients.allFinite()) return {StatusCode::kFailure, "the solution is not finite"};
  return Status::Success();
}

Eigen::MatrixXd AugmentedFactor(const Eigen::Ref<const Eigen::MatrixXd>& X,
                                const Eigen::Ref<const Eigen::MatrixXd>& Y) {
  HOSMID_CHECK(Y.rows() == X.rows());
  const Eigen::Index nx = X.cols();
  return StreamedFactor(X.rows(), static_cast<int>(nx + Y.cols()), [&](Eigen::Index i, auto& row) {
    row.head(nx) = X.row(i);
    row.tail(Y.cols()) = Y.row(i);
  });
}

MultiLeastSquaresSolution SolveScaledLeastSquaresFromFactor(const Eigen::MatrixXd& r_augmented,
                                                            int columns,
                                                            double max_condition_number) {
  HOSMID_CHECK(columns > 0 && r_augmented.rows() == r_augmented.cols() &&
               r_augmented.cols() > columns);
  MultiLeastSquaresSolution s;
  const Eigen::Index n = columns;
  const Eigen::Index k = r_augmented.cols() - n;
  const Eigen::MatrixXd r = r_augmented.topLeftCorner(n, n);
  // Column norms of X = those of R (X = Q R, Q orthonormal columns).
  Eigen::VectorXd scale(n);
  for (Eigen::Index j = 0; j < n; ++j) {
    scale[j] = r.col(j).norm();
    if (!(scale[j] > 0.0) || !std::isfinite(scale[j])) {
      s.zero_column = static_cast<int>(j);
      s.condition_number = std::numeric_limits<double>::infinity();
      s.coefficients = Eigen::MatrixXd::Constant(n, k, std::numeric_limits<double>::quiet_NaN());
      s.residual_norms = Eigen::VectorXd::Constant(k, std::numeric_limits<double>::quiet_NaN());
      return s;
    }
  }
  const Eigen::MatrixXd scaled = r * scale.cwiseInverse().asDiagonal();
  // The singular values of X·S⁻¹ are those of R·S⁻¹.
  const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(scaled).singularValues();
  s.condition_number = sv[n - 1] > 0.0 ? sv[0] / sv[n - 1] : std::numeric_limits<double>::infinity();
  s.well_conditioned = std::isfinite(s.condition_number) && s.condition_number <= max_condition_number;
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(scaled);
  s.coefficients = scale.cwiseInverse().asDiagonal() * qr.solve(r_augmented.topRightCorner(n, k));
  // [R z; 0 T]: X c_j − y_j has norm ‖R c_j − z_j‖ (0 at the solution of a regular R)
  // combined with ‖T e_j‖.
  s.residual_norms.resize(k);
  for (Eigen::Index j = 0; j < k; ++j) {
    const Eigen::VectorXd fit = r * s.coefficients.col(j) - r_augmented.col(n + j).head(n);
    s.residual_norms[j] = std::hypot(fit.norm(), r_augmented.col(n + j).tail(k).norm());
  }
  return s;
}

double ResidualNormFromFactor(const Eigen::MatrixXd& r_augmented, const Eigen::VectorXd& c) {
  HOSMID_CHECK(r_augmented.cols() == c.size() + 1);
  Eigen::VectorXd v(c.size() + 1);
  v << c, -1.0;
  return (r_augmented * v).norm();
}

MultiLeastSquaresSolution SolveScaledLeastSquaresMulti(const Eigen::MatrixXd& X,
                                                       const Eigen::MatrixXd& Y,
                                                       double max_condition_number) {
  HOSMID_CHECK(X.rows() >= X.cols() && X.cols() > 0);
  HOSMID_CHECK(Y.rows() == X.rows() && Y.cols() > 0);
  return SolveScaledLeastSquaresFromFactor(AugmentedFactor(X, Y), static_cast<int>(X.cols()),
                                           max_condition_number);
}

LeastSquaresSolution FirstSolution(const MultiLeastSquaresSolution& m, Eigen::Index rows) {
  LeastSquaresSolution s;
  s.coefficients = m.coefficients.col(0);
  s.condition_number = m.condition_number;
  s.zero_column = m.zero_column;
  s.well_conditioned = m.well_conditioned;
  if (s.zero_column < 0) s.residual_rms = m.residual_norms[0] / std::sqrt(static_cast<double>(rows));
  return s;
}

LeastSquaresSolution SolveScaledLeastSquares(const Eigen::MatrixXd& X, const Eigen::VectorXd& y,
                                             double max_condition_number) {
  return FirstSolution(SolveScaledLeastSquaresMulti(X, y, max_condition_number), X.rows());
}

}  // namespace hosmid
