#ifndef HOSMID_SOLVERS_CRAMER_RAO_BOUND_H_
#define HOSMID_SOLVERS_CRAMER_RAO_BOUND_H_

// The Cramér–Rao lower bound (docs/conventions.md §4) on the covariance of any unbiased estimator of
// the parameters from the measured angles y_k = [θ(t_k), ψ(t_k)] + e_k, with e_k
// white Gaussian N(0, σ² I):
//
//   F = Σ_k S_kᵀ S_k / σ²,   S_k = ∂y_k/∂q (2 × dim q),   Cov(q̂) ⪰ F⁻¹,
//
// q = [h, Jy, Jz, k1..k4] (+ D) (+ the initial state x(t_0) as nuisance parameters,
// which widens the bound on the parameters by the Schur complement). The output
// sensitivities S_k come from solvers/output_sensitivities.h.

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "core/dynamics.h"
#include "core/excitation.h"
#include "core/parameters.h"

namespace hosmid {

struct CramerRaoOptions {
  // RK4 steps per zero-order-hold interval of the sensitivity integration; 0 =
  // AutomaticSubsteps (core/zoh_integrator.h), 3 for the paper's gyroscope at 3 kHz.
  int substeps = 0;
  // Treat x(t_0) as unknown (nuisance parameters), as the output-error fit does.
  bool estimate_initial_state = true;
  // Include D as an unknown (else D = Jy, docs/conventions.md §1).
  bool estimate_inertia_difference = false;

  bool IsValid(std::string* why) const;
};

struct CramerRaoBoundResult {
  // F⁻¹ in physical units over [h, Jy, Jz, k1..k4, (D), (θ0, θ̇0, ψ0, ψ̇0)].
  Eigen::MatrixXd covariance;
  // √diag(F⁻¹) of [h, Jy, Jz, k1..k4].
  ParameterVector standard_deviations = ParameterVector::Constant(std::nan(""));
  // standard_deviations / |p|, dimensionless.
  ParameterVector relative_standard_deviations = ParameterVector::Constant(std::nan(""));
  // Of D, if estimated.
  std::optional<double> inertia_difference_standard_deviation;
  // Of x(t_0), if estimated.
  std::optional<State4d> initial_state_standard_deviations;
  // Reciprocal condition number of the column-equilibrated F (0 = singular).
  double reciprocal_condition_number = 0.0;
  // max |θ_k|, |ψ_k| of the model's response over the record, rad (the sensitivity pass's
  // own outputs, bit for bit the RK4 pass at the same substeps); 0 if it diverged.
  double peak_angle_rad = 0.0;
  // False if the model diverged or F is numerically singular; the fields above are
  // then NaN.
  bool regular = false;
};

/// The bound for true parameters `p` under the zero-order-held profile `u` from
/// x(t_0) = initial_state with measurement noise 1σ = sigma_rad. Throws
/// std::invalid_argument on invalid parameters, options, profile or sigma ≤ 0.
CramerRaoBoundResult CramerRaoBound(const Parameters& p, const TorqueProfile& u,
                                    const State4d& initial_state, double sigma_rad,
                                    const CramerRaoOptions& options = {});

/// The same on a grid t with torque[k] held over [t_k, t_{k+1}) (e.g. a dataset's).
CramerRaoBoundResult CramerRaoBound(const Parameters& p, const std::vector<double>& t,
                                    const std::vector<Eigen::Vector2d>& torque,
                                    const State4d& initial_state, double sigma_rad,
                                    const CramerRaoOptions& options = {});

/// F⁻¹ from a square root of Σ S_kᵀ S_k and σ: any A (rows ≥ m, m columns, physical
/// units) with AᵀA = Σ S_kᵀ S_k — the stacked sensitivities S (2N × m) themselves or
/// their triangular factor R (m × m, solvers/row_block_qr.h). The columns are
/// equilibrated and F is inverted through the SVD of A (F is never formed).
/// `reciprocal_condition` receives λ_min/λ_max of the equilibrated AᵀA. Returns false
/// (and leaves covariance NaN) if that is ≤ 1e-15 (numerically singular).
bool InverseFisherInformation(const Eigen::Ref<const Eigen::MatrixXd>& square_root_information,
                              double sigma_rad, Eigen::MatrixXd* covariance,
                              double* reciprocal_condition);

}  // namespace hosmid

#endif  // HOSMID_SOLVERS_CRAMER_RAO_BOUND_H_
