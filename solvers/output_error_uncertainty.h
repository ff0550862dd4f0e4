#ifndef HOSMID_SOLVERS_OUTPUT_ERROR_UNCERTAINTY_H_
#define HOSMID_SOLVERS_OUTPUT_ERROR_UNCERTAINTY_H_

// The uncertainty of an output-error estimate (solvers/output_error_fit.h): the
// Cramér–Rao bound F⁻¹, F = R_freeᵀ R_free / σ̂², and the standard errors from
// ceres::Covariance (inside the .cc only) on the equivalent square-root-information
// problem — both over the free parameters, the fixed ones known. Internal to the fit.

#include <vector>

#include <Eigen/Core>

#include "solvers/fit_coordinates.h"
#include "solvers/output_error_fit.h"

namespace hosmid {

/// Fills result's standard errors (seven-vector, by name, initial state), CRLB and
/// reciprocal condition from R (m × m, physical units, RᵀR = Σ S_kᵀ S_k at z) and
/// result->noise_sigma_rad; `free` = the free columns. Why either is missing goes to
/// result->covariance_message (an empty R: the model diverges at the estimate).
void ComputeUncertainty(const Coordinates& coordinates, const Eigen::VectorXd& z,
                        const Eigen::MatrixXd& r_physical, const std::vector<int>& free,
                        OutputErrorFitResult* result);

/// Of the free columns `free` of R (as above), those an uncertainty has to hold where the
/// fit ended for the rest to have one: the parameters without information at the estimate
/// (a zero column: a saturation limit above every command), else the yaw offset where it
/// is exactly collinear with others — ψ enters the model only through k3 ψ, so with a yaw
/// bias free (or k3 held at 0, with the initial yaw) its effect is absorbed exactly. Empty
/// if there is none.
std::vector<int> ColumnsToHold(const Eigen::MatrixXd& r_physical, const Coordinates& coordinates,
                               const std::vector<int>& free);

}  // namespace hosmid

#endif  // HOSMID_SOLVERS_OUTPUT_ERROR_UNCERTAINTY_H_
