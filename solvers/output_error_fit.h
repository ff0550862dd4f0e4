#ifndef HOSMID_SOLVERS_OUTPUT_ERROR_FIT_H_
#define HOSMID_SOLVERS_OUTPUT_ERROR_FIT_H_

// Output-error least squares (docs/conventions.md §4) with Ceres (inside solvers/ only):
//
//   min over q = (h, Jy, Jz, k1..k4, [D], x(t_0)) of
//       ½ Σ_k ‖y_k(q) − ỹ_k‖²,   y_k = [θ(t_k), ψ(t_k)] of the nonlinear model (docs/conventions.md §1)
//
// with the torque sample k zero-order held over [t_k, t_{k+1}), y_k from the RK4
// integrator of core/zoh_integrator.h and its Jacobian from the Jet sensitivities of
// solvers/output_sensitivities.h (one residual block per record). Several records of one
// gyroscope are one problem (FitRecord): shared parameters, each record its own x(t_0),
// each log its offsets — the single-record fit is that fit with one record. The problem
// itself is solvers/internal/fit_problem.h.
// Positivity: h, Jy, Jz (and D) are fitted as logarithms, k1..k4 as scaled values
// bounded below by 0. After the fit the noise σ̂² = 2 cost / (2N − dim q) is taken
// from the final residual, the residuals are whitened by σ̂, and ceres::Covariance
// gives the standard errors (the Gauss–Newton covariance (JᵀJ)⁻¹ of the whitened
// problem, mapped back to physical units). The Cramér–Rao bound at the estimate
// (solvers/cramer_rao_bound.h) is reported beside it.
//
// Memory: the Jet pass streams the sensitivity rows into Ceres' Jacobian and into a
// RowBlockQr (solvers/row_block_qr.h); ceres::Covariance then runs on the equivalent
// square-root-information problem r(z) = R_z (z − ẑ)/σ̂ (m residuals, the same JᵀJ), so
// beyond Ceres' own Jacobian of the fit nothing of size 2N × m is held.

#include <cstddef>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "core/dynamics.h"
#include "core/model_structure.h"
#include "core/parameters.h"
#include "core/predictor.h"
#include "core/recording.h"
#include "core/status.h"

namespace hosmid {

/// Largest nutation phase per sample ω_n τ (rad, ω_n = h/√(Jy Jz)) of a fitted model
/// that the record resolves: beyond it the nutation is sampled fewer than 2π times per
/// period and the fit can follow the noise with an aliased nutation (seen at 1e-4 rad:
/// Jy → 3e-7 kg·m², θ̇0 = 179 rad/s, ω_n τ ≈ 9). The paper's gyroscope at 3 kHz: 0.185.
/// FitOutputError reports such a result unusable.
inline constexpr double kMaxResolvedNutationPhaseRad = 1.0;

/// Fewest samples an output-error fit, or one horizon stage of it, is run on (2 × 16
/// residuals against at most 12 unknowns: seven parameters, D, x(t_0)).
inline constexpr std::size_t kMinOutputErrorSamples = 16;

/// Most RK4 substeps per zero-order-hold interval an option may ask for (the cap of
/// AutomaticSubsteps, core/zoh_integrator.cc).
inline constexpr int kMaxOutputErrorSubsteps = 64;

/// Relative cost decrease and step tolerance (dimensionless) of the fits that only have to
/// land in the basin of a later one (intermediate horizons, the estimator's inertia
/// restarts): a short prefix leaves flat directions Levenberg–Marquardt would crawl along.
inline constexpr double kBasinTolerance = 1e-6;

/// What is fitted: the measured angles and the held torques on the sample grid.
struct OutputErrorData {
  std::vector<double> t;                 // s, strictly increasing
  std::vector<Eigen::Vector2d> torque;   // [τ1, τ2] held over [t_k, t_{k+1}), N·m
  std::vector<double> theta_measured;    // rad
  std::vector<double> psi_measured;      // rad
  // Samples left out of the fit (glitches, core/outlier_screening.h): nonzero = excluded.
  // Empty = none. Their residuals count as 0 and are not counted in N.
  std::vector<unsigned char> excluded;

