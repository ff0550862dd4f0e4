#ifndef HOSMID_SOLVERS_ROW_BLOCK_QR_H_
#define HOSMID_SOLVERS_ROW_BLOCK_QR_H_

// The triangular factor of a tall matrix's Householder QR, taken a block of rows at a
// time (the square-root information form of a least-squares problem):
//
//   A = Q [R; 0],   R upper triangular (columns × columns),   RᵀR = AᵀA,
//
// folded as R ← R of [R; A_block] every block_rows rows. Only R and one block are ever
// held, so memory is O(columns · (columns + block_rows)) whatever the number of rows,
// the block stays in cache, and the accuracy is that of Householder QR on A itself (the
// normal matrix AᵀA is never formed, so its condition is not squared). Uses:
//   - least squares min ‖X c − y‖: accumulate the augmented rows [X y]; then
//     R_aug = [R z; 0 ρ], R c = z, and ‖X c − y‖ = |ρ| (estimators/least_squares.h);
//   - Gauss–Newton covariance and Fisher information: (JᵀJ)⁻¹ = (RᵀR)⁻¹ from the rows
//     of a Jacobian streamed as they are computed (solvers/output_error_fit.h);
//   - merging disjoint row sets, with weights: R of [w₁R₁; w₂R₂] is the factor of the
//     stacked, weighted rows (AddRows(w · R_i)).
// R is unique up to the signs of its rows.

#include <cstdint>

#include <Eigen/Core>

namespace hosmid {

class RowBlockQr {
 public:
  /// columns ≥ 1, block_rows ≥ 1 (CHECKed).
  explicit RowBlockQr(int columns, int block_rows = 256);

  int columns() const { return columns_; }
  /// Rows added so far (R's own rows excluded).
  std::int64_t rows() const { return rows_; }

  /// Appends one row of `columns` values.
  void AddRow(const double* row);
  template <typename Derived>
  void AddRow(const Eigen::MatrixBase<Derived>& row) {
    buffer_.row(columns_ + pending_) = row;  // size CHECKed by Eigen in debug builds
    Commit(1);
  }
  /// Appends every row of `block` (block.cols() == columns, CHECKed).
  void AddRows(const Eigen::Ref<const Eigen::MatrixXd>& block);

  /// R (upper triangular, columns × columns), pending rows folded in first. Zero until
  /// a row is added.
  const Eigen::MatrixXd& R();

 private:
  void Commit(int count);
  void Fold();

  int columns_;
  int block_rows_;
  int pending_ = 0;
  std::int64_t rows_ = 0;
  // Rows [0, columns): R; rows [columns, columns + pending): rows not yet folded.
  Eigen::MatrixXd buffer_;
  Eigen::MatrixXd r_;
};

}  // namespace hosmid

#endif  // HOSMID_SOLVERS_ROW_BLOCK_QR_H_
