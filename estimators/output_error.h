#ifndef HOSMID_ESTIMATORS_OUTPUT_ERROR_H_
#define HOSMID_ESTIMATORS_OUTPUT_ERROR_H_

// Output-error refinement (docs/conventions.md §4, beyond the paper): the nonlinear model of docs/conventions.md §1
// is integrated under the zero-order-held torques and fitted to the measured θ, ψ by
// Levenberg–Marquardt (solvers/output_error_fit.h): the seven parameters, x(t_0) and
// optionally D. Standard errors from ceres::Covariance on σ̂-whitened residuals; the
// Cramér–Rao bound at the estimate. Started from the given estimate, else from the
// estimate of the start estimator (the registry's "separated" by default); when that is
// missing or unusable (non-finite, invalid, or its simulated response is no better
// than predicting no motion at all), from a bounded NLopt global search on
// log-parameters (solvers/global_search.h) on a prefix of the record.

#include <array>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "core/model_structure.h"
#include "estimators/estimator.h"
#include "estimators/output_error_details.h"
#include "estimators/parameter_constraints.h"
#include "solvers/global_search.h"
#include "solvers/output_error_fit.h"

namespace hosmid {

/// The output-error fit's data of a differentiated record: times, held torques, the
/// measured (not screened) angles and the glitch samples it leaves out.
OutputErrorData ToOutputErrorData(const DifferentiatedDataset& data);

/// The estimate of a fit: parameters (the `fixed` ones exactly as given: the fit's log
/// coordinates round them), x(t_0), standard errors and CRLB of the seven and of the
/// extensions by name.
Estimate EstimateOfFit(const OutputErrorFitResult& fit, const std::map<std::string, double>& fixed);

/// The fit's figures: the Summary's iterations, the details' cost_initial, cost_final,
/// jacobian_evaluations, horizon_stages, substeps, solver_time_s, covariance_time_s,
/// ceres_converged, residual_count, free_unknowns.
void ReportFitFigures(const OutputErrorFitResult& fit, Summary* summary, OutputErrorDetails* details);

/// A parameter whose estimate is within this many standard errors of zero is reported as
/// indistinguishable from zero (k1 = k3 = 0 of a spring-free gyroscope), not as a
/// parameter the data do not identify.
inline constexpr double kZeroStandardErrors = 2.0;

/// |value| ≤ kZeroStandardErrors × standard_error (false without a finite standard error).
bool IsIndistinguishableFromZero(double value, double standard_error);

/// "auto": the segment length of a marginally stable model, s — long enough that a
/// segment's own x(t_begin) costs little of what it holds, short enough that an
/// unmeasured disturbance integrated twice stays near the noise (the Quanser logs' 2 s).
inline constexpr double kAutoSegmentS = 2.0;
/// "auto": a record shorter than this many kAutoSegmentS is fitted in one piece.
inline constexpr double kAutoSegmentMinCount = 4.0;

/// The `segments` option read: the length it names, s (0 = "off"), or nullopt for
/// "auto"; throws std::invalid_argument naming a value that is none of those.
std::optional<double> ParseSegments(const std::string& segments);

/// The segment length of a fit on a record of `duration_s` (0 = one piece): the option's,
/// or under "auto" kAutoSegmentS where the gyroscope is marginally stable (no springs)
/// and the record holds kAutoSegmentMinCount of them.
double SegmentLength(const std::string& segments, bool marginally_stable, double duration_s);

/// The `noise_model` option read: kOutput for "output", kProcess for "process", nullopt
/// for "auto"; throws std::invalid_argument naming a value that is none of those.
std::optional<NoiseModel> ParseNoiseModel(const std::string& noise_model);
/// "output" or "process".
const char* NoiseModelName(NoiseModel noise_model);

/// How a structure is fitted to a record: its segment length, s (0 = one shooting
/// interval; RecordSegmentLength) and its noise model. One plan for every structure of a
/// selection, so that their BICs compare.
struct FitPlan {
  double segment_s = 0.0;
  NoiseModel noise = NoiseModel::kOutput;
};

/// Whether `structure` has no springs: removed, or k1 and k3 fixed at 0.
bool HasNoSprings(const ModelStructure& structure, const std::map<std::string, double>& fixed);

/// Whether `fixed` makes the torque gains identifiable: only gain/h is, so h or one of
/// the gains must be held.
bool GainsIdentifiable(const std::map<std::string, double>& fixed);

/// A fit whose residual stays above this many times the angles' noise on a record that
/// cannot support the model (WhyTheRecordCannotSupportTheModel) ends with status
/// kInsufficientData.
inline constexpr double kInsufficientDataResidualRatio = 10.0;

/// A successful fit above nominal_residual_ratio × the noise whose residuals (simulated, or
/// the predictor's innovations) fail whiteness with a lag correlation of at least this: a
/// misfit about as large as the noise itself (r ≈ M/(M + σ²) for a slow misfit of power M),
/// however close the ratio to the noise's estimate. The status becomes kNotConverged.
inline constexpr double kMisfitCorrelation = 0.3;

/// Why the record's torques cannot support the model, or "" when they can: on a channel
/// the command is large (|u| ≥ half its largest) in more than a quarter of the samples
/// and reverses sign between two large samples in more than a tenth of the intervals — a
/// loop chattering at the sample rate (the Quanser logs at 20 Hz: 85–93 % and 13–25 %;
/// at 50 Hz: ≤ 1 % large), whose applied torque (saturated, delayed, lagged within the
/// sample) the record does not hold.
std::string WhyTheRecordCannotSupportTheModel(const OutputErrorData& data);

class OutputErrorEstimator final : public Estimator {
 public:
  /// The global search minimizes log RMS(residual) (log rad); a model that diverges
  /// scores this, far above any real residual (log 1 rad = 0).
  static constexpr double kDivergedLogResidual = 1e3;
  /// Inertia restarts: Jy, Jz (and D) of the start scaled by each factor in turn (×1,
  /// ×/÷2, ×/÷4). Equation-error inertias can be several times off.
  static constexpr std::array<double, 5> kInertiaRestartFactors = {1.0, 0.5, 2.0, 0.25, 4.0};
  /// Floor of the angles' noise level that max_residual_to_noise_ratio multiplies, rad
  /// (noiseless records).
  static constexpr double kMinAngleNoiseRad = 1e-9;