  std::size_t size() const { return t.size(); }
  /// Samples that enter the fit.
  std::size_t included() const;
  /// Equal lengths, ≥ 2 samples, finite values, increasing time, `excluded` empty or of
  /// the same length; throws std::invalid_argument naming the problem.
  void Validate() const;
};

/// The Jacobian passes' RK4 substeps of the fit's automatic choice (jacobian_substeps = 0)
/// for parameters p on steps of sample_time_s: the fewest keeping the nutation phase per
/// step ≤ 0.25 rad and the decay of the rates per step ≤ 2.5, within RK4's stability (DampingSubsteps,
/// core/zoh_integrator.h: an unstable Jet pass gives sensitivities orders of magnitude
/// off), at most `substeps` (the residuals').
int AutomaticJacobianSubsteps(int substeps, const Parameters& p, double sample_time_s);

/// A record's samples as the fit takes them (torque k = [τ1, τ2] of row k), none excluded.
OutputErrorData OutputErrorDataOf(const Recording& record);

/// A physical lower and upper bound of a fitted parameter (SI units; ±∞ allowed).
using ParameterBound = std::pair<double, double>;

/// What the residuals are (docs/output_error.md, "The noise model"): kOutput the
/// simulation's errors y_k(q) − ỹ_k (white measurement noise); kProcess the one-step
/// prediction errors of the innovations-form predictor (core/predictor.h) with its gain K
/// fitted too (unmeasured disturbances: the residuals the innovations).
enum class NoiseModel { kOutput, kProcess };

struct OutputErrorFitOptions {
  // RK4 steps per zero-order-hold interval; 0 = AccurateSubsteps (core/
  // zoh_integrator.h) for the start, per record: the fewest (from the nutation's phase per
  // step, doubled as needed) whose accumulated RK4 error stays within 1e-9 rad over the
  // record — 3 for the paper's gyroscope at 3 kHz. If the estimate needs more, every
  // record is refitted once with them.
  int substeps = 0;
  // RK4 steps per interval of the Jacobian (Jet) passes during the iterations, at most
  // `substeps`; 0 = the fewest keeping the start's nutation phase per step ≤ 0.25 rad (1
  // for the paper's gyroscope at 3 kHz). The residuals, hence the optimum, keep
  // `substeps`; the covariance and the CRLB at the solution take the last of these passes
  // (at the solution; standard errors within ~1e-5 of themselves).
  int jacobian_substeps = 0;
  // Fit D (docs/conventions.md §1) too; else D = Jy.
  bool estimate_inertia_difference = false;
  // Levenberg–Marquardt iteration limit (of each horizon stage).
  int max_iterations = 50;
  // Relative cost decrease below which Ceres stops.
  double function_tolerance = 1e-10;
  // Relative step size below which Ceres stops.
  double parameter_tolerance = 1e-10;
  // Fit the first horizon_s seconds first, then grow the horizon by horizon_growth
  // until the whole record is fitted (continuation against local minima when the
  // start is poor). 0 = fit the whole record at once.
  double initial_horizon_s = 0.0;
  // Factor by which the horizon grows per stage (> 1).
  double horizon_growth = 4.0;
  // Compute the standard errors (ceres::Covariance) and the CRLB at the estimate.
  bool compute_uncertainty = true;
  // Multiple shooting (docs/output_error.md, "Segments"): every record cut into segments
  // of about this length, s (solvers/fit_segments.h SegmentBounds), each with its own
  // x(t_begin) and no continuity condition, sharing the parameters and the log's offsets.
  // 0 = each record one shooting interval.
  double segment_s = 0.0;
  NoiseModel noise_model = NoiseModel::kOutput;
  // kProcess: the start of the disturbance intensities q1, q2 (core/predictor.h),
  // (N·m/rad)², > 0; nullopt = DefaultDisturbanceStart.
  std::optional<Eigen::Vector2d> disturbance;
  // Model extension groups fitted (docs/model.md): their parameters are unknowns, started
  // from the start's values (0 if unset; actuator_lag from a quarter sample).
  ModelStructure extensions;
  // Parameters held at their start values (kAllParameterNames entries that are fitted:
  // the seven, D when estimated, the extensions' parameters). Standard errors and the
  // CRLB cover exactly the others.
  std::vector<std::string> fixed;
  // Bounds on fitted parameters by name, physical units. h, Jy, Jz, D, actuator_lag
  // need lo > 0; k1..k4, coulomb1, coulomb2 are ≥ 0 anyway.
  std::map<std::string, ParameterBound> bounds;

