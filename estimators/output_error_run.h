#ifndef HOSMID_ESTIMATORS_OUTPUT_ERROR_RUN_H_
#define HOSMID_ESTIMATORS_OUTPUT_ERROR_RUN_H_

// One OutputErrorEstimator::Estimate call: the steps of its fit of one structure and what
// they share (docs/output_error.md). Internal to the estimator: its start is chosen in
// estimators/output_error_run_starts.cc, the rest in estimators/output_error.cc.

#include <limits>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/dynamics.h"
#include "core/zoh_integrator.h"
#include "estimators/output_error.h"
#include "solvers/fit_segments.h"
#include "solvers/output_error_fit.h"

namespace hosmid::internal {

class OutputErrorRun {
 public:
  using Options = OutputErrorEstimator::Options;

  OutputErrorRun(const Options& options, const DifferentiatedDataset& dataset)
      : o_(options), dataset_(dataset), data_(ToOutputErrorData(dataset)), fit_options_(options.fit) {}

  // Enough valid samples, torques and motion; else false with the status set.
  bool CheckData();
  // The start: `start`, else the start estimator's estimate; x(t_0); why it is unusable.
  void ChooseStart(const hosmid::Estimate* start, const Estimator* start_estimator);
  // The start among several estimates (the extended regression with and without its prefilters):
  // the one whose simulation fits best (before the actuator scans); then as ChooseStart.
  void ChooseStartAmong(std::span<const hosmid::Estimate> starts);
  bool StartIsUnusable() const { return !start_problem_.empty(); }
  // The global search replaces the start; false if it found no finite residual.
  bool GlobalStart();
  Summary GlobalSearchFailed();
  // A candidate structure's fit whose start is unusable: a failure (no global search).
  Summary CandidateStartFailed();
  // Levenberg–Marquardt from the start on the whole record, with a short iteration budget (from
  // a good start it converges in well under 10); whole_budget: fit.max_iterations (a continuation).
  OutputErrorFitResult DirectFit(bool whole = false) const {
    return DirectFit(start_parameters_, x0_, start_segments_, whole);
  }
  OutputErrorFitResult DirectFit(const Parameters& p, const State4d& x0, std::span<const SegmentStart> segments,
                                 bool whole_budget) const;
  // A free limit that ended clipping nothing has no sensitivity (the fit could not move it):
  // refitted once from kLimitStartCeiling of its largest command, kept where the cost is lower.
  void RefitIdleLimits(OutputErrorFitResult* fit, bool whole_budget) const;
  // Refits a prefix from the start with the inertias scaled; the better whole-record fit.
  void InertiaRestarts(OutputErrorFitResult* fit);
  // A fit that ran out of iterations with its residual at the noise: continued from its
  // estimate with the whole iteration budget (kept unless its cost is higher).
  void ContinueAtTheNoise(OutputErrorFitResult* fit) const;
  // The angles' own noise level, against which the fit's residual is judged.
  void MeasureAngleNoise();
  // A fit that failed or stopped above the noise before any global search: it runs, the better kept.
  void GlobalFallback(OutputErrorFitResult* fit);
  // The Summary of `fit`: status and message.
  Summary Classify(const OutputErrorFitResult& fit);

  bool used_global_search() const { return used_global_search_; }
  Summary TakeSummary() {
    summary_.details.Set(std::move(details_));
    return std::move(summary_);
  }

 private:
  void CheckStart(const hosmid::Estimate& start);
  void CheckSimulatedStart(double rms);  // CheckStart's rest, the start simulated to `rms`
  // The start's parameters in the fit's structure (fixed values applied), x(t_0) and its
  // segments' states where it has them (WarmSegmentStates), and the residual RMS of their
  // simulation (infinite for invalid parameters).
  double SimulateStart(const hosmid::Estimate& start, Parameters* p, State4d* x0,
                       std::vector<SegmentStart>* segments) const;
  // The start's delay over ±1 sample and its saturation limits over fractions of the largest commands
  // (channel by channel), by the residual RMS from x0_; the best kept in start_parameters_, its RMS returned.
  double ScanActuatorStart(bool delay, bool limits, double rms);
  // The residual RMS of p from x0 as the fit will simulate it, rad: the whole record from x0, or
  // segments each from its state in `warm`, else from the angles; a process fit's predictor's
  // at the start's intensities.
  double MeanStep() const { return (data_.t.back() - data_.t.front()) / static_cast<double>(data_.size() - 1); }
  double StartResidualRms(const Parameters& p, const State4d& x0, std::span<const SegmentStart> warm = {}) const {
    std::optional<Eigen::Vector2d> disturbance;
    if (o_.fit.noise_model == NoiseModel::kProcess) {
      disturbance = o_.fit.disturbance.value_or(DefaultDisturbanceStart(ToModel(p), MeanStep()));
    }
    // The automatic substeps, not the accurate count (three passes per candidate): a start is
    // judged at residuals far above their difference (docs/output_error.md, "Starts and the global fallback").
    if (!p.IsValid(nullptr)) return std::numeric_limits<double>::infinity();
    const int substeps = o_.fit.substeps > 0 ? o_.fit.substeps : AutomaticSubsteps(p, MeanStep());
    const std::vector<SegmentStart> cut =
        warm.empty() ? SegmentStartsFromAngles(data_, o_.fit.segment_s, p) : std::vector<SegmentStart>{};
    return SegmentedResidualRms(data_, p, x0, substeps, warm.empty() ? std::span<const SegmentStart>(cut) : warm,
                                disturbance);
  }
  // σ̂ over the level the fit's residuals have at the angles' noise: the noise itself for
  // output error, the innovations' predicted RMS for a process model.
  double NoiseRatio(const OutputErrorFitResult& r) const {
    return r.noise_sigma_rad / (noise_floor_rad_ * r.innovation_scale);
  }
  bool Misfits(const OutputErrorFitResult& r) const {
    return r.status.usable() && NoiseRatio(r) > o_.max_residual_to_noise_ratio;
  }
  void ReportFit(const OutputErrorFitResult& fit);

  const Options& o_;
  const DifferentiatedDataset& dataset_;
  const OutputErrorData data_;
  OutputErrorFitOptions fit_options_;  // o_.fit, continuing from the global search's prefix
  Summary summary_;
  OutputErrorDetails details_;
  double motion_rms_rad_ = 0.0;
  double noise_floor_rad_ = 0.0;
  Summary chained_;  // the start estimator's result, if it ran
  State4d x0_ = State4d::Zero();
  std::vector<SegmentStart> start_segments_;  // a warm start's segment states (empty: from the angles)
  Parameters start_parameters_;
  std::string start_problem_;  // why the start is unusable ("" if it is not)
  bool used_global_search_ = false;
};

}  // namespace hosmid::internal

#endif  // HOSMID_ESTIMATORS_OUTPUT_ERROR_RUN_H_
