#include "tests/support/toy_linear_regression.h"

#include <Eigen/Core>

#include "estimators/equation_error_data.h"
#include "estimators/least_squares.h"

namespace hosmid {

bool ToyLinearRegression::Options::IsValid(std::string* why) const {
  return ConditionLimitIsValid(max_condition_number, "toy_linear.max_condition_number", why);
}

void Fields(OptionsVisitor& v, ToyLinearRegression::Options& o) {
  v.Number("max_condition_number", o.max_condition_number);
}

Summary ToyLinearRegression::DoEstimate(std::span<const DifferentiatedDataset> records,
                                        const hosmid::Estimate* /*start*/) const {
  const EquationErrorData w = ExtractValidWindows(records);
  if (auto problem = CheckEquationErrorData(w, kMinEquationErrorSamples)) {
    return FailedSummary(std::move(*problem));
  }
  // Φ p = τ: rows [0, n) pitch, [n, 2n) yaw; columns h, Jy, Jz, k1, k2, k3, k4.
  const Eigen::Index n = w.size();
  Eigen::MatrixXd phi = Eigen::MatrixXd::Zero(2 * n, 7);
  phi.col(0) << w.psi_d, -w.theta_d;
  phi.col(1).head(n) = w.theta_dd;
  phi.col(2).tail(n) = w.psi_dd;
  phi.col(3).head(n) = w.theta;
  phi.col(4).head(n) = w.theta_d;
  phi.col(5).tail(n) = w.psi;
  phi.col(6).tail(n) = w.psi_d;
  Eigen::VectorXd tau(2 * n);
  tau << w.tau1, w.tau2;
  const LeastSquaresSolution ls = SolveScaledLeastSquares(phi, tau, options_.max_condition_number);

  Summary s;
  s.samples_used = static_cast<std::size_t>(n);
  s.condition_number = ls.condition_number;
  if (!ls.usable()) {
    s.status = ls.zero_column >= 0 ? StatusCode::kInsufficientExcitation
                                   : StatusCode::kIllConditioned;
    s.message = "Eq. 7: the regressor is singular";
    return s;
  }
  s.estimate.parameters = FromVector(ls.coefficients);
  std::string why;
  if (!s.estimate.parameters.IsValid(&why)) {
    s.status = StatusCode::kFailure;
    s.message = "Eq. 7 gives unphysical parameters: " + why;
    return s;
  }
  s.status = StatusCode::kSuccess;
  s.stages.emplace_back("toy-linear", s.estimate);
  return s;
}

}  // namespace hosmid
