#ifndef HOSMID_EXPERIMENTS_SUPPORT_PIPELINES_H_
#define HOSMID_EXPERIMENTS_SUPPORT_PIPELINES_H_

// The identification pipelines the experiments compare, from recording to parameters:
// differentiator (docs/conventions.md §3) + estimator (docs/conventions.md §2, §4). The paper's pipeline is the method
// as the paper describes it: explicit-Euler HOSM (order 5, causal), h from the law of the
// gyroscope (Eq. 28), Jy, Jz by Newton–Raphson on Eq. 31, A by the pseudo-inverse of
// Eq. 11. Our variants change one thing at a time so that each gain can be attributed.

#include <cmath>
#include <cstdint>
#include <map>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/differentiated_dataset.h"
#include "core/differentiator.h"
#include "core/excitation.h"
#include "core/parameters.h"
#include "core/recording.h"
#include "estimators/equation_error_data.h"
#include "estimators/estimator.h"
#include "estimators/estimator_options.h"
#include "estimators/output_error.h"
#include "solvers/simulator.h"

namespace hosmid::experiments {

/// The paper's published relative errors (docs/conventions.md §2), [h, Jy, Jz, k1..k4], as fractions.
ParameterVector PaperTable1RelativeErrors();  // noiseless
ParameterVector PaperTable2RelativeErrors();  // 1e-6 rad 1σ Gaussian noise

/// |p̂ − p| / |p| per parameter; NaN where p̂ is not finite.
ParameterVector RelativeErrors(const Parameters& estimate, const Parameters& truth);

/// Start of the equation-error window on the docs/conventions.md §4 multisine (skip the fade-in), s.
inline constexpr double kSkipSeconds = 2.5;

/// A noiseless truth simulation of `p` under `u` (CVODE, docs/conventions.md §4 defaults), plus the
/// true states for derivative scoring.
SimulationResult SimulateTruth(const Parameters& p, const TorqueProfile& u);

/// The derivatives a differentiator of the sampled angles can see. With zero-order-held
/// torques θ̈ jumps by J_k = θ̈(t_k+) − θ̈(t_k−) = Δτ_k / J at every sample, and the samples
/// lie on a smooth curve with θ̇_s(t_k) = θ̇(t_k) + (τ/12) J_k and
/// θ̈_s(t_k) = ½(θ̈(t_k−) + θ̈(t_k+)) + (τ/12) × (jump of the jerk) (the double-integrator
/// analysis of docs/differentiators.md, as in tests/core/differentiator_accuracy_test.cc).
/// Scoring against the one-sided θ̈(t_k+) instead would show a spurious ½ J_k error
/// (≈ 1e-2 rad/s² on the docs/conventions.md §4 multisine), far above any differentiator's.
struct SmoothDerivatives {
  std::vector<double> theta_d, psi_d;    // rad/s
  std::vector<double> theta_dd, psi_dd;  // rad/s²
};
SmoothDerivatives SmoothDerivativeTruth(const SimulationResult& truth, const Parameters& p);

/// `clean` with N(0, σ²) added to θ then ψ from std::mt19937_64(seed), as the simulator
/// does (solvers/simulator.h), without re-integrating.
Recording AddNoise(const Recording& clean, double sigma_rad, std::uint64_t seed);

/// One pipeline: how to differentiate, which estimator, and how it is configured.
struct Pipeline {
  std::string key;     // short id used in CSV/JSON, e.g. "paper"
  std::string label;   // for tables and legends
  DifferentiatorOptions differentiator;
  std::string estimator;  // registry name
  // The estimator's options, but for two parts that RunPipelines sets: the torque
  // alignment (below) and, for output-error, the experiment's output-error options.
  EstimatorOptions options;
  // output-error only: the pipeline (key) whose estimate starts the fit.
  std::string start_from;
  // Equation-error only: the torque paired with sample k's derivative estimates
  // (estimators/equation_error_data.h), the one source of every strategy's
  // torque_alignment in `options` (SetTorqueAlignment). A differentiator of the sampled
  // angles that is accurate to O(τ²) (Taylor HOSM) estimates the smooth equivalent
  // θ̈_s(t_k) = ½(θ̈(t_k−) + θ̈(t_k+)) (SmoothDerivativeTruth), which balances the MEAN of
  // the torques held before and after t_k (kMidpoint, the estimators' automatic choice
  // for differentiated data); pairing it with τ_k alone (kHeld) is a half-sample timing
  // error, ≈1e-2 in Jy, Jz and ≈2 % in k1..k4 on noiseless data. The explicit-Euler
  // estimates lag by i·τ/2 per order (docs/conventions.md §3) and suit τ_k: the paper's pipeline pairs
  // x̂(t_k) with u(t_k) as Eq. 11 is written (kHeld).
  TorqueAlignment torque_alignment = TorqueAlignment::kAutomatic;
};

/// Sets the torque alignment of every equation-error strategy in `options` (each
/// strategy's one field also drives its nested joint regression).
void SetTorqueAlignment(TorqueAlignment alignment, EstimatorOptions* options);

/// The paper's differentiator: Levant order 5, explicit Euler, causal, automatic L.
DifferentiatorOptions PaperDifferentiator();
/// Ours: Levant order 5, Taylor terms, `mode`, automatic L (equation-error pipelines on
/// it pair the midpoint torques, Pipeline::torque_alignment).
DifferentiatorOptions TaylorDifferentiator(
    DifferentiationMode mode = DifferentiationMode::kCausal);

/// paper: Euler HOSM + Eq. 28 + Eq. 31 + Eq. 11 (large parameters from the paper's stages).
Pipeline PaperPipeline();
/// paper-taylor: the paper's estimator on Taylor HOSM derivatives.
Pipeline PaperTaylorPipeline();
/// eq9: the registry's eq9 (its defaults) on Taylor HOSM derivatives.
Pipeline Eq9Pipeline();
/// eq11: the registry's eq11 (its defaults: h, Jy, Jz from the joint regression).
Pipeline Eq11Pipeline();
/// separated: Eqs. 33–34 with exact regressors (registry defaults), Taylor HOSM.
Pipeline SeparatedPipeline();
/// joint: exact-model joint regression, Taylor HOSM.
Pipeline JointPipeline();
/// output-error: the nonlinear output-error fit started from `start_from`.
Pipeline OutputErrorPipeline(const std::string& start_from = "separated");

/// Whether the estimator `estimator` (a registry name) refines a start estimate, as the
/// output-error fit does: its pipeline starts from another's estimate (start_from), comes
/// after it, and gets the experiment's output-error options. The one test of it in
/// experiments/: the estimator's traits (estimators/registry.h EstimatorTraitsOf), never its name.
bool RefinesStart(const std::string& estimator);

/// Output-error options used by the experiments (uncertainty optional: it costs time;
/// 3 RK4 substeps per sample interval, see pipelines.cc).
OutputErrorEstimator::Options ExperimentOutputErrorOptions(bool compute_uncertainty);

/// The outcome of one pipeline on one record.
struct PipelineRun {
  std::string key;
  Summary summary;
  bool usable = false;  // summary.IsUsable()
  ParameterVector relative_error = ParameterVector::Constant(std::nan(""));
  double wall_time_s = 0.0;  // differentiation (first use) + estimation
};

/// What the experiments read of pipeline runs — key, the summary's estimator, status,
/// message and parameters, usable, relative errors, wall time — as a trial result
/// (experiments/support/trials.h), and back; the other Summary fields are not kept.
nlohmann::json PipelineRunsToJson(const std::vector<PipelineRun>& runs);
std::vector<PipelineRun> PipelineRunsFromJson(const nlohmann::json& json);

/// Runs `pipelines` in order on `recording` (differentiating once per distinct
/// differentiator, with skip_s = kSkipSeconds unless the pipeline sets it), scoring against
/// `truth`. Every estimator is made by the registry from the pipeline's options with its
/// torque_alignment; an output-error pipeline's options.output_error are `output_error`
/// without a start estimator of its own: it starts from the earlier run named by
/// start_from (which must come before it). Numerical failures are recorded, never thrown.
std::vector<PipelineRun> RunPipelines(const std::vector<Pipeline>& pipelines,
                                      const Recording& recording, const Parameters& truth,
                                      const OutputErrorEstimator::Options& output_error);

/// The dataset the pipeline's differentiator produces on `recording`.
DifferentiatedDataset Differentiate(const Pipeline& pipeline, const Recording& recording);

/// Median of the finite values (NaN if none).
double Median(std::vector<double> values);
/// √(mean of squares) of the finite values (NaN if none).
double RootMeanSquare(const std::vector<double>& values);

}  // namespace hosmid::experiments

#endif  // HOSMID_EXPERIMENTS_SUPPORT_PIPELINES_H_
