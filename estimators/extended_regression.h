#ifndef HOSMID_ESTIMATORS_EXTENDED_REGRESSION_H_
#define HOSMID_ESTIMATORS_EXTENDED_REGRESSION_H_

// The exact-model joint regression (estimators/joint_regression.h) with the model
// extensions as extra columns where they enter linearly (docs/model.md, "Model
// extensions"), the start of an extended output-error fit:
//
//   pitch:  h ψ̇ c + Jy (θ̈ + ψ̇² s c) + k1 θ + k2 θ̇ [+ e1] [+ c1 tanh(θ̇/v_s)] [+ T_a τ̇1] = τ1
//   yaw:   −h θ̇ c + Jy (−s² ψ̈ − 2 s c θ̇ ψ̇) + Jz ψ̈ + k3 ψ + k4 ψ̇ [+ e2] [+ c2 tanh(ψ̇/v_s)] [+ T_a τ̇2] = τ2
//
// with θ, ψ the measured angles. The constant e_i stands for offsets and biases at
// once: an offset θ_off makes k1 θ = k1 θ_measured − k1 θ_off, a bias b1 adds to τ1, so
// e1 = −k1 θ_off − b1 (they differ only through the large-angle terms, invisible here).
// With offsets the start is θ_off = −e1/k1, with bias alone b1 = −e1. The lag enters to
// first order, τa ≈ τ − T_a τ̇ (τ̇ by central differences of the held torques). Known
// values (fixed parameters, k1 = k3 = 0 without springs) move their terms to the torque
// side. With the gain group (applied τ_i = g_i × command) each row is divided by its
// gain: the pitch row estimates h/g1, Jy/g1, k1/g1, …, the yaw row h/g2, Jz/g2, …; a
// known h (or gain) fixes the scale, g_i = h / (h/g_i). With the saturation group the
// rows whose commands come near their largest are left out (their applied torque is the
// limit, not the command), and each limit is then fitted to the torques the other rows'
// model needs (see the .cc). The delay does not enter linearly: its start is scanned
// (estimators/output_error.cc).

#include <map>
#include <string>

#include "core/model_structure.h"
#include "core/parameters.h"
#include "core/status.h"
#include "estimators/equation_error_data.h"

namespace hosmid {

struct ExtendedRegressionResult {
  Status status;
  Parameters parameters;  // with the extensions of the structure set
  double condition_number = 0.0;
  // Σ_k e_k² per channel [pitch, yaw] over every row of the window, e the equation error
  // in N·m with the structure's clipped commands and gains applied (comparable across
  // structures); the rows and the unknowns (the limits fitted included).
  double residual_sum_squares[2] = {0.0, 0.0};
  // Σ_k τ_k² of the logged commands per channel over the same rows: what the residual
  // sums leave unexplained is judged against it. With a prefilter both sums are of the
  // filtered series (the equation errors of the filtered equation).
  double torque_sum_squares[2] = {0.0, 0.0};
  Eigen::Index rows = 0;
  int unknowns = 0;
};

/// The regression on `window` for `structure` (v_s = friction_velocity, rad/s), with the
/// `known` parameter values (names of the table: h, Jy, Jz, k1..k4, tau1_gain,
/// tau2_gain). Column-scaled least squares, each channel re-weighted by its first-pass
/// residual RMS. With prefilter_cutoff_hz > 0 (below the Nyquist frequency, else
/// kInvalidData) every regressor column and the torque side are zero-phase low-passed
/// first (ZeroPhaseLowPass: exact, and it removes the derivative noise above the cutoff,
/// which otherwise biases the coefficients of noisy regressors — θ̈, ψ̈ — toward zero);
/// the saturation's guard then widens to the filter's spread.
ExtendedRegressionResult SolveExtendedRegression(const EquationErrorData& window,
                                                 const ModelStructure& structure,
                                                 double friction_velocity,
                                                 double max_condition_number = 1e12,
                                                 const std::map<std::string, double>& known = {},
                                                 double prefilter_cutoff_hz = 0.0);

/// Two regressions' inertias agree when Jy and Jz each differ by at most this share of
/// the larger. The prefilter leaves the equation exact, so without derivative noise every
/// cutoff gives the same estimate; noise biases Jy and Jz (the coefficients of the noisy
/// accelerations) toward zero, the less the lower the cutoff: an unfiltered estimate that
/// agrees with a prefiltered one is not noise-biased.
inline constexpr double kPrefilterAgreement = 0.35;
bool InertiasAgree(const Parameters& a, const Parameters& b);

}  // namespace hosmid

#endif  // HOSMID_ESTIMATORS_EXTENDED_REGRESSION_H_
