#include "solvers/row_block_qr.h"

#include <algorithm>

#include <Eigen/QR>

#include "core/check.h"

namespace hosmid {

RowBlockQr::RowBlockQr(int columns, int block_rows) : columns_(columns), block_rows_(block_rows) {
  HOSMID_CHECK(columns >= 1 && block_rows >= 1);
  buffer_.setZero(columns_ + block_rows_, columns_);
  r_.setZero(columns_, columns_);
}

void RowBlockQr::AddRow(const double* row) {
  buffer_.row(columns_ + pending_) = Eigen::Map<const Eigen::RowVectorXd>(row, columns_);
  Commit(1);
}

void RowBlockQr::AddRows(const Eigen::Ref<const Eigen::MatrixXd>& block) {
  HOSMID_CHECK(block.cols() == columns_);
  Eigen::Index done = 0;
  while (done < block.rows()) {
    const int take = static_cast<int>(std::min<Eigen::Index>(block_rows_ - pending_, block.rows() - done));
    buffer_.middleRows(columns_ + pending_, take) = block.middleRows(done, take);
    done += take;
    Commit(take);
  }
}

void RowBlockQr::Commit(int count) {
  pending_ += count;
  rows_ += count;
  if (pending_ == block_rows_) Fold();
}

void RowBlockQr::Fold() {
  if (pending_ == 0) return;
  // R of [R; pending rows]: Householder QR in place on the used rows.
  auto used = buffer_.topRows(columns_ + pending_);
  Eigen::HouseholderQR<Eigen::Ref<Eigen::MatrixXd>> qr(used);
  used.topRows(columns_).triangularView<Eigen::StrictlyLower>().setZero();
  pending_ = 0;
}

const Eigen::MatrixXd& RowBlockQr::R() {
  Fold();
  r_ = buffer_.topRows(columns_);
  return r_;
}

}  // namespace hosmid
