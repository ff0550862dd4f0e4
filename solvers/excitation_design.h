#ifndef HOSMID_SOLVERS_EXCITATION_DESIGN_H_
#define HOSMID_SOLVERS_EXCITATION_DESIGN_H_

// Model-based design of the control torques (docs/excitation_design.md): torques that
// shrink the Cramér–Rao bound (solvers/cramer_rao_bound.h) on [h, Jy, Jz, k1..k4] under
// a peak-torque and a peak-angle limit that hold on the nonlinear response.
//
// Parameterization. Per channel c ∈ {1, 2}, piecewise-constant levels ℓ_ci ∈ [−1, 1] on
// M equal segments (slews; bang-bang at the start) plus a multisine on a log-spaced
// frequency grid f_1 … f_N (f_min … f_max, Hz), faded in and out with raised cosines:
//
//   τ_c(t) = s · g_c · τ_max · w(t) v_c(t) / max_t |w v_c|,
//   v_c(t) = ℓ_c,i(t) + Σ_j a_cj sin(2π f_j t + φ_cj),
//
// a_cj = exp(α_cj), α_cj ∈ [−6, 0], φ_cj ∈ [0, 2π], g_c = exp(β_c) ∈ [e⁻³, 1]: each
// channel's peak is g_c · τ_max before the common angle scale s ≤ 1 (crest-factor
// control: the shape never wastes torque). w(t) rises from 0 to 1 over fade_s after t_0
// and falls back to 0 over the last fade_s.
//
// Criterion (σ = 1 rad, i.e. per unit noise): minimax = max_i √(F⁻¹)_ii / |p_i| over
// the seven parameters (x(t_0) a nuisance, as in the fit); d-optimal = log det of the
// relative covariance diag(1/|p|) F⁻¹ diag(1/|p|) (= −log det of the relative Fisher
// matrix, Schur complement over x(t_0)). Robust: the worst value over the prior and
// `robust_vectors` vectors with every parameter at (1 ± prior_spread) × the prior
// (random signs, fixed seed).
//
// Angle limit. The sensitivity pass at s = 1 and an outputs-only pass of the same RK4
// model (the nonlinear response) give the peak angle; s is
// then max_angle / peak angle (≤ 1), and the criterion is taken at that s through the
// small-angle scaling F(s) = s² F(1) (exact for the linear model: each criterion is
// then divided by s, resp. reduced by 14 log s). The final design is simulated with
// the CVODE truth (solvers/simulator.h) and s is reduced until the peak angle holds.
//
// Search. NLopt (derivative-free, bounded; LN_SBPLX) over [α, φ, β, ℓ] from full-torque
// bang-bang slews (corner to corner of the angle box every 2 θ_max h / τ_max) plus a
// small Schroeder-phase multisine, the criterion evaluated on a coarser grid
// (design_rate_hz) for speed; the reported bounds are at the full rate.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/excitation.h"
#include "core/parameters.h"
#include "core/status.h"

namespace hosmid {

enum class DesignCriterion { kMinimax, kDOptimal };

/// "minimax" | "d-optimal"; throws std::invalid_argument otherwise.
DesignCriterion ParseDesignCriterion(const std::string& name);
std::string DesignCriterionName(DesignCriterion criterion);

struct ExcitationDesignOptions {
  // Record length (s) and sample rate (Hz) of the designed torques.
  double duration_s = 10.0;
  double rate_hz = 3000.0;
  // Rate of the grid the criterion is evaluated on during the search, Hz (≤ rate_hz;
  // must resolve max_frequency_hz and the nutation).
  double design_rate_hz = 1000.0;
  // Peak |τ1|, |τ2| (N·m) and peak |θ|, |ψ| (rad) allowed on the nonlinear response.
  double max_torque_nm = 0.01;
  double max_angle_rad = 0.02;
  // Frequency grid: `frequencies` log-spaced values from min to max, Hz.
  double min_frequency_hz = 0.1;
  double max_frequency_hz = 130.0;
  int frequencies = 6;
  // Piecewise-constant levels per channel (slews), 0 = automatic: two per corner-to-corner
  // slew time 2 θ_max h / τ_max, clamped to [4, 48].
  int segments = 0;
  // Raised-cosine fade-in after t_0 and fade-out before the end, s each.
  double fade_s = 0.5;
  DesignCriterion criterion = DesignCriterion::kMinimax;
  // Robust design: 0 = the prior only; else the worst case over the prior and
  // robust_vectors vectors at (1 ± prior_spread) × the prior.
  double prior_spread = 0.0;
  int robust_vectors = 4;
  // NLopt budget (criterion evaluations) and relative tolerance on the criterion.
  int max_evaluations = 600;
  double relative_tolerance = 1e-4;
  // Seed of the robust vectors (std::mt19937_64).
  std::uint64_t seed = 1;

  bool IsValid(std::string* why) const;
};

/// A torque profile's predicted bound and its limits on the nonlinear (CVODE) response.
struct ExcitationAssessment {
  // Relative CRLB standard deviations of [h, Jy, Jz, k1..k4] per unit noise (σ = 1 rad):
  // multiply by σ in rad for the relative std of an efficient estimate.
  ParameterVector relative_crlb = ParameterVector::Constant(std::nan(""));
  double worst_relative_crlb = std::nan("");
  int worst_parameter = -1;  // index into kParameterNames
  double log_det_relative_covariance = std::nan("");
  double peak_torque_nm[2] = {0.0, 0.0};
  double peak_angle_rad[2] = {0.0, 0.0};  // θ, ψ
  bool regular = false;
};

struct ExcitationDesignResult {
  // kSuccess: NLopt stopped on its tolerance; kNotConverged: the budget ran out (the
  // best design so far is returned); kFailure: no finite criterion was found.
  Status status;
  TorqueProfile torques;                // the design, on the full-rate grid
  ExcitationAssessment design;          // at the prior
  TorqueProfile reference;              // the default multisine scaled to the limits
  ExcitationAssessment reference_assessment;
  double design_criterion = std::nan("");     // robust criterion at the design rate
  double reference_criterion = std::nan("");  // the same for the scaled default
  double angle_scale = 1.0;  // s of the design after the nonlinear check
  std::vector<double> frequencies_hz;
  int segments = 0;          // levels per channel used
  double slew_time_s = 0.0;  // 2 θ_max h / τ_max
  int evaluations = 0;
  double seconds = 0.0;
};

/// The bound and the nonlinear limits of `u` for `p` from rest.
ExcitationAssessment AssessExcitation(const Parameters& p, const TorqueProfile& u);

/// The default multisine (core/excitation.h) on `t`, scaled by one factor so that its
/// larger channel peak is max_torque_nm, then down until its peak angle on the
/// nonlinear response is ≤ max_angle_rad.
TorqueProfile ScaledDefaultMultisine(const Parameters& p, const std::vector<double>& t,
                                     double max_torque_nm, double max_angle_rad);

/// Called after each criterion evaluation with (evaluation, best criterion so far).
using DesignProgress = std::function<void(int evaluation, double best)>;

/// Designs the excitation for the prior `p`. Throws std::invalid_argument on invalid
/// parameters or options.
ExcitationDesignResult DesignExcitation(const Parameters& p, const ExcitationDesignOptions& options,
                                        const DesignProgress& progress = {});

}  // namespace hosmid

#endif  // HOSMID_SOLVERS_EXCITATION_DESIGN_H_
