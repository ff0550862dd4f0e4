#ifndef HOSMID_ESTIMATORS_STATE_MATRIX_H_
#define HOSMID_ESTIMATORS_STATE_MATRIX_H_

// Stage 3 of the paper's method: the state matrix A of Eq. 7 from the differentiated
// data once B is known (from h, Jy, Jz), and the physical parameters from A.
//
// With the paper's 4×n layout X = [x(t_1) … x(t_n)], Ẋ = [ẋ(t_1) … ẋ(t_n)],
// U = [u(t_1) … u(t_n)] (2×n), Eq. 7 reads Ẋ = A X + B U, so
//   Eq. 9  (n = 4, X square):   A = (Ẋ − B U) X⁻¹,
//   Eq. 11 (n ≫ 4):             A = (Ẋ − B U) Xᵀ (X Xᵀ)⁻¹  (Moore–Penrose),
// where ẋ = [θ̇, θ̈, ψ̇, ψ̈]. Eq. 11 is evaluated as the least-squares problem
// Xᵀ Aᵀ = (Ẋ − B U)ᵀ with column-scaled QR rather than by forming X Xᵀ, whose
// condition number is the square of X's. Then (Eq. 7)
//   k1 = −a21 Jy, k2 = −a22 Jy, k3 = −a43 Jz, k4 = −a44 Jz.

#include <array>
#include <limits>

#include <Eigen/Core>

#include "estimators/equation_error_data.h"

namespace hosmid {

struct StateMatrixSolution {
  Eigen::Matrix4d A = Eigen::Matrix4d::Constant(std::numeric_limits<double>::quiet_NaN());
  // Condition number of X with each state component scaled to unit norm (the directions
  // the samples span), and of X as given (units mixed).
  double condition_number = std::numeric_limits<double>::quiet_NaN();
  double condition_number_unscaled = std::numeric_limits<double>::quiet_NaN();
  bool well_conditioned = false;
  int zero_state = -1;  // index of a state component that is identically zero, or −1
};

/// B of Eq. 7 from Jy, Jz: rows [0 0; 1/Jy 0; 0 0; 0 1/Jz].
Eigen::Matrix<double, 4, 2> InputMatrix(double Jy, double Jz);

/// ẋ(t_k) − B u(t_k) of window row k (a column of the paper's Ẋ − B U).
Eigen::Vector4d StateDerivativeMinusInput(const EquationErrorData& w,
                                          const Eigen::Matrix<double, 4, 2>& B, Eigen::Index k);

/// Eq. 11 over the whole window.
StateMatrixSolution SolveStateMatrixPseudoInverse(const EquationErrorData& w,
                                                  const Eigen::Matrix<double, 4, 2>& B,
                                                  double max_condition_number);

/// Four window rows (indices into w) whose states are as far from linearly dependent as
/// the data allow: column-pivoted QR on X (4×N) with each state row scaled to unit RMS,
/// taking the first four pivots. Requires w.size() ≥ 4 (a CHECK).
std::array<Eigen::Index, 4> SelectWellConditionedSamples(const EquationErrorData& w);

/// Eq. 9 at the four given window rows.
StateMatrixSolution SolveStateMatrixExact(const EquationErrorData& w,
                                          const Eigen::Matrix<double, 4, 2>& B,
                                          const std::array<Eigen::Index, 4>& samples,
                                          double max_condition_number);

/// h as given; Jy, Jz from B; k1..k4 from A (Eq. 7).
Parameters ParametersFromStateMatrix(const Eigen::Matrix4d& A, double h, double Jy, double Jz);

}  // namespace hosmid

#endif  // HOSMID_ESTIMATORS_STATE_MATRIX_H_
