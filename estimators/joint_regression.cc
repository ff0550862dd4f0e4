#include "estimators/joint_regression.h"

#include <cmath>
#include <optional>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>

#include "estimators/equation_error_data.h"
#include "estimators/equation_error_details.h"
#include "estimators/least_squares.h"

namespace hosmid {

bool JointRegression::RegressionOptions::IsValid(std::string* why) const {
  return ConditionLimitIsValid(max_condition_number, "joint.max_condition_number", why) &&
         PrefilterCutoffIsValid(prefilter_cutoff_hz, "joint.prefilter_cutoff_hz", why);
}

void Fields(OptionsVisitor& v, JointRegression::RegressionOptions& o) {
  using R = JointRegression::Regressors;
  v.Enum("regressors", o.regressors, EnumNames<R>{{"exact", R::kExact}, {"linear", R::kLinear}});
  v.Boolean("reweight_channels", o.reweight_channels);
  v.Boolean("estimate_D", o.estimate_D);
  v.Number("prefilter_cutoff_hz", o.prefilter_cutoff_hz);
  v.Number("max_condition_number", o.max_condition_number);
}

void Fields(OptionsVisitor& v, JointRegression::Options& o) {
  TorqueAlignmentField(v, o.torque_alignment);
  Fields(v, static_cast<JointRegression::RegressionOptions&>(o));
}

void TorqueAlignmentField(OptionsVisitor& v, TorqueAlignment& alignment) {
  using T = TorqueAlignment;
  v.Enum("torque_alignment", alignment,
         EnumNames<T>{{"automatic", T::kAutomatic}, {"midpoint", T::kMidpoint}, {"held", T::kHeld}});
}

JointRegression::Result JointRegression::Solve(const EquationErrorData& w,
                                                const RegressionOptions& o) {
  Result r;
  const Eigen::Index n = w.size();
  const int columns = o.estimate_D ? 8 : 7;
  const bool exact = o.regressors == Regressors::kExact;
  // Row k of each channel of [Φ τ]; columns h, Jy, Jz, k1, k2, k3, k4 (, D), then τ.
  auto fill = [&](Eigen::Index k, auto& pitch, auto& yaw) {
    const double c = exact ? std::cos(w.theta[k]) : 1.0;
    const double s = exact ? std::sin(w.theta[k]) : 0.0;
    const double pitch_large_angle = w.psi_d[k] * w.psi_d[k] * s * c;             // ψ̇² s c
    const double yaw_large_angle = -s * s * w.psi_dd[k] - 2.0 * s * c * w.theta_d[k] * w.psi_d[k];
    pitch.setZero();
    yaw.setZero();
    // Pitch: h ψ̇ c + Jy θ̈ + D ψ̇² s c + k1 θ + k2 θ̇ = τ1.
    pitch[0] = w.psi_d[k] * c;
    pitch[1] = w.theta_dd[k] + (o.estimate_D ? 0.0 : pitch_large_angle);
    pitch[3] = w.theta[k];
    pitch[4] = w.theta_d[k];
    pitch[columns] = w.tau1[k];
    // Yaw: −h θ̇ c + D (−s² ψ̈ − 2 s c θ̇ ψ̇) + Jz ψ̈ + k3 ψ + k4 ψ̇ = τ2.
    yaw[0] = -w.theta_d[k] * c;
    yaw[1] = o.estimate_D ? 0.0 : yaw_large_angle;
    yaw[2] = w.psi_dd[k];
    yaw[5] = w.psi[k];
    yaw[6] = w.psi_d[k];
    yaw[columns] = w.tau2[k];
    if (o.estimate_D) {
      pitch[7] = pitch_large_angle;
      yaw[7] = yaw_large_angle;
    }
  };
  // One triangular factor of [Φ τ] per channel (estimators/equation_error_data.h): the
  // joint fit is the factor of both stacked, the reweighted fit that of both scaled.
  if (o.prefilter_cutoff_hz > 0.0 && !(o.prefilter_cutoff_hz * w.sample_time_s < 0.5)) {
    r.status = Status(StatusCode::kInvalidData,
                      fmt::format("joint.prefilter_cutoff_hz {} is above the Nyquist frequency "
                                  "{} Hz",
                                  o.prefilter_cutoff_hz, 0.5 / w.sample_time_s));
    return r;
  }
  // Named references, not a structured binding: clang 14 (the sanitizer and fuzz
  // builds) cannot capture a binding in the lambda below.
  const std::pair<Eigen::MatrixXd, Eigen::MatrixXd> factors =
      ChannelFactors(w, columns + 1, o.prefilter_cutoff_hz, fill);
  const Eigen::MatrixXd& pitch_factor = factors.first;
  const Eigen::MatrixXd& yaw_factor = factors.second;
  LeastSquaresSolution ls =
      SolveChannelFactors(pitch_factor, yaw_factor, columns, o.max_condition_number, 2 * n, o.reweight_channels);
  static constexpr const char* kColumnNames[8] = {"h", "Jy", "Jz", "k1", "k2", "k3", "k4", "D"};
  if (ls.zero_column >= 0) {
    r.status = Status(StatusCode::kInsufficientExcitation,
                      fmt::format("nothing in the window excites {}: its regressor is "
                                  "identically zero",
                                  kColumnNames[ls.zero_column]));
    return r;
  }
  auto channel_rms = [&](const Eigen::VectorXd& p, const Eigen::MatrixXd& factor) {
    return ResidualNormFromFactor(factor, p) / std::sqrt(static_cast<double>(n));
  };
  r.condition_number = ls.condition_number;
  if (!ls.usable()) {
    r.status = Status(StatusCode::kIllConditioned,
                      fmt::format("the joint regressor is singular (condition number {:.3g})",
                                  ls.condition_number));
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
  r.residual_rms_pitch = channel_rms(p, pitch_factor);
  r.residual_rms_yaw = channel_rms(p, yaw_factor);
  std::string why;
  if (!r.parameters.IsValid(&why)) {
    r.status = Status(StatusCode::kInsufficientExcitation,
                      "the joint regression gives unphysical parameters: " + why);
    return r;
  }
  r.status = Status::Success();
  return r;
}

Summary JointRegression::DoEstimate(std::span<const DifferentiatedDataset> records,
                                    const hosmid::Estimate* /*start*/) const {
  const EquationErrorData w = ExtractValidWindows(records, options_.torque_alignment);
  if (auto problem = CheckEquationErrorData(w, kMinEquationErrorSamples)) {
    return FailedSummary(std::move(*problem));
  }
  const Result r = Solve(w, options_);
  Summary s;
  s.SetStatus(r.status);
  s.condition_number = r.condition_number;
  s.samples_used = static_cast<std::size_t>(w.size());
  s.iterations = options_.reweight_channels ? 2 : 1;
  EquationErrorDetails& d = EquationErrorDetailsOf(&s);
  d.condition_number_joint = r.condition_number;
  d.residual_rms_pitch_Nm = r.residual_rms_pitch;
  d.residual_rms_yaw_Nm = r.residual_rms_yaw;
  if (r.status.succeeded()) {
    s.estimate.parameters = r.parameters;
    s.stages.emplace_back("joint", s.estimate);
  }
  return s;
}

}  // namespace hosmid