  struct Options {
    // The Levenberg–Marquardt fit (solvers/output_error_fit.h): RK4 substeps (0 =
    // automatic: 3 for the paper's gyroscope at 3 kHz, within 1e-9 rad of the CVODE truth
    // over 10 s; docs/output_error.md), estimate_D, the iteration limit (each horizon
    // stage), tolerances, the continuation horizon, the uncertainty.
    OutputErrorFitOptions fit;
    // The NLopt multistart of the global fallback (solvers/global_search.h), run on
    // log-parameters; its objective is log RMS(residual), so a diverging model scores
    // kDivergedLogResidual.
    GlobalSearchOptions global{.non_finite_value = kDivergedLogResidual};

    // Iteration budget of the first, direct fit from the start (at most
    // fit.max_iterations); if it does not converge within it, the inertia restarts run
    // (from a good start it takes 3–8).
    int direct_fit_max_iterations = 15;
    // Inertia restarts: refit the first inertia_restart_horizon_s seconds with Jy, Jz
    // scaled by kInertiaRestartFactors, keep the best, grow the horizon to the whole record.
    bool inertia_restarts = true;
    // Prefix of the inertia restarts, s.
    double inertia_restart_horizon_s = 0.5;
    // v_s of the Coulomb friction −c·tanh(rate / v_s), rad/s, for every fit (> 0); 0 = the
    // start's own (Parameters::kDefaultFrictionVelocity unless the start says otherwise).
    // On real logs a v_s near the rate resolution (the encoder's step over a sample) eases
    // the fit: docs/output_error.md, "Friction velocity".
    double friction_velocity = 0.0;
    // A start whose residual RMS exceeds this fraction of the RMS motion of the angles
    // (about their first sample) is unusable: the global search is run instead.
    double max_start_residual_ratio = 1.0;
    // A parameter whose standard error exceeds this fraction of its value is not
    // identified by the data: status kInsufficientExcitation.
    double max_relative_standard_error = 1.0;
    // A fit whose noise estimate σ̂ (its residual) exceeds this many times the angles'
    // own noise level (EstimateNoiseSigma of θ and ψ, core/savitzky_golay.h, at least
    // kMinAngleNoiseRad) has not reached the maximum-likelihood basin, or the model does
    // not fit the data: the global search is tried if it has not run, and if the fit
    // still misses, the status is kNotConverged (dimensionless, > 1).
    double max_residual_to_noise_ratio = 1.5;
    // Run the global search even when the start is usable.
    bool force_global_search = false;
    // Global search box (log-uniform), SI units; D is not searched (D = Jy).
    Parameters global_lower{1e-3, 1e-6, 1e-6, 1e-6, 1e-6, 1e-6, 1e-6, std::nullopt};
    Parameters global_upper{1e1, 1e-1, 1e-1, 1e0, 1e0, 1e0, 1e0, std::nullopt};
    // Prefix of the record the global search fits, s (the whole record if shorter).
    double global_search_duration_s = 1.0;
    // RK4 steps per interval inside the global search (accuracy is not needed there).
    int global_search_substeps = 1;
    // Registry name of the estimator run for a start when none is given ("" = none:
    // go straight to the global search); the registry refuses this estimator itself.
    std::string start_estimator = "separated";

