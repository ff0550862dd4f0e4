#ifndef HOSMID_ESTIMATORS_INERTIA_NEWTON_RAPHSON_H_
#define HOSMID_ESTIMATORS_INERTIA_NEWTON_RAPHSON_H_

// Stage 2 of the paper's method: Jy and Jz by Newton–Raphson (Eqs. 29–31).
//
// For a candidate Jy, B's pitch row is [1/Jy, 0]; identify row 2 of A (Eq. 7) by least
// squares over the valid window,
//   θ̈ − τ1/Jy = a21 θ + a22 θ̇ + a23 ψ + a24 ψ̇,
// and require its fourth element to be the gyroscopic coupling of Eq. 7:
//   Eq. 31:  f(Jy) = a24(Jy) + h/Jy = 0.
// The same for Jz with row 4 (B's yaw row [0, 1/Jz]):
//   ψ̈ − τ2/Jz = a41 θ + a42 θ̇ + a43 ψ + a44 ψ̇,   g(Jz) = a42(Jz) − h/Jz = 0.
// Each Newton step re-runs the row identification at the candidate inertia. The regressor
// X = [θ θ̇ ψ ψ̇] does not depend on it, so X is factorized once and every step's
// identification a(J) = X⁺ θ̈ − X⁺ τ1 / J costs one back-substitution; a(J) is affine in
// 1/J, so f'(J) is exact. The paper reports convergence in about four iterations.

#include <limits>
#include <optional>
#include <string>

#include <Eigen/Core>

#include "core/status.h"
#include "estimators/equation_error_data.h"

namespace hosmid {

class InertiaNewtonRaphson {
 public:
  struct Options {
    int max_iterations = 50;           // Newton steps per inertia (Eq. 31)
    double relative_tolerance = 1e-12;  // stop when |ΔJ| ≤ tol · J (1)
    // Starting Jy, Jz, kg·m²; 0 = automatic (a chained start estimate if given, else the
    // unconstrained row regression with b21 (b42) as a fifth unknown, Eq. 11 with B free).
    double initial_Jy_kg_m2 = 0.0;
    double initial_Jz_kg_m2 = 0.0;
    // Row regressions with a larger (column-scaled) condition number are singular (1).
    double max_condition_number = 1e10;
    bool IsValid(std::string* why) const;
  };

  struct Result {
    // kSuccess; kNotConverged (a Newton iteration limit); or why there is no root
    // (kInsufficientExcitation, kIllConditioned). Jy, Jz may be used when usable().
    Status status;
    double Jy = std::numeric_limits<double>::quiet_NaN();  // kg·m²
    double Jz = std::numeric_limits<double>::quiet_NaN();  // kg·m²
    int iterations_Jy = -1;  // Newton steps on Eq. 31
    int iterations_Jz = -1;  // Newton steps on its yaw analogue
    double residual_Jy = std::numeric_limits<double>::quiet_NaN();  // f(Jy) at the end, 1/s
    double residual_Jz = std::numeric_limits<double>::quiet_NaN();  // g(Jz) at the end, 1/s
    double initial_Jy = std::numeric_limits<double>::quiet_NaN();   // where Newton started
    double initial_Jz = std::numeric_limits<double>::quiet_NaN();
    // Rows 2 and 4 of A (Eq. 7) identified at the final Jy, Jz.
    Eigen::Vector4d row2 = Eigen::Vector4d::Constant(std::numeric_limits<double>::quiet_NaN());
    Eigen::Vector4d row4 = Eigen::Vector4d::Constant(std::numeric_limits<double>::quiet_NaN());
    double condition_number = std::numeric_limits<double>::quiet_NaN();  // of X, scaled
  };

  explicit InertiaNewtonRaphson(const Options& options) : options_(options) {}

  /// Jy, Jz for a known h > 0 (N·m·s). `start`, if set, supplies starting inertias.
  Result Run(const EquationErrorData& window, double h,
             const std::optional<Parameters>& start = std::nullopt) const;

 private:
  Options options_;
};

}  // namespace hosmid

#endif  // HOSMID_ESTIMATORS_INERTIA_NEWTON_RAPHSON_H_
