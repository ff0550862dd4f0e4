#include "estimators/joint_regression.h"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "estimators/least_squares.h"

namespace hosmid {

bool JointRegression::Options::IsValid(std::string* why) const {
  if (!(max_condition_number > 1.0)) {
    if (why != nullptr) {
      *why = fmt::format("joint.max_condition_number must be > 1, got {}", max_condition_number);
    }
    return false;
  }
  if (!(prefilter_cutoff_hz >= 0.0) || !std::isfinite(prefilter_cutoff_hz)) {
    if (why != nullptr) {
      *why = fmt::format("joint.prefilter_cutoff_hz must be ≥ 0 (0 = off), got {}",
                         prefilter_cutoff_hz);
    }
    return false;
  }
  return true;
}

JointRegression::JointRegression() : JointRegression(Options()) {}

JointRegression::JointRegression(const Options& options) : options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument(why);
}

JointRegression::Result JointRegression::Solve(const EquationErrorData& w, const Options& o) {
  Result r;
  const Eigen::Index n = w.size();
  const int columns = o.estimate_D ? 8 : 7;
  // Φ: rows [0, n) pitch, [n, 2n) yaw; columns h, Jy, Jz, k1, k2, k3, k4 (, D).
  Eigen::MatrixXd phi = Eigen::MatrixXd::Zero(2 * n, columns);
  Eigen::VectorXd tau(2 * n);
  const bool exact = o.regressors == Regressors::kExact;
  for (Eigen::Index k = 0; k < n; ++k) {
    const double c = exact ? std::cos(w.theta[k]) : 1.0;
    const double s = exact ? std::sin(w.theta[k]) : 0.0;
    const double pitch_large_angle = w.psi_d[k] * w.psi_d[k] * s * c;             // ψ̇² s c
    const double yaw_large_angle = -s * s * w.psi_dd[k] - 2.0 * s * c * w.theta_d[k] * w.psi_d[k];
    // Pitch: h ψ̇ c + Jy θ̈ + D ψ̇² s c + k1 θ + k2 θ̇ = τ1.
    phi(k, 0) = w.psi_d[k] * c;
    phi(k, 1) = w.theta_dd[k] + (o.estimate_D ? 0.0 : pitch_large_angle);
    phi(k, 3) = w.theta[k];
    phi(k, 4) = w.theta_d[k];
    tau[k] = w.tau1[k];
    // Yaw: −h θ̇ c + D (−s² ψ̈ − 2 s c θ̇ ψ̇) + Jz ψ̈ + k3 ψ + k4 ψ̇ = τ2.
    const Eigen::Index m = n + k;
    phi(m, 0) = -w.theta_d[k] * c;
    phi(m, 1) = o.estimate_D ? 0.0 : yaw_large_angle;
    phi(m, 2) = w.psi_dd[k];
    phi(m, 5) = w.psi[k];
    phi(m, 6) = w.psi_d[k];
    tau[m] = w.tau2[k];
    if (o.estimate_D) {
      phi(k, 7) = pitch_large_angle;
      phi(m, 7) = yaw_large_angle;
    }
  }
  if (o.prefilter_cutoff_hz > 0.0) {
    if (!(o.prefilter_cutoff_hz * w.sample_time_s < 0.5)) {
      r.status = EstimatorStatus::kInvalidData;
      r.message = fmt::format("joint.prefilter_cutoff_hz {} is above the Nyquist frequency {} Hz",
                              o.prefilter_cutoff_hz, 0.5 / w.sample_time_s);
      return r;
    }
    // Each channel's rows are one time series per column.
    for (Eigen::Index begin : {Eigen::Index{0}, n}) {
      for (int j = 0; j < columns; ++j) {
        ZeroPhaseLowPass(o.prefilter_cutoff_hz, w.sample_time_s, phi.col(j).segment(begin, n));
      }
      ZeroPhaseLowPass(o.prefilter_cutoff_hz, w.sample_time_s, tau.segment(begin, n));
    }
  }
  LeastSquaresSolution ls = SolveScaledLeastSquares(phi, tau, o.max_condition_number);
  static constexpr const char* kColumnNames[8] = {"h", "Jy", "Jz", "k1", "k2", "k3", "k4", "D"};
  if (ls.zero_column >= 0) {
    r.status = EstimatorStatus::kInsufficientExcitation;
    r.message = fmt::format("nothing in the window excites {}: its regressor is identically zero",
                            kColumnNames[ls.zero_column]);
    return r;
  }
  auto channel_rms = [&](const Eigen::VectorXd& p, Eigen::Index begin) {
    return (phi.middleRows(begin, n) * p - tau.segment(begin, n)).norm() /
           std::sqrt(static_cast<double>(n));
  };
  if (o.reweight_channels && ls.coefficients.allFinite()) {
    const double rms_pitch = channel_rms(ls.coefficients, 0);
    const double rms_yaw = channel_rms(ls.coefficients, n);
    if (rms_pitch > 0.0 && rms_yaw > 0.0 && std::isfinite(rms_pitch) && std::isfinite(rms_yaw)) {
      Eigen::MatrixXd weighted = phi;
      Eigen::VectorXd weighted_tau = tau;
      weighted.topRows(n) /= rms_pitch;
      weighted_tau.head(n) /= rms_pitch;
      weighted.bottomRows(n) /= rms_yaw;
      weighted_tau.tail(n) /= rms_yaw;
      ls = SolveScaledLeastSquares(weighted, weighted_tau, o.max_condition_number);
    }
  }
  r.condition_number = ls.condition_number;
  if (!ls.usable()) {
    r.status = EstimatorStatus::kIllConditioned;
    r.message = fmt::format("the joint regressor is singular (condition number {:.3g})",
                            ls.condition_number);
    return r;
  }
  const Eigen::VectorXd& p = ls.coefficients;
  r.parameters.h = p[0];
  r.parameters.Jy = p[1];
  r.parameters.Jz = p[2];
  r.parameters.k1 = p[3];
  r.parameters.k2 = p[4];
  r.parameters.k3 = p[5];
  r.parameters.k4 = p[6];
  if (o.estimate_D) r.parameters.D = p[7];
  r.residual_rms_pitch = channel_rms(p, 0);
  r.residual_rms_yaw = channel_rms(p, n);
  std::string why;
  if (!r.parameters.IsValid(&why)) {
    r.status = EstimatorStatus::kInsufficientExcitation;
    r.message = "the joint regression gives unphysical parameters: " + why;
    return r;
  }
  r.status = EstimatorStatus::kSuccess;
  return r;
}

Summary JointRegression::DoEstimate(const DifferentiatedDataset& data,
                                    const hosmid::Estimate* /*start*/) const {
  const EquationErrorData w = ExtractValidWindow(data, options_.torque_alignment);
  if (auto problem = CheckEquationErrorData(w, kMinEquationErrorSamples)) {
    return FailedSummary(problem->status, problem->message);
  }
  const Result r = Solve(w, options_);
  Summary s;
  s.status = r.status;
  s.message = r.message;
  s.condition_number = r.condition_number;
  s.samples_used = static_cast<std::size_t>(w.size());
  s.iterations = options_.reweight_channels ? 2 : 1;
  s.diagnostics["condition_number_joint"] = r.condition_number;
  s.diagnostics["residual_rms_pitch_Nm"] = r.residual_rms_pitch;
  s.diagnostics["residual_rms_yaw_Nm"] = r.residual_rms_yaw;
  if (r.ok()) {
    s.estimate.parameters = r.parameters;
    s.stages.emplace_back("joint", s.estimate);
  }
  return s;
}

}  // namespace hosmid
