#ifndef HOSMID_ESTIMATORS_OUTPUT_ERROR_STARTS_H_
#define HOSMID_ESTIMATORS_OUTPUT_ERROR_STARTS_H_

// Where an output-error fit starts (estimators/output_error.cc; docs/output_error.md,
// "Starts and the global fallback"): the extended equation-error regression unfiltered
// and prefiltered, the global search, and the record helpers they share.

#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/dynamics.h"
#include "core/model_structure.h"
#include "core/parameters.h"
#include "estimators/equation_error_data.h"
#include "estimators/output_error.h"
#include "estimators/output_error_details.h"
#include "solvers/output_error_fit.h"

namespace hosmid {

/// The extended regression's prefilter cutoffs as fractions of the sampling rate (0:
/// none), each a start candidate: derivative noise biases the coefficients of the noisy
/// regressors (θ̈, ψ̈) toward zero, the more the finer an encoder's steps are against the
/// sampling rate; the prefilter removes it (estimators/extended_regression.h).
inline constexpr double kStartPrefilterFractions[] = {0.0, 0.03, 0.01, 0.003};

/// The extended regression of `structure` on `window` at each of kStartPrefilterFractions:
/// the usable estimates, in that order (the unfiltered one first) — or the unfiltered one
/// alone where the first prefilter's inertias agree with it (InertiasAgree: the
/// differentiator resolves the accelerations; no simulation is spent on the others).
std::vector<Parameters> ExtendedRegressionStarts(const EquationErrorData& window, const ModelStructure& structure,
                                                 double friction_velocity, const std::map<std::string, double>& known);

/// A start's parameters in `structure` as a fit of `data` takes them: the structure's
/// extensions at their defaults where `start` lacks them (WithStructure), v_s set where
/// friction_velocity > 0, D dropped unless estimate_D, the `fixed` values applied.
Parameters StartInStructure(const Parameters& start, const ModelStructure& structure, const OutputErrorData& data,
                            const std::map<std::string, double>& fixed, double friction_velocity, bool estimate_D);

/// A state x(t) of a fit with `from`'s sensor offsets moved to `to`'s: the measured angles
/// it predicts kept (x = measured − offset).
State4d InStructureOffsets(State4d x, const Parameters& from, const Parameters& to);

/// A warm start's segment states (start.segment_starts, InStructureOffsets to `p`) where
/// they begin where the segments of `data` at segment_s do; empty otherwise (the segments
/// then start from their angles).
std::vector<SegmentStart> WarmSegmentStates(const Estimate& start, const Parameters& p, const OutputErrorData& data,
                                            double segment_s);

/// `p` with each saturation limit not in `fixed` that clips nothing (at or above its
/// channel's largest command, `largest`) at kLimitStartCeiling of that command; nothing if
/// no limit is idle.
std::optional<Parameters> WithIdleLimitsInside(const Parameters& p, const StructureDefaults& largest,
                                               const std::map<std::string, double>& fixed);

/// The first `samples` samples of d.
OutputErrorData Prefix(const OutputErrorData& d, std::size_t samples);
/// Samples with t_k − t_0 ≤ duration_s.
std::size_t SamplesWithin(const OutputErrorData& d, double duration_s);
/// RMS of the angles about their first sample, rad: the residual of a model that predicts
/// no motion at all.
double MotionRms(const OutputErrorData& d);
/// Global search on z = log q, q = [h, Jy, Jz, k1..k4], minimizing log RMS(y(q) − ỹ) over
/// the first global_search_duration_s seconds with x(t_0) held at x0; its figures into
/// `details`. Nothing if it found no finite residual.
std::optional<Parameters> RunGlobalSearch(const OutputErrorData& data, const State4d& x0,
                                          const OutputErrorEstimator::Options& o, OutputErrorDetails* details);

}  // namespace hosmid

#endif  // HOSMID_ESTIMATORS_OUTPUT_ERROR_STARTS_H_