  bool IsValid(std::string* why) const;
};

/// What is each record's own in a fit.
struct FitRecordResult {
  State4d initial_state = State4d::Zero();      // its x(t_begin)
  double theta_offset = 0.0, psi_offset = 0.0;  // its log's, rad (0 without the offsets group)
  double residual_rms_rad = std::nan("");       // RMS of its unweighted residuals
  int substeps = 0;                             // RK4 steps per interval on it
  // Multiple shooting: where each of its segments after the first starts, and x there.
  std::vector<SegmentStart> segment_starts;
};

struct OutputErrorFitResult {
  // kSuccess: every horizon stage ran and the last (the whole record) ended in Ceres'
  // CONVERGENCE; kNotConverged: Ceres returned a solution all the same (iteration limit);
  // both with finite, valid parameters. kFailure: no usable solution. The message is
  // Ceres' message of the last stage, or what failed.
  Status status;
  // Ceres' termination type of the last stage, e.g. "CONVERGENCE", or
  // "UNRESOLVED_NUTATION" (kMaxResolvedNutationPhaseRad); informational.
  std::string termination;
  int iterations = 0;       // LM steps, all horizon stages
  int horizon_stages = 0;   // fits run (1 without continuation)
  int substeps = 0;         // RK4 steps per interval used
  int jacobian_evaluations = 0;  // Jet passes over the record (the dominant cost)
  int residual_evaluations = 0;  // double passes over the record
  double solver_time_s = 0.0;    // inside ceres::Solve, all stages
  double jacobian_time_s = 0.0;  // of which evaluating Jacobians
  double covariance_time_s = 0.0;  // ceres::Covariance and the CRLB at the estimate
  double initial_cost = std::nan("");  // ½ Σ r² at the start, rad²
  double final_cost = std::nan("");    // ½ Σ r² at the solution, rad²
  double residual_rms_rad = std::nan("");  // √(2 cost / 2N)
  double noise_sigma_rad = std::nan("");   // √(2 cost / (2N − dim q))
  // ω_n τ of the estimate, rad per sample (usable only ≤ kMaxResolvedNutationPhaseRad).
  double nutation_phase_per_sample_rad = std::nan("");

  Parameters parameters;
  State4d initial_state = State4d::Zero();
  // kProcess: the fitted disturbance intensities q1, q2 (core/predictor.h) of the
  // predictor's gain (nuisance parameters of the noise model: their standard errors are
  // not reported, their uncertainty is in the others').
  NoiseModel noise_model = NoiseModel::kOutput;
  std::optional<Eigen::Vector2d> disturbance;
  // The innovations' RMS the model predicts over the angle noise's, √(mean diag S) of
  // core/predictor.h (1 for output error: its residuals are the noise).
  double innovation_scale = 1.0;

  // 1σ standard errors of [h, Jy, Jz, k1..k4] (ceres::Covariance, σ̂-whitened).
  std::optional<ParameterVector> standard_errors;
  std::optional<double> inertia_difference_standard_error;
  std::optional<State4d> initial_state_standard_errors;
  // Cramér–Rao bound √diag(F⁻¹) at the estimate with σ = σ̂.
  std::optional<ParameterVector> crlb_standard_deviations;
  // Both, for every free parameter by name (the seven, D, the extensions); fixed
  // parameters have no entry, nor have the seven's entries above (NaN there).
  std::map<std::string, double> standard_errors_by_name;
  std::map<std::string, double> crlb_by_name;
  // Residuals counted (2 × included samples) and fitted unknowns (free parameters +
  // x(t_0)): the information criteria of model selection use them.
  std::size_t residual_count = 0;
  int free_unknowns = 0;
  double crlb_reciprocal_condition = std::nan("");
  std::string covariance_message;  // why the standard errors are missing, if they are
  // Free parameters whose sensitivity vanishes at the estimate (a saturation limit above
  // every command): no information in the data, held in the uncertainty of the others,
  // no standard error.
  std::vector<std::string> unidentified;
  // Each record's own unknowns and residual, in the order given (one for a single record).
  std::vector<FitRecordResult> records;
  // Shooting intervals over all records (= the records without segments) and their mean
  // length, s (NaN without segments).
  int segments = 0;
  double segment_s = std::nan("");
};

/// One record of a fit (docs/output_error.md, "The fit problem"): samples [begin, end) of
/// `data` with their own initial state, the log they came from and a weight. A fit over
/// several records shares the physical parameters — the seven, D and the extension groups
/// but the offsets — among all of them; records of one log (`log`, 0-based, dense) share
/// that log's sensor offsets; each record has its own x(t_0).
struct FitRecord {
  const OutputErrorData* data = nullptr;
  std::size_t begin = 0;  // first sample
  std::size_t end = 0;    // one past the last; 0 = data->size()
  State4d start_state = State4d::Zero();  // x(t_begin) to start from, rad, rad/s
  // Multiple shooting from a warm start: the states its segments start from, by their first
  // sample (a fit's own segment_starts); a segment not listed starts from its angles.
  std::vector<SegmentStart> segment_states;
  int log = 0;
  // Start of the log's offsets (the offsets group; the log's first record gives them);
  // nullopt = the start parameters' own.
  std::optional<double> theta_offset, psi_offset;
  // The record's residuals are weighted by this (1/σ_r: records of different noise);
  // > 0. The single-record fit has 1: its residuals are in rad.
  double weight = 1.0;
  // The motion amplitude that scales its x(t_0) and its log's offsets in the fit's
  // coordinates (solvers/fit_coordinates.h), rad; 0 = its own samples'. A segment takes
  // its whole record's: a segment at rest would scale them by its round-off.
  double motion_scale_rad = 0.0;

