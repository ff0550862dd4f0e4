#include "estimators/inertia_newton_raphson.h"

#include <array>
#include <cmath>
#include <utility>

#include <fmt/format.h>

#include "estimators/least_squares.h"
#include "solvers/newton_raphson.h"

namespace hosmid {

bool InertiaNewtonRaphson::Options::IsValid(std::string* why) const {
  auto fail = [why](const std::string& m) {
    if (why != nullptr) *why = m;
    return false;
  };
  if (max_iterations < 1) {
    return fail(fmt::format("newton_raphson.max_iterations must be ≥ 1, got {}", max_iterations));
  }
  if (!(relative_tolerance > 0.0 && relative_tolerance < 1.0)) {
    return fail(fmt::format("newton_raphson.relative_tolerance must be in (0, 1), got {}",
                            relative_tolerance));
  }
  if (!(initial_Jy_kg_m2 >= 0.0) || !(initial_Jz_kg_m2 >= 0.0) ||
      !std::isfinite(initial_Jy_kg_m2) || !std::isfinite(initial_Jz_kg_m2)) {
    return fail("newton_raphson.initial_Jy_kg_m2 and initial_Jz_kg_m2 must be finite and ≥ 0 "
                "(0 = automatic)");
  }
  if (!(max_condition_number > 1.0)) {
    return fail(fmt::format("newton_raphson.max_condition_number must be > 1, got {}",
                            max_condition_number));
  }
  return true;
}

namespace {

// A positive starting inertia for a channel: the unconstrained identification
// rate_dd = X a + b τ (B free) gives J0 = 1/b; if that is not positive (collinear τ and
// gyroscopic rate under noise), the gyroscopic balance J θ̈ ~ h ψ̇ gives a scale.
double AutomaticStart(const EquationErrorData& w, const Eigen::VectorXd& acceleration,
                      const Eigen::VectorXd& torque, const Eigen::VectorXd& cross_rate,
                      double h, double max_condition) {
  // Rows [x(t_k)ᵀ τ_k | rate_dd_k].
  const Eigen::MatrixXd factor = StreamedFactor(w.size(), 6, [&](Eigen::Index k, auto& row) {
    row << w.theta[k], w.theta_d[k], w.psi[k], w.psi_d[k], torque[k], acceleration[k];
  });
  const LeastSquaresSolution free =
      FirstSolution(SolveScaledLeastSquaresFromFactor(factor, 5, max_condition * 1e3), w.size());
  if (free.zero_column < 0 && free.coefficients.allFinite() && free.coefficients[4] > 0.0) {
    return 1.0 / free.coefficients[4];
  }
  const double acceleration_peak = acceleration.cwiseAbs().maxCoeff();
  const double rate_peak = cross_rate.cwiseAbs().maxCoeff();
  if (acceleration_peak > 0.0 && rate_peak > 0.0) return h * rate_peak / acceleration_peak;
  return std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

InertiaNewtonRaphson::Result InertiaNewtonRaphson::Run(const EquationErrorData& w, double h,
                                                       const std::optional<Parameters>& start) const {
  Result r;
  // Rows [x(t_k)ᵀ | θ̈_k τ1_k ψ̈_k τ2_k]: four right-hand sides, one factorization.
  const Eigen::MatrixXd factor = StreamedFactor(w.size(), 8, [&](Eigen::Index k, auto& row) {
    row << w.theta[k], w.theta_d[k], w.psi[k], w.psi_d[k], w.theta_dd[k], w.tau1[k], w.psi_dd[k],
        w.tau2[k];
  });
  const MultiLeastSquaresSolution ls =
      SolveScaledLeastSquaresFromFactor(factor, 4, options_.max_condition_number);
  r.condition_number = ls.condition_number;
  if (ls.zero_column >= 0) {
    r.status = Status(StatusCode::kInsufficientExcitation,
                      fmt::format("Eq. 31: state {} is identically zero over the window",
                                  std::array<const char*, 4>{"theta", "theta_d", "psi", "psi_d"}[
                                      static_cast<std::size_t>(ls.zero_column)]));
    return r;
  }
  if (!ls.well_conditioned) {
    r.status = Status(StatusCode::kIllConditioned,
                      fmt::format("Eq. 31: the state regressor is singular (condition number "
                                  "{:.3g})",
                                  ls.condition_number));
    return r;
  }
  // a(J) = X⁺ acceleration − X⁺ torque / J (row 2 from columns 0, 1; row 4 from 2, 3).
  const Eigen::Vector4d alpha2 = ls.coefficients.col(0);
  const Eigen::Vector4d beta2 = ls.coefficients.col(1);
  const Eigen::Vector4d alpha4 = ls.coefficients.col(2);
  const Eigen::Vector4d beta4 = ls.coefficients.col(3);

  // a(J) is affine in 1/J, so f has a positive root only if J* = (β4 − h)/α4 > 0 (pitch)
  // and (β'2 + h)/α'2 > 0 (yaw). Otherwise Newton would run to infinity: report it.
  const double root_Jy = (beta2[3] - h) / alpha2[3];
  const double root_Jz = (beta4[1] + h) / alpha4[1];
  if (!(root_Jy > 0.0) || !(root_Jz > 0.0) || !std::isfinite(root_Jy) || !std::isfinite(root_Jz)) {
    r.status = Status(
        StatusCode::kIllConditioned,
        fmt::format("Eq. 31 has no positive root for h = {:.9g} (pitch root {:.3g}, yaw root "
                    "{:.3g}): the row identification of the torque alone gives a gyroscopic "
                    "coefficient ≈ h, so Eq. 31 needs h far more accurately than Eq. 28 "
                    "provides on this record",
                    h, root_Jy, root_Jz));
    return r;
  }
  auto pick_start = [&](double option, double from_start, const Eigen::VectorXd& acc,
                        const Eigen::VectorXd& torque, const Eigen::VectorXd& cross_rate) {
    if (option > 0.0) return option;
    if (std::isfinite(from_start) && from_start > 0.0) return from_start;
    return AutomaticStart(w, acc, torque, cross_rate, h, options_.max_condition_number);
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  r.initial_Jy = pick_start(options_.initial_Jy_kg_m2, start ? start->Jy : nan, w.theta_dd,
                            w.tau1, w.psi_d);
  r.initial_Jz = pick_start(options_.initial_Jz_kg_m2, start ? start->Jz : nan, w.psi_dd,
                            w.tau2, w.theta_d);
  if (!(r.initial_Jy > 0.0) || !(r.initial_Jz > 0.0)) {
    r.status = Status(StatusCode::kInsufficientExcitation,
                      "Eq. 31: no positive starting inertia (no acceleration or rate in the "
                      "window)");
    return r;
  }

  NewtonRaphsonOptions nr;
  nr.max_iterations = options_.max_iterations;
  nr.relative_tolerance = options_.relative_tolerance;
  nr.lower_bound = 0.0;  // inertias stay positive
  // Eq. 31: f(Jy) = a24(Jy) + h/Jy, a24(Jy) = α4 − β4/Jy.
  const NewtonRaphsonResult jy = NewtonRaphson(
      [&](double j) {
        const double a24 = alpha2[3] - beta2[3] / j;
        return std::make_pair(a24 + h / j, (beta2[3] - h) / (j * j));
      },
      r.initial_Jy, nr);
  // Yaw analogue: g(Jz) = a42(Jz) − h/Jz, a42(Jz) = α'2 − β'2/Jz.
  const NewtonRaphsonResult jz = NewtonRaphson(
      [&](double j) {
        const double a42 = alpha4[1] - beta4[1] / j;
        return std::make_pair(a42 - h / j, (beta4[1] + h) / (j * j));
      },
      r.initial_Jz, nr);
  r.Jy = jy.x;
  r.Jz = jz.x;
  r.iterations_Jy = jy.iterations;
  r.iterations_Jz = jz.iterations;
  r.residual_Jy = jy.f;
  r.residual_Jz = jz.f;
  r.row2 = alpha2 - beta2 / r.Jy;
  r.row4 = alpha4 - beta4 / r.Jz;
  const bool finite = std::isfinite(r.Jy) && std::isfinite(r.Jz) && r.Jy > 0.0 && r.Jz > 0.0;
  // A zero derivative or a non-finite f (not usable()) means Newton found no root.
  if (!finite || !jy.status.usable() || !jz.status.usable()) {
    r.status = Status(StatusCode::kInsufficientExcitation,
                      fmt::format("Eq. 31 has no positive root: Jy {} ({}), Jz {} ({})", r.Jy,
                                  jy.status.message, r.Jz, jz.status.message));
    return r;
  }
  if (!jy.status.succeeded() || !jz.status.succeeded()) {
    r.status = Status(StatusCode::kNotConverged,
                      fmt::format("Eq. 31 Newton–Raphson: Jy {}, Jz {}", jy.status.message,
                                  jz.status.message));
    return r;
  }
  r.status = Status::Success();
  return r;
}

}  // namespace hosmid
