#ifndef HOSMID_ESTIMATORS_OUTPUT_ERROR_DETAILS_H_
#define HOSMID_ESTIMATORS_OUTPUT_ERROR_DETAILS_H_

// What the output-error estimator (estimators/output_error.h) reports besides the common
// Summary fields: the typed details of its Summary (Summary::Details<OutputErrorDetails>()).
// The result document (estimators/result_json.h) writes the scalar figures under
// "diagnostics" (VisitFigures names their keys), the structures tried under
// "model.candidates", the glitches left out under "diagnostics.outliers" and
// ".outlier_samples", and a fit over several records under "records".

#include <cmath>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "core/dynamics.h"
#include "estimators/estimator.h"
#include "estimators/residual_diagnostics.h"
#include "estimators/sandwich_uncertainty.h"

namespace hosmid {

/// One model structure the automatic model selection tried.
struct ModelCandidate {
  std::string structure;  // "nominal", "offsets+friction", …
  double bic = std::nan("");               // n ln(RSS/n) + p ln n
  double residual_rms_rad = std::nan("");
  double residual_to_noise_ratio = std::nan("");
  std::string status;         // ToString of the fit's status
  double wall_time_s = -1.0;  // of this candidate's fit
};

/// The z (in standard deviations of the difference) beyond which a record's own estimate
/// disagrees with the joint one (at 4 a chance disagreement of one of ~10 parameters
/// happens about once in 1600 records).
inline constexpr double kDisagreementStd = 4.0;

/// One record's part of a fit over several records (docs/output_error.md, "Several
/// records").
struct RecordReport {
  std::string input;                        // its name (its log, or "record i")
  Summary own;                              // the record identified on its own
  State4d initial_state = State4d::Zero();  // its x(t_0) under the joint model
  std::optional<double> theta_offset, psi_offset;  // its log's offsets (with the offsets group)
  double residual_rms_rad = std::nan("");   // under the joint model
  double noise_sigma_rad = std::nan("");    // σ_r, the weight 1/σ_r of its residuals
  ResidualDiagnostics residual_tests;       // under the joint model
  double worst_disagreement_std = std::nan("");  // max_i z_i of its own estimate against the joint
  std::string worst_parameter;                   // its i
  bool agrees = true;                            // max_i z_i ≤ kDisagreementStd
};

struct OutputErrorDetails {
  // The Levenberg–Marquardt fit (solvers/output_error_fit.h); its figures are reported
  // once a fit ran (fit_ran), the BIC when it left a usable estimate.
  bool fit_ran = false;
  double cost_initial = std::nan(""), cost_final = std::nan("");  // ½ Σ r², rad² (weighted)
  int jacobian_evaluations = 0;  // Jet passes over the record(s)
  int horizon_stages = 0;        // continuation stages run
  int substeps = 0;              // RK4 steps per interval
  double solver_time_s = 0.0, covariance_time_s = 0.0;
  bool ceres_converged = false;
  std::size_t residual_count = 0;  // residuals n (2 × samples fitted)
  int free_unknowns = 0;           // p: free parameters and initial states
  // Multiple shooting (docs/output_error.md, "Segments"): shooting intervals fitted (1 =
  // single shooting) and their mean length, s (NaN without segments).
  int segments = 0;
  double segment_s = std::nan("");
  // The noise model of the fit (docs/output_error.md, "The noise model"): "output" or
  // "process"; with process the disturbance intensities q1, q2 ((N·m/rad)²), the
  // innovations' predicted RMS over the angle noise (√(mean diag S)) and the disturbance
  // torques' RMS they mean, √q_i σ̂ / that scale, N·m.
  std::string noise_model = "output";
  std::optional<Eigen::Vector2d> disturbance;
  double innovation_scale = 1.0;
  std::optional<Eigen::Vector2d> disturbance_torque_rms;
  // Whether the standard errors' assumption (white residuals) held, and what was done
  // where it did not (estimators/sandwich_uncertainty.h).
  UncertaintyReview uncertainty;
  std::optional<double> bic;       // n ln(RSS/n) + p ln n
  std::optional<double> inertia_difference_standard_error;
  std::optional<State4d> initial_state_standard_errors;
  std::optional<double> crlb_reciprocal_condition;
  // The record and the start.
  std::optional<double> motion_rms_rad;         // RMS of the angles about their first sample, rad
  std::optional<double> angle_noise_sigma_rad;  // the angles' own noise level, rad
  std::optional<double> residual_to_noise_ratio;  // σ̂ / that noise level
  std::optional<double> start_residual_rms_rad, start_residual_ratio, start_estimator_wall_time_s;
  // The rescues: the global search (solvers/global_search.h) and the inertia restarts.
  bool used_global_search = false;
  std::optional<double> global_search_evaluations, global_search_samples, global_search_best_start,
      global_search_residual_rms_rad;
  std::optional<int> inertia_restarts;
  // The automatic model selection (model "auto"): every structure tried, in order.
  std::vector<ModelCandidate> model_candidates;
  // Samples left out as glitches (indices into the record).
  std::vector<std::size_t> outlier_samples;
  // Free parameters that may be zero and are within kZeroStandardErrors (2) standard
  // errors of it, in table order (e.g. k1, k3 of a spring-free gyroscope).
  std::vector<std::string> zero_parameters;
  // Free parameters whose sensitivity vanishes at the estimate (a saturation limit above
  // every command: OutputErrorFitResult::unidentified): no standard error, held in the
  // others' uncertainty.
  std::vector<std::string> unidentified_parameters;
  // A fit over several records: each record's part, and the scale factor ŝ of the
  // weighted residuals.
  std::vector<RecordReport> records;
  std::optional<double> noise_scale_factor;

  /// The scalar figures under their result-document keys ("cost_initial", "bic", …).
  void VisitFigures(const FigureVisitor& figure) const;
};

}  // namespace hosmid

#endif  // HOSMID_ESTIMATORS_OUTPUT_ERROR_DETAILS_H_
