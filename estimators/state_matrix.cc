#include "estimators/state_matrix.h"

#include <cmath>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/QR>
#include <Eigen/SVD>

#include "core/check.h"
#include "estimators/least_squares.h"

namespace hosmid {

Eigen::Matrix<double, 4, 2> InputMatrix(double Jy, double Jz) {
  Eigen::Matrix<double, 4, 2> B = Eigen::Matrix<double, 4, 2>::Zero();
  B(1, 0) = 1.0 / Jy;
  B(3, 1) = 1.0 / Jz;
  return B;
}

Eigen::Vector4d StateDerivativeMinusInput(const EquationErrorData& w,
                                          const Eigen::Matrix<double, 4, 2>& B, Eigen::Index k) {
  const Eigen::Vector4d xdot(w.theta_d[k], w.theta_dd[k], w.psi_d[k], w.psi_dd[k]);
  return xdot - B * Eigen::Vector2d(w.tau1[k], w.tau2[k]);
}

StateMatrixSolution SolveStateMatrixPseudoInverse(const EquationErrorData& w,
                                                  const Eigen::Matrix<double, 4, 2>& B,
                                                  double max_condition_number) {
  StateMatrixSolution s;
  // Rows [x(t_k)ᵀ | (ẋ(t_k) − B u(t_k))ᵀ] streamed into one triangular factor.
  const Eigen::MatrixXd factor = StreamedFactor(w.size(), 8, [&](Eigen::Index k, auto& row) {
    row << w.theta[k], w.theta_d[k], w.psi[k], w.psi_d[k],
        StateDerivativeMinusInput(w, B, k).transpose();
  });
  const MultiLeastSquaresSolution ls =
      SolveScaledLeastSquaresFromFactor(factor, 4, max_condition_number);
  s.condition_number = ls.condition_number;
  s.zero_state = ls.zero_column;
  s.well_conditioned = ls.well_conditioned;
  if (ls.zero_column < 0) {
    // Unscaled condition: κ(X) = κ(R), R the states' block of the factor.
    const Eigen::Vector4d sv =
        Eigen::JacobiSVD<Eigen::Matrix4d>(Eigen::Matrix4d(factor.topLeftCorner(4, 4))).singularValues();
    s.condition_number_unscaled = sv[3] > 0.0 ? sv[0] / sv[3] : std::numeric_limits<double>::infinity();
    s.A = ls.coefficients.transpose();  // Aᵀ solved column by column
  }
  return s;
}

std::array<Eigen::Index, 4> SelectWellConditionedSamples(const EquationErrorData& w) {
  HOSMID_CHECK(w.size() >= 4);
  Eigen::MatrixXd x = w.States().transpose();  // 4×N, the paper's layout
  for (int i = 0; i < 4; ++i) {
    const double rms = x.row(i).norm() / std::sqrt(static_cast<double>(w.size()));
    if (rms > 0.0) x.row(i) /= rms;
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(x);
  const auto& pivots = qr.colsPermutation().indices();
  return {pivots[0], pivots[1], pivots[2], pivots[3]};
}

StateMatrixSolution SolveStateMatrixExact(const EquationErrorData& w,
                                          const Eigen::Matrix<double, 4, 2>& B,
                                          const std::array<Eigen::Index, 4>& samples,
                                          double max_condition_number) {
  StateMatrixSolution s;
  Eigen::Matrix4d x;    // columns x(t_k)
  Eigen::Matrix4d rhs;  // columns ẋ(t_k) − B u(t_k)
  for (int c = 0; c < 4; ++c) {
    const Eigen::Index k = samples[static_cast<std::size_t>(c)];
    x.col(c) << w.theta[k], w.theta_d[k], w.psi[k], w.psi_d[k];
    rhs.col(c) = StateDerivativeMinusInput(w, B, k);
  }
  for (int i = 0; i < 4; ++i) {
    if (x.row(i).cwiseAbs().maxCoeff() == 0.0) {
      s.zero_state = i;
      s.condition_number = std::numeric_limits<double>::infinity();
      return s;
    }
  }
  // Condition of X with each state row scaled to unit norm (units removed).
  Eigen::Matrix4d scaled = x;
  for (int i = 0; i < 4; ++i) scaled.row(i) /= scaled.row(i).norm();
  const Eigen::Vector4d sv_scaled = Eigen::JacobiSVD<Eigen::Matrix4d>(scaled).singularValues();
  const Eigen::Vector4d sv = Eigen::JacobiSVD<Eigen::Matrix4d>(x).singularValues();
  s.condition_number = sv_scaled[3] > 0.0 ? sv_scaled[0] / sv_scaled[3]
                                          : std::numeric_limits<double>::infinity();
  s.condition_number_unscaled = sv[3] > 0.0 ? sv[0] / sv[3] : std::numeric_limits<double>::infinity();
  s.well_conditioned = std::isfinite(s.condition_number) && s.condition_number <= max_condition_number;
  if (s.well_conditioned) {
    // Eq. 9: A = (Ẋ − B U) X⁻¹, i.e. Xᵀ Aᵀ = (Ẋ − B U)ᵀ.
    s.A = x.transpose().fullPivLu().solve(rhs.transpose()).transpose();
  }
  return s;
}

Parameters ParametersFromStateMatrix(const Eigen::Matrix4d& A, double h, double Jy, double Jz) {
  Parameters p;
  p.h = h;
  p.Jy = Jy;
  p.Jz = Jz;
  p.k1 = -A(1, 0) * Jy;
  p.k2 = -A(1, 1) * Jy;
  p.k3 = -A(3, 2) * Jz;
  p.k4 = -A(3, 3) * Jz;
  return p;
}

}  // namespace hosmid
