#ifndef HOSMID_ESTIMATORS_LEAST_SQUARES_H_
#define HOSMID_ESTIMATORS_LEAST_SQUARES_H_

// Linear least squares for the equation-error regressions (Eqs. 11, 31, 34): columns
// scaled to unit norm before a column-pivoted Householder QR, so that the condition
// number reported is that of the regressors' directions, not of their units (θ in rad
// next to ψ̇ in rad/s next to τ in N·m).
//
// The rows are first reduced, a block at a time, to the triangular factor of [X Y]
// (solvers/row_block_qr.h): X = Q R, so the column norms of X are those of R, the
// singular values of X S⁻¹ are those of R S⁻¹, and min ‖X c − y‖ is min ‖R c − z‖ — the
// scaled, pivoted QR then runs on a columns × columns matrix. The records are long
// (1e6 samples = a 2e6 × 8 regressor) and this keeps the work linear in the rows, in
// cache and without copies of X.

#include <algorithm>
#include <limits>
#include <string>

#include <Eigen/Core>

#include "core/status.h"
#include "solvers/row_block_qr.h"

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
  /// kSuccess, or why the coefficients cannot be used: a zero column
  /// (kInsufficientExcitation), a condition number above the limit (kIllConditioned),
  /// non-finite coefficients (kFailure).
  Status status() const;
  /// status().usable(): well conditioned with finite coefficients.
  bool usable() const { return status().usable(); }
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
  // ‖X c_j − y_j‖₂ per right-hand side (NaN when a column is zero).
  Eigen::VectorXd residual_norms;
  double condition_number = std::numeric_limits<double>::quiet_NaN();
  int zero_column = -1;
  bool well_conditioned = false;
};
MultiLeastSquaresSolution SolveScaledLeastSquaresMulti(const Eigen::MatrixXd& X,
                                                       const Eigen::MatrixXd& Y,
                                                       double max_condition_number);

/// The same from the triangular factor R of the augmented rows [X Y] (a RowBlockQr over
/// `columns` + Y.cols() columns, or merged factors of several row sets): the first
/// `columns` columns are X's.
MultiLeastSquaresSolution SolveScaledLeastSquaresFromFactor(const Eigen::MatrixXd& r_augmented,
                                                            int columns,
                                                            double max_condition_number);

/// The first right-hand side of `m` as a LeastSquaresSolution (residual_rms over `rows`).
LeastSquaresSolution FirstSolution(const MultiLeastSquaresSolution& m, Eigen::Index rows);

/// ‖X c − y‖₂ for any c, from the factor R of [X y]: ‖R [c; −1]‖₂.
double ResidualNormFromFactor(const Eigen::MatrixXd& r_augmented, const Eigen::VectorXd& c);

/// The factor R of the augmented rows [x_i y_i], i ∈ [0, rows), generated on the fly by
/// fill(i, row) (row: a 1 × columns Eigen block to overwrite), so that the regressor is
/// never materialized: `columns` counts X's and Y's columns together.
template <typename Fill>
Eigen::MatrixXd StreamedFactor(Eigen::Index rows, int columns, Fill fill) {
  constexpr Eigen::Index kBlock = 256;
  RowBlockQr qr(columns, static_cast<int>(kBlock));
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic> block(kBlock, columns);
  for (Eigen::Index begin = 0; begin < rows; begin += kBlock) {
    const Eigen::Index count = std::min(kBlock, rows - begin);
    for (Eigen::Index i = 0; i < count; ++i) {
      auto row = block.row(i);
      fill(begin + i, row);
    }
    qr.AddRows(block.topRows(count));
  }
  return qr.R();
}

/// The factor R of [X Y] (rows of X and Y streamed through a RowBlockQr).
Eigen::MatrixXd AugmentedFactor(const Eigen::Ref<const Eigen::MatrixXd>& X,
                                const Eigen::Ref<const Eigen::MatrixXd>& Y);

}  // namespace hosmid

#endif  // HOSMID_ESTIMATORS_LEAST_SQUARES_H_
