#ifndef HOSMID_ESTIMATORS_LEAST_SQUARES_H_
#define HOSMID_ESTIMATORS_LEAST_SQUARES_H_

// Linear least squares for the equation-error regressions (Eqs. 11, 31, 34): columns
// scaled to unit norm before a column-pivoted Householder QR, so that the condition
// number reported is that of the regressors' directions, not of their units (θ in rad
// next to ψ̇ in rad/s next to τ in N·m).

#include <limits>
#include <string>

#include <Eigen/Core>

namespace hosmid {

struct LeastSquaresSolution {
  // argmin_c ‖X c − y‖₂ (meaningful only when usable()).
  Eigen::VectorXd coefficients;
  // 2-norm condition number of X with unit-norm columns (∞ when a column is zero).
  double condition_number = std::numeric_limits<double>::quiet_NaN();
  // ‖X c − y‖₂ / √rows, in the units of y.
  double residual_rms = std::numeric_limits<double>::quiet_NaN();
  // Index of the first identically zero column (a regressor nothing excites), or −1.
  int zero_column = -1;
  // False when a column is zero or the condition number exceeds the caller's limit.
  bool well_conditioned = false;
  bool usable() const { return well_conditioned && coefficients.allFinite(); }
};

/// Solves min ‖X c − y‖ with column scaling. X must have at least as many rows as
/// columns (a CHECK). `max_condition_number` decides well_conditioned.
LeastSquaresSolution SolveScaledLeastSquares(const Eigen::MatrixXd& X, const Eigen::VectorXd& y,
                                             double max_condition_number);

/// The same for several right-hand sides at once (one factorization): column j of the
/// result solves for column j of Y. Condition and zero-column fields as above;
/// residual_rms is that of the first right-hand side.
struct MultiLeastSquaresSolution {
  Eigen::MatrixXd coefficients;
  double condition_number = std::numeric_limits<double>::quiet_NaN();
  int zero_column = -1;
  bool well_conditioned = false;
};
MultiLeastSquaresSolution SolveScaledLeastSquaresMulti(const Eigen::MatrixXd& X,
                                                       const Eigen::MatrixXd& Y,
                                                       double max_condition_number);


}  // namespace hosmid

#endif  // HOSMID_ESTIMATORS_LEAST_SQUARES_H_
