#include "estimators/output_error_starts.h"

#include <algorithm>
#include <cmath>
#include <tuple>

#include "estimators/extended_regression.h"
#include "solvers/fit_segments.h"
#include "solvers/extension_scores.h"
#include "solvers/global_search.h"

namespace hosmid {
namespace {

// The global search's penalty on models whose nutation the sampling cannot resolve:
// this slope × log(ω_n τ / kMaxResolvedNutationPhaseRad) added to the log RMS beyond the
// limit (dimensionless; continuous at the limit, steep enough to push BOBYQA back).
constexpr double kUnresolvedNutationPenaltySlope = 20.0;

}  // namespace

std::vector<Parameters> ExtendedRegressionStarts(const EquationErrorData& window, const ModelStructure& structure,
                                                 double friction_velocity, const std::map<std::string, double>& known) {
  std::vector<Parameters> starts;
  for (const double fraction : kStartPrefilterFractions) {
    const ExtendedRegressionResult r =
        SolveExtendedRegression(window, structure, friction_velocity, 1e12, known, fraction / window.sample_time_s);
    if (!r.status.usable()) continue;
    // An unfiltered estimate the first prefilter agrees with is not noise-biased: alone.
    if (starts.size() == 1 && fraction == kStartPrefilterFractions[1] && InertiasAgree(starts.front(), r.parameters)) {
      return starts;
    }
    starts.push_back(r.parameters);
  }
  return starts;
}

Parameters StartInStructure(const Parameters& start, const ModelStructure& structure, const OutputErrorData& data,
                            const std::map<std::string, double>& fixed, double friction_velocity, bool estimate_D) {
  Parameters p = WithStructure(start, structure, FitStartDefaults(data));
  if (friction_velocity > 0.0) p.friction_velocity = friction_velocity;
  if (!estimate_D) p.D.reset();
  for (const auto& [name, value] : fixed) {
    if (FindParameter(p, name).has_value() || name == "D") SetParameter(&p, name, value);
  }
  return p;
}

State4d InStructureOffsets(State4d x, const Parameters& from, const Parameters& to) {
  x[0] += from.theta_offset.value_or(0.0) - to.theta_offset.value_or(0.0);
  x[2] += from.psi_offset.value_or(0.0) - to.psi_offset.value_or(0.0);
  return x;
}

std::vector<SegmentStart> WarmSegmentStates(const Estimate& start, const Parameters& p, const OutputErrorData& data,
                                            double segment_s) {
  FitRecord whole;
  whole.data = &data;
  const auto bounds = SegmentBounds(whole, segment_s);  // the first segment is x(t_0)'s
  std::vector<SegmentStart> warm = start.segment_starts;
  if (!(segment_s > 0.0) || warm.size() + 1 != bounds.size()) return {};
  for (std::size_t i = 0; i < warm.size(); ++i) {
    if (warm[i].begin != bounds[i + 1].first || !warm[i].state.allFinite()) return {};
    warm[i].state = InStructureOffsets(warm[i].state, start.parameters, p);
  }
  return warm;
}

std::optional<Parameters> WithIdleLimitsInside(const Parameters& p, const StructureDefaults& largest,
                                               const std::map<std::string, double>& fixed) {
  Parameters inside = p;
  bool idle = false;
  for (const auto& [slot, peak, name] : {std::tuple{&Parameters::tau1_limit, largest.tau1_limit, "tau1_limit"},
                                         std::tuple{&Parameters::tau2_limit, largest.tau2_limit, "tau2_limit"}}) {
    const std::optional<double>& limit = p.*slot;
    if (!limit || fixed.count(name) || !(peak > 0.0) || *limit < peak) continue;
    inside.*slot = kLimitStartCeiling * peak;
    idle = true;
  }
  if (!idle) return std::nullopt;
  return inside;
}

OutputErrorData Prefix(const OutputErrorData& d, std::size_t samples) {
  const auto n = static_cast<std::ptrdiff_t>(samples);
  OutputErrorData prefix;
  prefix.t.assign(d.t.begin(), d.t.begin() + n);
  prefix.torque.assign(d.torque.begin(), d.torque.begin() + n);
  prefix.theta_measured.assign(d.theta_measured.begin(), d.theta_measured.begin() + n);
  prefix.psi_measured.assign(d.psi_measured.begin(), d.psi_measured.begin() + n);
  if (!d.excluded.empty()) prefix.excluded.assign(d.excluded.begin(), d.excluded.begin() + n);
  return prefix;
}

std::size_t SamplesWithin(const OutputErrorData& d, double duration_s) {
  std::size_t samples = 0;
  while (samples < d.size() && d.t[samples] - d.t[0] <= duration_s) ++samples;
  return samples;
}

double MotionRms(const OutputErrorData& d) {
  double sum = 0.0;
  for (std::size_t k = 0; k < d.size(); ++k) {
    const double a = d.theta_measured[k] - d.theta_measured[0];
    const double b = d.psi_measured[k] - d.psi_measured[0];
    sum += a * a + b * b;
  }
  return std::sqrt(sum / static_cast<double>(2 * d.size()));
}

std::optional<Parameters> RunGlobalSearch(const OutputErrorData& data, const State4d& x0,
                                          const OutputErrorEstimator::Options& o, OutputErrorDetails* details) {
  const std::size_t samples = std::max(SamplesWithin(data, o.global_search_duration_s),
                                       std::min(data.size(), kMinOutputErrorSamples));
  const ParameterVector lower = ToVector(o.global_lower).array().log();
  const ParameterVector upper = ToVector(o.global_upper).array().log();
  // Models whose nutation the sampling cannot resolve (ω_n τ > kMaxResolvedNutationPhaseRad)
  // can follow the noise with an aliased nutation, and the fit rejects them: pushed back
  // by a penalty that is continuous at the limit.
  const double sample_time_s = (data.t.back() - data.t.front()) / static_cast<double>(data.size() - 1);
  const GlobalObjective objective = [&](const Eigen::VectorXd& z) {
    const Parameters p = FromVector(ParameterVector(z.array().exp()));
    const double log_rms = std::log(OutputErrorResidualRms(data, p, x0, o.global_search_substeps, samples));
    const double phase = NutationFrequency(p) * sample_time_s;
    return phase > kMaxResolvedNutationPhaseRad
               ? log_rms + kUnresolvedNutationPenaltySlope * std::log(phase / kMaxResolvedNutationPhaseRad)
               : log_rms;
  };
  const GlobalSearchResult g = MinimizeGlobally(objective, lower, upper, o.global);
  details->global_search_evaluations = g.evaluations;
  details->global_search_samples = static_cast<double>(samples);
  details->global_search_best_start = g.best_start;
  if (!g.status.usable()) return std::nullopt;
  details->global_search_residual_rms_rad = std::exp(g.value);
  return FromVector(ParameterVector(g.x.array().exp()));
}

}  // namespace hosmid
