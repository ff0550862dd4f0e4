#ifndef HOSMID_SOLVERS_EXCITATION_DESIGN_H_
#define HOSMID_SOLVERS_EXCITATION_DESIGN_H_

// Model-based design of the control torques (docs/excitation_design.md): torques that
// shrink the Cramér–Rao bound (solvers/cramer_rao_bound.h) on [h, Jy, Jz, k1..k4] under
// a peak-torque and a peak-angle limit that hold on the nonlinear response.
//
// Parameterization (solvers/excitation_dictionary.h): per channel, a sum of shifted atoms
// spaced Δ apart — levels (1 on [0, Δ): slews and parking at the corners of the angle box)
// and Hann-windowed sin/cos bursts 2Δ long at `frequencies` frequencies evenly spaced over
// [min_frequency_hz, max_frequency_hz] (the nutation band, which carries the inertias) —
// under a raised-cosine torque envelope τ_max w(t) (fade-in after t_0, fade-out before the end).
//
// Criterion (σ = 1 rad, i.e. per unit noise): minimax = max_i √(F⁻¹)_ii / |p_i| over
// the seven parameters (x(t_0) a nuisance, as in the fit); d-optimal = log det of the
// relative covariance diag(1/|p|) F⁻¹ diag(1/|p|) (= −log det of the relative Fisher
// matrix, Schur complement over x(t_0)). Robust: the worst value over the prior and
// `robust_vectors` vectors with every parameter at (1 ± prior_spread) × the prior
// (random signs, fixed seed); the angle limit then holds for all of them.
//
// Search. At small angles the bound is a smooth function of the atom coefficients with an
// exact gradient (FFT convolutions of one sensitivity pass per atom); the peak angle and
// peak torque are linear in them, and the criterion is homogeneous (F(sc) = s²F(c)), so the
// design minimizes the scale-invariant log criterion + log (smooth) peak ratio with NLopt
// L-BFGS through three smoothing stages, from full-torque bang-bang slews (corner to corner
// of the angle box every 2 θ_max h / τ_max) plus small random bursts, on the design_rate_hz
// grid. The design is then evaluated on the full-rate grid and on the nonlinear model: peak
// torque on the samples, peak angle on the RK4 response and on the CVODE truth (scaled down
// until they hold); the reported bounds are the nonlinear model's at the full rate.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/excitation.h"
#include "core/parameters.h"
#include "core/status.h"
#include "solvers/excitation_dictionary.h"

namespace hosmid {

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
  // Burst frequencies: `frequencies` values evenly spaced from min to max, Hz (the CLI's
  // defaults: 0.5 to 1.5 × the nutation frequency h / √(Jy Jz) / 2π).
  double min_frequency_hz = 44.0;
  double max_frequency_hz = 132.0;
  int frequencies = 6;
  // Atom spacing Δ, s; 0 = automatic: max(slew time / 20, 2.5 / min_frequency_hz), at most
  // an eighth of the time between the fades (slew time 2 θ_max h / τ_max).
  double spacing_s = 0.0;
  // Raised-cosine fade-in after t_0 and fade-out before the end, s each.
  double fade_s = 0.5;
  DesignCriterion criterion = DesignCriterion::kMinimax;
  // Robust design: 0 = the prior only; else the worst case over the prior and
  // robust_vectors vectors at (1 ± prior_spread) × the prior.
  double prior_spread = 0.0;
  int robust_vectors = 4;
  // Budget of criterion + gradient evaluations over the three L-BFGS stages, and the
  // relative tolerance on the objective per stage.
  int max_evaluations = 450;
  double relative_tolerance = 1e-7;
  // Seed of the robust vectors (std::mt19937_64) and of the start's burst phases.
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
  // kSuccess: L-BFGS stopped on its tolerance; kNotConverged: the budget ran out (the
  // best design so far is returned); kFailure: no regular bound was found.
  Status status;
  TorqueProfile torques;                // the design, on the full-rate grid
  ExcitationAssessment design;          // at the prior
  TorqueProfile reference;              // the default multisine scaled to the limits
  ExcitationAssessment reference_assessment;
  // Robust criterion at the design rate (small-angle model): worst relative std, or log det
  // of the relative covariance, per unit noise.
  double design_criterion = std::nan("");
  double reference_criterion = std::nan("");  // the same for the scaled default
  double angle_scale = 1.0;  // s of the design after the nonlinear check
  std::vector<double> frequencies_hz;
  int segments = 0;          // level shifts per channel
  double spacing_s = 0.0;    // Δ used
  int coefficients = 0;      // search variables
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
