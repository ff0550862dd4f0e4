#include "estimators/extended_regression.h"

#include <cmath>

#include <fmt/format.h>

#include "estimators/least_squares.h"
#include "solvers/row_block_qr.h"

namespace hosmid {

ExtendedRegressionResult SolveExtendedRegression(const EquationErrorData& w,
                                                 const ModelStructure& structure,
                                                 double friction_velocity,
                                                 double max_condition_number) {
  ExtendedRegressionResult r;
  const Eigen::Index n = w.size();
  const bool constant = structure.Has(ModelExtension::kOffsets) || structure.Has(ModelExtension::kBias);
  const bool friction = structure.Has(ModelExtension::kFriction);
  const bool lag = structure.Has(ModelExtension::kLag);
  // Columns: h, Jy, Jz, k1..k4, then [e1, e2], [c1, c2], [T_a], then τ.
  int columns = 7;
  const int constant_column = columns;
  if (constant) columns += 2;
  const int friction_column = columns;
  if (friction) columns += 2;
  const int lag_column = columns;
  if (lag) columns += 1;
  if (n < columns + 2) {
    r.status = Status(StatusCode::kInvalidData, fmt::format("extended regression needs more than {} samples", columns));
    return r;
  }
  // dτ/dt by central differences within the row's record (one-sided at its ends).
  auto rate = [&](const Eigen::VectorXd& u, Eigen::Index k) {
    const EquationErrorData::Piece& piece = w.PieceOf(k);
    const Eigen::Index a = std::max<Eigen::Index>(k - 1, piece.begin), b = std::min<Eigen::Index>(k + 1, piece.end - 1);
    return (u[b] - u[a]) / (static_cast<double>(b - a) * piece.sample_time_s);
  };
  auto fill = [&](Eigen::Index k, auto& pitch, auto& yaw) {
    const double c = std::cos(w.theta[k]);
    const double s = std::sin(w.theta[k]);
    pitch.setZero();
    yaw.setZero();
    pitch[0] = w.psi_d[k] * c;
    pitch[1] = w.theta_dd[k] + w.psi_d[k] * w.psi_d[k] * s * c;
    pitch[3] = w.theta[k];
    pitch[4] = w.theta_d[k];
    pitch[columns] = w.tau1[k];
    yaw[0] = -w.theta_d[k] * c;
    yaw[1] = -s * s * w.psi_dd[k] - 2.0 * s * c * w.theta_d[k] * w.psi_d[k];
    yaw[2] = w.psi_dd[k];
    yaw[5] = w.psi[k];
    yaw[6] = w.psi_d[k];
    yaw[columns] = w.tau2[k];
    if (constant) {
      pitch[constant_column] = 1.0;
      yaw[constant_column + 1] = 1.0;
    }
    if (friction) {
      pitch[friction_column] = std::tanh(w.theta_d[k] / friction_velocity);
      yaw[friction_column + 1] = std::tanh(w.psi_d[k] / friction_velocity);
    }
    if (lag) {
      pitch[lag_column] = rate(w.tau1, k);
      yaw[lag_column] = rate(w.tau2, k);
    }
  };
  // Named references, not a structured binding: clang 14 (the sanitizer and fuzz
  // builds) cannot capture a binding in the lambda below.
  const std::pair<Eigen::MatrixXd, Eigen::MatrixXd> factors =
      ChannelFactors(w, columns + 1, 0.0, fill);
  const Eigen::MatrixXd& pitch_factor = factors.first;
  const Eigen::MatrixXd& yaw_factor = factors.second;
  auto solve = [&](double pitch_weight, double yaw_weight) {
    RowBlockQr both(columns + 1);
    both.AddRows(pitch_weight * pitch_factor);
    both.AddRows(yaw_weight * yaw_factor);
    return FirstSolution(SolveScaledLeastSquaresFromFactor(both.R(), columns, max_condition_number), 2 * n);
  };
  LeastSquaresSolution ls = solve(1.0, 1.0);
  if (ls.coefficients.allFinite() && ls.coefficients.size() == columns) {
    const double rms_pitch = ResidualNormFromFactor(pitch_factor, ls.coefficients);
    const double rms_yaw = ResidualNormFromFactor(yaw_factor, ls.coefficients);
    if (rms_pitch > 0.0 && rms_yaw > 0.0 && std::isfinite(rms_pitch) && std::isfinite(rms_yaw)) {
      ls = solve(1.0 / rms_pitch, 1.0 / rms_yaw);
    }
  }
  r.condition_number = ls.condition_number;
  if (!ls.usable()) {
    r.status = Status(StatusCode::kIllConditioned,
                      fmt::format("the extended regressor ({}) is singular (condition number {:.3g})",
                                  structure.ToString(), ls.condition_number));
    return r;
  }
  const Eigen::VectorXd& p = ls.coefficients;
  Parameters& q = r.parameters;
  q = FromVector(p.head<7>());
  q.friction_velocity = friction_velocity;
  q = WithStructure(q, structure);
  if (constant) {
    const double e1 = p[constant_column], e2 = p[constant_column + 1];
    if (structure.Has(ModelExtension::kOffsets)) {
      q.theta_offset = q.k1 > 0.0 ? -e1 / q.k1 : 0.0;
      q.psi_offset = q.k3 > 0.0 ? -e2 / q.k3 : 0.0;
    } else {
      q.tau1_bias = -e1;
      q.tau2_bias = -e2;
    }
  }
  if (friction) {
    q.coulomb1 = std::max(p[friction_column], 0.0);
    q.coulomb2 = std::max(p[friction_column + 1], 0.0);
  }
  if (lag) q.actuator_lag = p[lag_column];
  std::string why;
  if (!q.IsValid(&why)) {
    // An unphysical extension (a negative lag from noise) is not a reason to give up the
    // start: clamp it; unphysical h, J are.
    if (q.actuator_lag && *q.actuator_lag < 0.0) q.actuator_lag = 0.0;
    if (!q.IsValid(&why)) {
      r.status = Status(StatusCode::kInsufficientExcitation,
                        "the extended regression gives unphysical parameters: " + why);
      return r;
    }
  }
  r.status = Status::Success();
  return r;
}

}  // namespace hosmid
