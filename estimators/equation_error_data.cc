#include "estimators/equation_error_data.h"

#include <algorithm>
#include <array>
#include <cmath>

#include <fmt/format.h>

#include "core/check.h"
#include "solvers/row_block_qr.h"

namespace hosmid {

Eigen::MatrixXd EquationErrorData::States() const {
  Eigen::MatrixXd x(size(), 4);
  x << theta, theta_d, psi, psi_d;
  return x;
}

const EquationErrorData::Piece& EquationErrorData::PieceOf(Eigen::Index k) const {
  for (const Piece& piece : pieces) {
    if (k >= piece.begin && k < piece.end) return piece;
  }
  HOSMID_CHECK(false && "row outside every piece");
  return pieces.front();
}

EquationErrorData ExtractValidWindow(const DifferentiatedDataset& data, TorqueAlignment alignment) {
  if (alignment == TorqueAlignment::kAutomatic) {
    alignment = data.differentiator == "truth" ? TorqueAlignment::kHeld : TorqueAlignment::kMidpoint;
  }
  EquationErrorData w;
  const Eigen::Index n = static_cast<Eigen::Index>(data.valid_size());
  w.first_index = data.valid_begin;
  w.sample_time_s = data.size() >= 2 ? data.sample_time_s() : 0.0;
  for (Eigen::VectorXd* v : {&w.theta, &w.theta_d, &w.psi, &w.psi_d, &w.theta_dd, &w.psi_dd,
                             &w.tau1, &w.tau2}) {
    v->resize(n);
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    const std::size_t k = data.valid_begin + static_cast<std::size_t>(i);
    w.theta[i] = data.x[k][0];
    w.theta_d[i] = data.x[k][1];
    w.psi[i] = data.x[k][2];
    w.psi_d[i] = data.x[k][3];
    w.theta_dd[i] = data.acceleration[k][0];
    w.psi_dd[i] = data.acceleration[k][1];
    if (alignment == TorqueAlignment::kMidpoint && k > 0) {
      w.tau1[i] = 0.5 * (data.torque[k - 1][0] + data.torque[k][0]);
      w.tau2[i] = 0.5 * (data.torque[k - 1][1] + data.torque[k][1]);
    } else {
      w.tau1[i] = data.torque[k][0];
      w.tau2[i] = data.torque[k][1];
    }
  }
  w.pieces.push_back({0, n, w.sample_time_s});
  return w;
}

EquationErrorData ExtractValidWindows(std::span<const DifferentiatedDataset> records, TorqueAlignment alignment) {
  HOSMID_CHECK(!records.empty());
  if (records.size() == 1) return ExtractValidWindow(records.front(), alignment);
  std::vector<EquationErrorData> windows;
  Eigen::Index rows = 0;
  for (const DifferentiatedDataset& record : records) {
    windows.push_back(ExtractValidWindow(record, alignment));
    rows += windows.back().size();
  }
  EquationErrorData w;
  w.first_index = windows.front().first_index;
  const std::array<Eigen::VectorXd EquationErrorData::*, 8> columns = {
      &EquationErrorData::theta,    &EquationErrorData::theta_d, &EquationErrorData::psi,
      &EquationErrorData::psi_d,    &EquationErrorData::theta_dd, &EquationErrorData::psi_dd,
      &EquationErrorData::tau1,     &EquationErrorData::tau2};
  for (auto column : columns) (w.*column).resize(rows);
  Eigen::Index at = 0;
  for (const EquationErrorData& one : windows) {
    for (auto column : columns) (w.*column).segment(at, one.size()) = one.*column;
    w.pieces.push_back({at, at + one.size(), one.sample_time_s});
    w.sample_time_s = std::max(w.sample_time_s, one.sample_time_s);
    at += one.size();
  }
  return w;
}

std::optional<Status> CheckEquationErrorData(const EquationErrorData& w, std::size_t min_samples) {
  const auto n = static_cast<std::size_t>(w.size());
  if (n < min_samples) {
    return Status(StatusCode::kInvalidData,
                  fmt::format("too few valid samples: {} (at least {} needed)", n, min_samples));
  }
  if (w.tau1.cwiseAbs().maxCoeff() == 0.0 && w.tau2.cwiseAbs().maxCoeff() == 0.0) {
    return Status(StatusCode::kInsufficientExcitation,
                  "the torques do not excite the system: tau1 and tau2 are zero over the "
                  "valid window");
  }
  const double rate_peak =
      std::max(w.theta_d.cwiseAbs().maxCoeff(), w.psi_d.cwiseAbs().maxCoeff());
  if (rate_peak == 0.0) {
    return Status(StatusCode::kInsufficientExcitation,
                  "the gimbals do not move: the rates are zero over the valid window");
  }
  return std::nullopt;
}

void ZeroPhaseLowPass(double cutoff_hz, double sample_time_s, Eigen::Ref<Eigen::VectorXd> signal) {
  HOSMID_CHECK(cutoff_hz > 0.0 && sample_time_s > 0.0 && cutoff_hz * sample_time_s < 0.5);
  const double k = std::tan(M_PI * cutoff_hz * sample_time_s);
  const double norm = 1.0 / (1.0 + std::sqrt(2.0) * k + k * k);
  const double b0 = k * k * norm;
  const double b1 = 2.0 * b0;
  const double b2 = b0;
  const double a1 = 2.0 * (k * k - 1.0) * norm;
  const double a2 = (1.0 - std::sqrt(2.0) * k + k * k) * norm;
  auto pass = [&](auto index) {
    double x1 = 0.0, x2 = 0.0, y1 = 0.0, y2 = 0.0;
    for (Eigen::Index i = 0; i < signal.size(); ++i) {
      double& v = signal[index(i)];
      const double y = b0 * v + b1 * x1 + b2 * x2 - a1 * y1 - a2 * y2;
      x2 = x1;
      x1 = v;
      y2 = y1;
      y1 = y;
      v = y;
    }
  };
  pass([](Eigen::Index i) { return i; });
  pass([&](Eigen::Index i) { return signal.size() - 1 - i; });
}

Parameters UnknownParameters() {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  Parameters p;
  p.h = p.Jy = p.Jz = p.k1 = p.k2 = p.k3 = p.k4 = kNaN;
  return p;
}

Summary FailedSummary(Status status) {
  Summary s;
  s.SetStatus(std::move(status));
  return s;
}

LeastSquaresSolution SolveChannelFactors(const Eigen::MatrixXd& pitch_factor, const Eigen::MatrixXd& yaw_factor,
                                         int columns, double max_condition_number, Eigen::Index rows, bool reweight) {
  auto solve = [&](double pitch_weight, double yaw_weight) {
    RowBlockQr both(columns + 1);
    both.AddRows(pitch_weight * pitch_factor);
    both.AddRows(yaw_weight * yaw_factor);
    return FirstSolution(SolveScaledLeastSquaresFromFactor(both.R(), columns, max_condition_number), rows);
  };
  LeastSquaresSolution ls = solve(1.0, 1.0);
  if (reweight && ls.coefficients.allFinite() && ls.coefficients.size() == columns) {
    // Each channel's residual RMS over its rows/2 rows.
    const double per_row = std::sqrt(0.5 * static_cast<double>(rows));
    const double pitch = ResidualNormFromFactor(pitch_factor, ls.coefficients) / per_row;
    const double yaw = ResidualNormFromFactor(yaw_factor, ls.coefficients) / per_row;
    if (pitch > 0.0 && yaw > 0.0 && std::isfinite(pitch) && std::isfinite(yaw)) ls = solve(1.0 / pitch, 1.0 / yaw);
  }
  return ls;
}

}  // namespace hosmid