    // Model structure (docs/model.md, "Model extensions"): "auto" chooses among the
    // nominal model and its extensions (offsets, bias, friction, lag, delay, saturation,
    // and gain when h or a gain is fixed) by the Bayesian information criterion, and
    // removes the springs when they are zero; "nominal"; or a list of groups, e.g.
    // "offsets,friction" or "no-springs,gain,delay" (gain needs h or a gain fixed).
    std::string model = "auto";
    // auto: the nominal fit is kept, without trying any extension, when its noise
    // estimate is within this factor of the angles' own noise (dimensionless, ≥ 1).
    double nominal_residual_ratio = 1.05;
    // auto: the BIC decrease an extension must bring to be kept ("strong evidence";
    // BIC = n ln(RSS/n) + p ln n over the n residuals and p unknowns).
    double min_bic_decrease = 10.0;
    // Parameters held at these values, SI units (names of kAllParameterNames); the
    // CRLB and standard errors cover the others.
    std::map<std::string, double> fixed;
    // Residuals beyond this many robust standard deviations (1.4826 median |r|) are
    // glitches: excluded, and the fit repeated once (dimensionless, > 3).
    double outlier_threshold = 8.0;
    // Multiple shooting (docs/output_error.md, "Segments"): "off" (one shooting
    // interval per record), a length in seconds ("2"), or "auto": segments of
    // kAutoSegmentS when the model is marginally stable (no springs) and the record holds
    // at least kAutoSegmentMinCount of them (SegmentLength).
    std::string segments = "auto";
    // The residuals (docs/output_error.md, "The noise model"): "output" (the simulation's
    // errors: white measurement noise), "process" (the one-step prediction errors of the
    // innovations-form predictor: an unmeasured torque disturbance), or "auto": output,
    // and where its fit misses the noise with residuals that are not white, the predictor
    // of the same structure from its estimate, kept when its BIC is lower by
    // min_bic_decrease (then every further structure is fitted with it).
    std::string noise_model = "auto";

    bool IsValid(std::string* why) const;
  };

  /// Without a start estimator: a missing start goes straight to the global search.
  OutputErrorEstimator() : OutputErrorEstimator(Options{}) {}
  /// `start_estimator` (may be null) provides the start when Estimate gets none; the
  /// registry passes MakeEstimator(options.start_estimator). Throws
  /// std::invalid_argument if !options.IsValid.
  explicit OutputErrorEstimator(const Options& options,
                                std::unique_ptr<Estimator> start_estimator = nullptr);

  /// Its registry name (estimators/registry.cc) and the name of its stage in a Summary.
  static constexpr std::string_view kName = "output-error";
  std::string_view name() const override { return kName; }
  /// It refines a start; several records are fitted together (shared parameters, each
  /// record its own x(t_0), each log its offsets: docs/output_error.md, "Several records").
  EstimatorTraits traits() const override { return {.refines_start = true, .several_records = true, .holds_fixed = true}; }
  const Options& options() const { return options_; }

