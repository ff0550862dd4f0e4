#include "estimators/state_matrix.h"

#include <cmath>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/QR>
#include <Eigen/SVD>

#include "estimators/check.h"
#include "estimators/least_squares.h"

namespace hosmid {

Eigen::Matrix<double, 4, 2> InputMatrix(double Jy, double Jz) {
  Eigen::Matrix<double, 4, 2> B = Eigen::Matrix<double, 4, 2>::Zero();
  B(1, 0) = 1.0 / Jy;
  B(3, 1) = 1.0 / Jz;
  return B;
}

Eigen::MatrixXd StateDerivativeMinusInput(const EquationErrorData& w,
                                          const Eigen::Matrix<double, 4, 2>& B) {
  Eigen::MatrixXd xdot(4, w.size());
  xdot.row(0) = w.theta_d.transpose();
  xdot.row(1) = w.theta_dd.transpose();
  xdot.row(2) = w.psi_d.transpose();
  xdot.row(3) = w.psi_dd.transpose();
  Eigen::MatrixXd u(2, w.size());
  u.row(0) = w.tau1.transpose();
  u.row(1) = w.tau2.transpose();
  return xdot - B * u;
}

StateMatrixSolution SolveStateMatrixPseudoInverse(const EquationErrorData& w,
                                                  const Eigen::Matrix<double, 4, 2>& B,
                                                  double max_condition_number) {
  StateMatrixSolution s;
  const Eigen::MatrixXd x = w.States();  // N×4 = Xᵀ
  const MultiLeastSquaresSolution ls = SolveScaledLeastSquaresMulti(
      x, StateDerivativeMinusInput(w, B).transpose(), max_condition_number);
  s.condition_number = ls.condition_number;
  s.zero_state = ls.zero_column;
  s.well_conditioned = ls.well_conditioned;
  if (ls.zero_column < 0) {
    // Unscaled condition from the 4×4 Gram matrix: κ(X) = √κ(Xᵀ X).
    const Eigen::Matrix4d gram = x.transpose() * x;
    const Eigen::Vector4d eigenvalues = Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d>(gram).eigenvalues();
    s.condition_number_unscaled = eigenvalues[0] > 0.0 ? std::sqrt(eigenvalues[3] / eigenvalues[0])
                                                       : std::numeric_limits<double>::infinity();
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
  const Eigen::MatrixXd all_x = w.States();
  const Eigen::MatrixXd all_rhs = StateDerivativeMinusInput(w, B);
  Eigen::Matrix4d x;    // columns x(t_k)
  Eigen::Matrix4d rhs;  // columns ẋ(t_k) − B u(t_k)
  for (int c = 0; c < 4; ++c) {
    x.col(c) = all_x.row(samples[static_cast<std::size_t>(c)]).transpose();
    rhs.col(c) = all_rhs.col(samples[static_cast<std::size_t>(c)]);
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
