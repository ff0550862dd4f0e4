// OutputErrorRun's start (estimators/output_error_run.h): the given estimate or the start
// estimator's, the best of the extended regression's starts, the actuator scans, the
// global search (docs/output_error.md, "Starts and the global fallback").

#include <array>
#include <cmath>
#include <limits>
#include <span>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "core/parallel.h"
#include "estimators/output_error_run.h"
#include "estimators/output_error_starts.h"
#include "solvers/extension_scores.h"

namespace hosmid::internal {

void OutputErrorRun::ChooseStart(const hosmid::Estimate* start, const Estimator* start_estimator) {
  x0_ = dataset_.x[0];
  if (start == nullptr && start_estimator != nullptr) {
    chained_ = start_estimator->Estimate(dataset_, nullptr);
    for (const auto& stage : chained_.stages) summary_.stages.push_back(stage);
    details_.start_estimator_wall_time_s = chained_.wall_time_s;
    if (chained_.IsUsable()) {
      start = &chained_.estimate;
    } else {
      start_problem_ = fmt::format("the start estimator {} failed ({}: {})", chained_.estimator,
                                   ToString(chained_.status), chained_.message);
    }
  }
  if (start == nullptr) {
    if (start_problem_.empty()) start_problem_ = "no start estimate";
    return;
  }
  if (start != &chained_.estimate) summary_.stages.emplace_back("start", *start);
  CheckStart(*start);
}

double OutputErrorRun::SimulateStart(const hosmid::Estimate& start, Parameters* p, State4d* x0,
                                     std::vector<SegmentStart>* segments) const {
  if (!start.parameters.IsValid(nullptr)) return std::numeric_limits<double>::infinity();
  *p = StartInStructure(start.parameters, o_.fit.extensions, data_, o_.fixed, o_.friction_velocity,
                        o_.fit.estimate_inertia_difference);
  if (start.initial_state && start.initial_state->allFinite()) {
    *x0 = InStructureOffsets(*start.initial_state, start.parameters, *p);
    if (segments != nullptr) *segments = WarmSegmentStates(start, *p, data_, o_.fit.segment_s);
    return StartResidualRms(*p, *x0, segments != nullptr ? *segments : std::vector<SegmentStart>{});
  }
  // x̂(t_0) of a causal differentiator is its initial guess, not an estimate: take the
  // better of it and "at rest at the measured angles". The true angles are the measured
  // ones less the offsets.
  *x0 = dataset_.x[0];
  (*x0)[0] -= p->theta_offset.value_or(0.0);
  (*x0)[2] -= p->psi_offset.value_or(0.0);
  const State4d at_rest(data_.theta_measured[0] - p->theta_offset.value_or(0.0), 0.0,
                        data_.psi_measured[0] - p->psi_offset.value_or(0.0), 0.0);
  double both[2];  // from x̂(t_0), at rest
  ParallelFor(2, [&](std::size_t i) { both[i] = StartResidualRms(*p, i == 0 ? *x0 : at_rest); });
  if (!(both[0] <= both[1])) {
    *x0 = at_rest;
    return both[1];
  }
  return both[0];
}

void OutputErrorRun::ChooseStartAmong(std::span<const hosmid::Estimate> starts) {
  std::size_t best = 0;
  double best_rms = std::numeric_limits<double>::infinity();
  Parameters best_parameters;
  State4d best_x0 = State4d::Zero();
  for (std::size_t i = 0; i < starts.size() && starts.size() > 1; ++i) {
    Parameters p;
    State4d x0;
    const double rms = SimulateStart(starts[i], &p, &x0, nullptr);
    if (rms < best_rms) {
      best_rms = rms;
      best = i;
      best_parameters = std::move(p);
      best_x0 = x0;
    }
  }
  // One candidate, or none that simulates: ChooseStart (and its reason if unusable).
  if (!std::isfinite(best_rms)) return ChooseStart(&starts[best], nullptr);
  // The best one's simulation is not repeated.
  summary_.stages.emplace_back("start", starts[best]);
  start_parameters_ = std::move(best_parameters);
  x0_ = best_x0;
  CheckSimulatedStart(best_rms);
}

// The start is usable if its simulated response is: valid parameters, a model that does
// not diverge, a residual RMS within max_start_residual_ratio × the motion RMS.
void OutputErrorRun::CheckStart(const hosmid::Estimate& start) {
  std::string why;
  if (!start.parameters.IsValid(&why)) {
    start_problem_ = "start estimate is invalid: " + why;
    return;
  }
  CheckSimulatedStart(SimulateStart(start, &start_parameters_, &x0_, &start_segments_));
}

void OutputErrorRun::CheckSimulatedStart(double rms) {
  // The delay does not enter the equation-error regression, and a start from another
  // structure's fit has no limits: the start's delay and limits are scanned (a scanned
  // value replaces the start's only where it simulates closer to the record).
  const bool scan_delay = o_.fit.extensions.Has(ModelExtension::kDelay) && !o_.fixed.count("input_delay");
  const bool scan_limits = o_.fit.extensions.Has(ModelExtension::kSaturation) &&
                           !(o_.fixed.count("tau1_limit") && o_.fixed.count("tau2_limit"));
  if (scan_delay || scan_limits) rms = ScanActuatorStart(scan_delay, scan_limits, rms);
  details_.start_residual_rms_rad = rms;
  details_.start_residual_ratio = rms / motion_rms_rad_;
  if (!std::isfinite(rms)) {
    start_problem_ = "the start model diverges";
  } else if (rms > o_.max_start_residual_ratio * motion_rms_rad_) {
    start_problem_ = fmt::format("the start's residual RMS {:.3g} rad exceeds {} × the motion RMS {:.3g} rad",
                                 rms, o_.max_start_residual_ratio, motion_rms_rad_);
  }
}

// The candidates of the scans: the delay in samples, the limits as fractions of the
// channel's largest command.
constexpr std::array<double, 9> kDelayScanSamples = {0.0, -0.25, 0.25, -0.5, 0.5, -0.75, 0.75, -1.0, 1.0};

double OutputErrorRun::ScanActuatorStart(bool delay, bool limits, double rms) {
  double best = std::isfinite(rms) ? rms : std::numeric_limits<double>::infinity();
  // One slot's candidates side by side (each from the same start but for the slot); the
  // first of the smallest, as one after the other would keep it.
  auto scan = [&](std::optional<double> Parameters::*slot, std::span<const double> fractions, double unit) {
    std::vector<double> r(fractions.size());
    ParallelFor(fractions.size(), [&](std::size_t i) {
      Parameters p = start_parameters_;
      p.*slot = fractions[i] * unit;
      r[i] = StartResidualRms(p, x0_, start_segments_);
    });
    for (std::size_t i = 0; i < fractions.size(); ++i) {
      if (r[i] < best) {
        best = r[i];
        start_parameters_.*slot = fractions[i] * unit;
      }
    }
  };
  if (delay) scan(&Parameters::input_delay, kDelayScanSamples, MeanStep());
  if (!limits) return best;
  const StructureDefaults largest = FitStartDefaults(data_);
  if (!o_.fixed.count("tau1_limit")) scan(&Parameters::tau1_limit, kLimitScanFractions, largest.tau1_limit);
  if (!o_.fixed.count("tau2_limit")) scan(&Parameters::tau2_limit, kLimitScanFractions, largest.tau2_limit);
  return best;
}

bool OutputErrorRun::GlobalStart() {
  used_global_search_ = true;
  // x(t_0) held during the search: the start check's choice if a start was examined
  // (x̂(t_0) or at rest, whichever fitted better), else x̂(t_0).
  const std::optional<Parameters> found = RunGlobalSearch(data_, x0_, o_, &details_);
  if (!found) return false;
  hosmid::Estimate e;
  e.parameters = *found;
  e.initial_state = x0_;
  summary_.stages.emplace_back("global-search", e);
  start_parameters_ = *found;
  start_segments_.clear();
  if (o_.friction_velocity > 0.0) start_parameters_.friction_velocity = o_.friction_velocity;
  // Grow the horizon from the prefix the global search fitted.
  fit_options_.initial_horizon_s = std::max(o_.fit.initial_horizon_s, o_.global_search_duration_s);
  return true;
}

Summary OutputErrorRun::GlobalSearchFailed() {
  summary_.status = StatusCode::kFailure;
  summary_.message = fmt::format("{}; the global search found no finite residual",
                                 start_problem_.empty() ? "global search forced" : start_problem_);
  details_.used_global_search = true;
  return TakeSummary();
}

Summary OutputErrorRun::CandidateStartFailed() {
  summary_.status = StatusCode::kFailure;
  summary_.message = fmt::format("{}; a candidate structure's fit runs no global search", start_problem_);
  return TakeSummary();
}

}  // namespace hosmid::internal