 private:
  Summary DoEstimate(std::span<const DifferentiatedDataset> records,
                     const hosmid::Estimate* start) const override;
  // One record: the model structure (given, or "auto"'s selection) fitted.
  Summary EstimateOne(const DifferentiatedDataset& data, const hosmid::Estimate* start) const;
  // Several records (estimators/output_error_records.cc): each on its own first, then
  // the fit of all together.
  Summary EstimateSeveral(std::span<const DifferentiatedDataset> records, const hosmid::Estimate* start) const;
  // One structure: start, global search, fit, restarts, fallback, status; then glitches
  // in the residuals excluded and the fit repeated once.
  // How hard one structure is fitted: a candidate of the model selection gets the direct
  // fit only; a continuation (of the chosen candidate, from its estimate) the direct fit
  // with the whole iteration budget fit.max_iterations; the base structure also the
  // inertia restarts; a full fit also the global fallback.
  enum class Effort { kCandidate, kContinuation, kBase, kFull };
  // `plan`: the record's segment length and noise model, one for every structure fitted
  // to it so that their BICs compare.
  Summary FitStructure(const DifferentiatedDataset& data, const hosmid::Estimate* start,
                       const ModelStructure& structure, const FitPlan& plan, Effort effort = Effort::kFull) const;
  Summary FitStructureOnce(const DifferentiatedDataset& data, const hosmid::Estimate* start,
                           const ModelStructure& structure, const FitPlan& plan, Effort effort) const;
  // "auto": forward selection over the extension groups by BIC (docs/model.md).
  Summary SelectStructure(const DifferentiatedDataset& data, const hosmid::Estimate* start, FitPlan plan) const;
  // A round of SelectStructure: each of `groups` added to `current` and fitted (kCandidate),
  // side by side on the cores (core/parallel.h: each fit on one thread), from best's
  // estimate (`warm`) or from the extended regression, the other where that fails. Each
  // fit's Summary and wall time, s, in the order of `groups`.
  std::vector<std::pair<Summary, double>> FitEachAdded(const DifferentiatedDataset& data, const Summary& best,
                                                       const ModelStructure& current, bool warm,
                                                       const std::vector<ModelExtension>& groups,
                                                       const FitPlan& plan) const;
  // noise_model "auto": `output` (plan->noise kOutput) kept, or — when it misses the noise
  // and its residuals are not white — the process fit of the same structure from its
  // estimate where its BIC is lower by min_bic_decrease (plan->noise becomes kProcess).
  Summary ChooseNoiseModel(const DifferentiatedDataset& data, const ModelStructure& structure, Summary output,
                           FitPlan* plan) const;
  // The segment length of a record, s (0 = one shooting interval): the option's, or
  // under "auto" SegmentLength with the record's gyroscope marginally stable when the
  // given structure has no springs, k1 and k3 are fixed at 0, or (model "auto") the
  // nominal regression does not see a spring on each gimbal (one spring-free gimbal leaves
  // a zero mode) or the suggestion drops the springs (SpringsHoldBothGimbals);
  // none under "auto" on a record whose commands cannot support the model.
  double RecordSegmentLength(const DifferentiatedDataset& data) const;
  // A given structure (--model): FitStructure, and under "auto" a single-shooting fit of
  // a record of 8 s or more that failed or stopped beyond kInsufficientDataResidualRatio
  // × the noise, on commands that can support a model, refitted once with kAutoSegmentS
  // segments, kept where its BIC is lower by min_bic_decrease. A fit that still misses the
  // noise says in its message what its residuals point to.
  Summary FitGivenStructure(const DifferentiatedDataset& data, const hosmid::Estimate* start,
                            const ModelStructure& structure, FitPlan plan) const;
  Summary FitGivenStructureAnyPlan(const DifferentiatedDataset& data, const hosmid::Estimate* start,
                                   const ModelStructure& structure, FitPlan plan) const;

  Options options_;
  std::unique_ptr<Estimator> start_estimator_;
};

}  // namespace hosmid

#endif  // HOSMID_ESTIMATORS_OUTPUT_ERROR_H_
