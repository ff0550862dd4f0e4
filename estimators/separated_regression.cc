#include "estimators/separated_regression.h"

#include <cmath>

#include <fmt/format.h>

#include "estimators/equation_error_data.h"
#include "estimators/equation_error_details.h"
#include "estimators/least_squares.h"
#include "estimators/paper_stages.h"

namespace hosmid {

bool SeparatedRegression::Options::IsValid(std::string* why) const {
  if (!PaperStrategyOptionsAreValid(*this, "separated", why) ||
      !PrefilterCutoffIsValid(prefilter_cutoff_hz, "separated.prefilter_cutoff_hz", why)) {
    return false;
  }
  if (joint.estimate_D) {
    if (why != nullptr) {
      *why = "separated.joint.estimate_D is not supported: Eq. 34 assumes D = Jy";
    }
    return false;
  }
  return true;
}

void Fields(OptionsVisitor& v, SeparatedRegression::Options& o) {
  using R = SeparatedRegression::Regressors;
  PaperStrategyFields(v, o);
  v.Enum("regressors", o.regressors, EnumNames<R>{{"exact", R::kExact}, {"linear", R::kLinear}});
  v.Number("prefilter_cutoff_hz", o.prefilter_cutoff_hz);
}

Summary SeparatedRegression::DoEstimate(std::span<const DifferentiatedDataset> records,
                                        const hosmid::Estimate* start) const {
  Summary s;
  const std::optional<PaperStrategyStart> begin = StartPaperStrategy(records, options_, start, &s);
  if (!begin) return s;
  const EquationErrorData& w = begin->window;
  const LargeParameters& large = begin->large;
  const double h = large.h;
  const double Jy = large.Jy;
  const double Jz = large.Jz;

  // Eq. 34: per channel, known terms on the left, two small parameters regressed:
  // rows [θ θ̇ | y_pitch] and [ψ ψ̇ | y_yaw].
  const Eigen::Index n = w.size();
  const bool exact = options_.regressors == Regressors::kExact;
  auto fill = [&](Eigen::Index k, auto& pitch, auto& yaw) {
    pitch << w.theta[k], w.theta_d[k], 0.0;
    yaw << w.psi[k], w.psi_d[k], 0.0;
    if (exact) {
      const double c = std::cos(w.theta[k]);
      const double sn = std::sin(w.theta[k]);
      pitch[2] = w.tau1[k] - h * w.psi_d[k] * c - Jy * (w.theta_dd[k] + w.psi_d[k] * w.psi_d[k] * sn * c);
      yaw[2] = w.tau2[k] + h * w.theta_d[k] * c - Jz * w.psi_dd[k] +
               Jy * (sn * sn * w.psi_dd[k] + 2.0 * sn * c * w.theta_d[k] * w.psi_d[k]);
    } else {
      // θ̈ − a24 ψ̇ − b21 τ1 and ψ̈ − a42 θ̇ − b42 τ2 (Eq. 34), A-row units (1/s²·rad).
      pitch[2] = w.theta_dd[k] + (h / Jy) * w.psi_d[k] - w.tau1[k] / Jy;
      yaw[2] = w.psi_dd[k] - (h / Jz) * w.theta_d[k] - w.tau2[k] / Jz;
    }
  };
  if (options_.prefilter_cutoff_hz > 0.0 && !(options_.prefilter_cutoff_hz * w.sample_time_s < 0.5)) {
    s.status = StatusCode::kInvalidData;
    s.message = fmt::format("separated.prefilter_cutoff_hz {} is above the Nyquist frequency",
                            options_.prefilter_cutoff_hz);
    return s;
  }
  const auto [pitch_factor, yaw_factor] =
      ChannelFactors(w, 3, options_.prefilter_cutoff_hz, fill);
  const LeastSquaresSolution pitch =
      FirstSolution(SolveScaledLeastSquaresFromFactor(pitch_factor, 2, options_.max_condition_number), n);
  const LeastSquaresSolution yaw =
      FirstSolution(SolveScaledLeastSquaresFromFactor(yaw_factor, 2, options_.max_condition_number), n);
  EquationErrorDetailsOf(&s).condition_number_separated_pitch = pitch.condition_number;
  EquationErrorDetailsOf(&s).condition_number_separated_yaw = yaw.condition_number;
  s.condition_number = std::max(pitch.condition_number, yaw.condition_number);
  if (pitch.zero_column >= 0 || yaw.zero_column >= 0) {
    s.status = StatusCode::kInsufficientExcitation;
    s.message = "Eq. 34: a regressor (theta, theta_d, psi or psi_d) is identically zero";
    return s;
  }
  if (!pitch.usable() || !yaw.usable()) {
    s.status = StatusCode::kIllConditioned;
    s.message = fmt::format("Eq. 34: singular regressor (condition numbers {:.3g}, {:.3g})",
                            pitch.condition_number, yaw.condition_number);
    return s;
  }
  Parameters p;
  p.h = h;
  p.Jy = Jy;
  p.Jz = Jz;
  if (exact) {
    p.k1 = pitch.coefficients[0];
    p.k2 = pitch.coefficients[1];
    p.k3 = yaw.coefficients[0];
    p.k4 = yaw.coefficients[1];
  } else {
    // The regression gave [a21, a22] and [a43, a44].
    p.k1 = -pitch.coefficients[0] * Jy;
    p.k2 = -pitch.coefficients[1] * Jy;
    p.k3 = -yaw.coefficients[0] * Jz;
    p.k4 = -yaw.coefficients[1] * Jz;
  }
  std::string why;
  if (!p.IsValid(&why)) {
    s.status = StatusCode::kFailure;
    s.message = "Eq. 34 gives unphysical parameters: " + why;
    return s;
  }
  s.estimate.parameters = p;
  s.stages.emplace_back("separated", s.estimate);
  s.SetStatus(large.status);
  return s;
}

}  // namespace hosmid
