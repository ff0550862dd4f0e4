#ifndef HOSMID_ESTIMATORS_SANDWICH_UNCERTAINTY_H_
#define HOSMID_ESTIMATORS_SANDWICH_UNCERTAINTY_H_

// Standard errors that stay honest where the residuals are not white (docs/output_error.md,
// "Honest uncertainty"). The Gauss–Newton covariance σ̂² (JᵀJ)⁻¹ of a fit assumes white
// residuals; a coloured residual (an effect outside the model, a disturbance under output
// error) carries far less information than that many independent samples, and the
// covariance understates the errors by as much as the residual's correlation time. Where
// the fit's residuals fail the whiteness test, the sandwich
//
//   Cov = (JᵀJ)⁻¹ Ω (JᵀJ)⁻¹,   Ω = Σ_b g_b g_bᵀ,   g_b = Σ_{k ∈ batch b} J_kᵀ r_k
//
// (batch means over consecutive batches of B samples: a heteroscedasticity-and-
// autocorrelation-consistent estimate; Σ_k J_kᵀ r_k = 0 at the optimum) replaces it where it
// is larger. B is four times the lag at which the residuals' autocorrelation first falls
// below kDecorrelated on both channels (powers of two), at least 16 samples and at most
// an eighth of the record; at that cap (a residual correlated over much of the record:
// output error under a disturbance) it still understates the errors, and the review's
// note says so.

#include <cstddef>
#include <map>
#include <string>

#include "core/differentiated_dataset.h"
#include "estimators/estimator.h"

namespace hosmid {

/// |autocorrelation| below which the residuals count as decorrelated at a lag.
inline constexpr double kDecorrelated = 0.05;

struct UncertaintyReview {
  std::string method = "gauss-newton";  // or "sandwich" (batch means)
  bool residuals_white = true;          // the assumption of the Gauss–Newton covariance held
  std::size_t batch_samples = 0;        // B of the sandwich
  double largest_inflation = 1.0;       // max over the parameters of sandwich / Gauss–Newton
  std::string note;                     // why it is flagged and not corrected, if it is
};

/// The review of a single-record output-error estimate `e` of `dataset` (its free
/// parameters: the layout's columns less `fixed`, k1 and k3 when `no_springs`; D when
/// `estimate_d`; the extension groups of its parameters; x(t_0) and a process noise
/// model's intensities as nuisances), RK4 with `substeps`. Where the residuals fail the
/// whiteness test the standard errors of `e` (the seven and the extensions') are raised to
/// the sandwich's. A multiple-shooting estimate's pieces (e->segment_starts) are simulated
/// each from its state, whose columns are projected out of the piece's rows (each piece's
/// own nuisances); a column that vanishes (a limit above every command) is held.
UncertaintyReview ReviewUncertainty(const DifferentiatedDataset& dataset, const std::map<std::string, double>& fixed,
                                    bool no_springs, bool estimate_d, int substeps, Estimate* e);

}  // namespace hosmid

#endif  // HOSMID_ESTIMATORS_SANDWICH_UNCERTAINTY_H_
