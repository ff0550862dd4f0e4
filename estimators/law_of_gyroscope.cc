#include "estimators/law_of_gyroscope.h"

#include <cmath>

#include <fmt/format.h>

namespace hosmid {

bool LawOfGyroscope::Options::IsValid(std::string* why) const {
  auto fail = [why](const std::string& m) {
    if (why != nullptr) *why = m;
    return false;
  };
  if (!(min_rate_fraction > 0.0 && min_rate_fraction <= 1.0)) {
    return fail(fmt::format("law_of_gyroscope.min_rate_fraction must be in (0, 1], got {}",
                            min_rate_fraction));
  }
  if (!(min_torque_fraction >= 0.0 && min_torque_fraction <= 1.0)) {
    return fail(fmt::format("law_of_gyroscope.min_torque_fraction must be in [0, 1], got {}",
                            min_torque_fraction));
  }
  return true;
}

LawOfGyroscope::Result LawOfGyroscope::Run(const EquationErrorData& w) const {
  Result r;
  const bool pitch = options_.channels != Channels::kYaw;
  const bool yaw = options_.channels != Channels::kPitch;
  if (options_.form == Form::kLeastSquares) {
    // h = (Σ τ1 ψ̇ − Σ τ2 θ̇) / (Σ ψ̇² + Σ θ̇²), the minimizer of the two balances' residuals.
    double numerator = 0.0;
    double denominator = 0.0;
    if (pitch) {
      numerator += w.tau1.dot(w.psi_d);
      denominator += w.psi_d.squaredNorm();
    }
    if (yaw) {
      numerator -= w.tau2.dot(w.theta_d);
      denominator += w.theta_d.squaredNorm();
    }
    if (!(denominator > 0.0) || numerator == 0.0) {
      r.status = Status(StatusCode::kInsufficientExcitation,
                        "law of the gyroscope: no precession rate or no torque in the window");
      return r;
    }
    r.h = numerator / denominator;
    r.samples_used = static_cast<long>(w.size()) * ((pitch ? 1 : 0) + (yaw ? 1 : 0));
  } else {
    // Eq. 28: mean of the guarded per-sample ratios (Welford's running mean and variance,
    // accurate to round-off however many samples enter).
    double mean = 0.0;
    double squared_deviations = 0.0;
    long count = 0;
    auto accumulate = [&](const Eigen::VectorXd& torque, const Eigen::VectorXd& rate,
                          double sign) {
      const double rate_peak = rate.cwiseAbs().maxCoeff();
      const double torque_peak = torque.cwiseAbs().maxCoeff();
      if (!(rate_peak > 0.0) || !(torque_peak > 0.0)) return;
      const double rate_floor = options_.min_rate_fraction * rate_peak;
      const double torque_floor = options_.min_torque_fraction * torque_peak;
      for (Eigen::Index k = 0; k < rate.size(); ++k) {
        if (std::abs(rate[k]) < rate_floor || std::abs(torque[k]) < torque_floor) continue;
        const double ratio = sign * torque[k] / rate[k];
        ++count;
        const double delta = ratio - mean;
        mean += delta / static_cast<double>(count);
        squared_deviations += delta * (ratio - mean);
      }
    };
    if (pitch) accumulate(w.tau1, w.psi_d, 1.0);   // Eq. 27: h ≈ τ1 / ψ̇
    if (yaw) accumulate(w.tau2, w.theta_d, -1.0);  // Eq. 26: h ≈ −τ2 / θ̇
    if (count == 0) {
      r.status = Status(StatusCode::kInsufficientExcitation,
                        "law of the gyroscope: no sample with both torque and precession "
                        "rate above the guards");
      return r;
    }
    r.h = mean;
    r.ratio_spread = std::sqrt(squared_deviations / static_cast<double>(count));
    r.samples_used = count;
  }
  if (!(std::isfinite(r.h) && r.h > 0.0)) {
    r.status = Status(StatusCode::kInsufficientExcitation,
                      fmt::format("law of the gyroscope: h = {} is not positive (torques and "
                                  "rates are not related by a gyroscopic coupling)",
                                  r.h));
    return r;
  }
  r.status = Status::Success();
  return r;
}

}  // namespace hosmid
