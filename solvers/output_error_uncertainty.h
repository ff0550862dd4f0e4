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

}  // namespace hosmid

#endif  // HOSMID_SOLVERS_OUTPUT_ERROR_UNCERTAINTY_H_