  std::size_t End() const { return end == 0 ? data->size() : end; }
  std::size_t size() const { return End() - begin; }
};

/// Fits the records together from `start` (each record from its start_state):
///
///   min Σ_r ½ w_r² Σ_k ‖y_rk(p, offsets_log(r), x_r(t_0)) − ỹ_rk‖²
///
/// The result's parameters carry the shared ones and the first record's log offsets, its
/// initial_state the first record's, `records` every record's own; noise_sigma_rad is
/// the scale factor √(2 cost / (n − dim q)) of the weighted residuals (the noise σ̂ in rad
/// with unit weights, ≈ 1 with w_r = 1/σ_r); the standard errors and the CRLB are the
/// shared parameters' and the first record's own, every other record's own unknowns
/// eliminated as nuisance parameters. The horizon stages (options.initial_horizon_s) grow
/// every record's prefix together. Throws std::invalid_argument on invalid data, options,
/// records or start; numerical outcomes (divergence, no convergence, singular covariance)
/// are reported in the result.
OutputErrorFitResult FitOutputError(std::span<const FitRecord> records, const Parameters& start,
                                    const OutputErrorFitOptions& options = {});

/// The fit of one whole record from (start, start_state): FitOutputError of one
/// FitRecord with weight 1, its offsets started from `start`, its segments (if any) from
/// `segment_states` where listed (FitRecord::segment_states).
OutputErrorFitResult FitOutputError(const OutputErrorData& data, const Parameters& start,
                                    const State4d& start_state, const OutputErrorFitOptions& options = {},
                                    std::span<const SegmentStart> segment_states = {});

/// The start of a process noise model's q1, q2 when none is given: the intensities
/// whose one-sample response of the angles at rest equals the angle noise (q_i ‖Γ_i‖² = 1
/// on the angle rows of core/predictor.h's Γ, about (2 J_i / τ²)²).
Eigen::Vector2d DefaultDisturbanceStart(const ModelParameters<double>& model, double sample_time_s);

/// What a fit's start takes for the extension parameters it does not have
/// (WithStructure): the lag a quarter sample, the saturation limits the largest command
/// of each channel (nothing clipped).
StructureDefaults FitStartDefaults(const OutputErrorData& data);

/// RMS of y_k(p, x0) − ỹ_k over the first `samples` samples (all if 0), rad; +∞ if
/// the model diverges. substeps = 0: AccurateSubsteps. Excluded samples are left out.
/// The model is p's, extensions included (core/dynamics.h ToModel).
double OutputErrorResidualRms(const OutputErrorData& data, const Parameters& p,
                              const State4d& x0, int substeps, std::size_t samples = 0);

/// What an answer about the residuals of p from x0 on `data` is remembered by (core/memo.h):
/// the model's numbers and flags, x0, the segments' starts, the disturbance and the record
/// (its length and a hash of its time stamps, torques, angles and exclusions).
std::vector<double> OutputErrorResidualsKey(const OutputErrorData& data, const Parameters& p, const State4d& x0,
                                            std::span<const SegmentStart> segments,
                                            const std::optional<Eigen::Vector2d>& disturbance);

/// The residuals y_k(p, x0) − ỹ_k, [θ_0, ψ_0, θ_1, …] (2N; excluded samples included),
/// rad; empty if the model diverges. A multiple-shooting fit's (`segments`, increasing
/// `begin` > 0): restarted from each segment's state at its first sample. With
/// `disturbance` (a process noise model's q1, q2): the one-step prediction errors
/// ŷ_k − ỹ_k of the predictor (core/predictor.h), the innovations with their sign reversed.
/// The last few answers are remembered (OutputErrorResidualsKey and `substeps`): the pipeline
/// asks for the same estimate's residuals several times (outliers, tests, review).
std::vector<double> OutputErrorResiduals(const OutputErrorData& data, const Parameters& p,
                                         const State4d& x0, int substeps,
                                         std::span<const SegmentStart> segments = {},
                                         const std::optional<Eigen::Vector2d>& disturbance = std::nullopt);

}  // namespace hosmid

#endif  // HOSMID_SOLVERS_OUTPUT_ERROR_FIT_H_
