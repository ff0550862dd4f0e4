#include "estimators/structure_screening.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string_view>

#include <fmt/format.h>

#include "core/memo.h"
#include "estimators/equation_error_data.h"
#include "estimators/extended_regression.h"
#include "estimators/output_error_starts.h"
#include "solvers/extension_scores.h"
#include "solvers/fit_segments.h"
#include "solvers/output_error_fit.h"

namespace hosmid {
namespace {

// A structure's score on the extended equation-error regression: Σ over the channels of
// rows · ln(RSS / rows) (a BIC without its penalty; the equation errors are coloured by
// the differentiation, so the penalty is an effect size instead); +∞ if it does not solve.
double EquationErrorScore(const EquationErrorData& window, const ModelStructure& structure,
                          const std::map<std::string, double>& fixed, double cutoff_hz) {
  const ExtendedRegressionResult r =
      SolveExtendedRegression(window, structure, Parameters::kDefaultFrictionVelocity, 1e12, fixed, cutoff_hz);
  if (!r.status.usable() || r.rows == 0) return std::numeric_limits<double>::infinity();
  double score = 0.0;
  const double rows = static_cast<double>(r.rows);
  for (double rss : r.residual_sum_squares) score += rows * std::log(std::max(rss, 1e-300) / rows);
  return score;
}

constexpr double kEquationErrorGain = 0.1;
constexpr double kSpringEvidence = 20.0;
constexpr double kUninformativeShare = 0.5;

// Beyond doubt: 10 × kSpringEvidence, where a spring-free rig's nominal regression has
// stood at most at 51 (the Quanser runs' closed loop) and 40 (the hardware stand-ins), the
// paper's gyroscope at 1464 / 2203 on the README record.
constexpr double kClearSpringEvidence = 10.0 * kSpringEvidence;

// A spring's evidence below this share of the other gimbal's: that gimbal is spring-free
// (BothSprung).
constexpr double kMarginalSpringShare = 0.25;

// Each spring's evidence in the regression of `structure` (k1's, k3's): the estimate over
// its standard error σ_e / √Σ angle² (σ_e the channel's equation-error RMS; a negative
// spring counts as none); both +∞ where the regression does not solve or leaves more than
// kUninformativeShare of a channel's Σ τ² unexplained (derivatives of quantized angles at a
// high rate, effects it lacks: it cannot tell, springs assumed).
std::array<double, 2> SpringEvidences(const EquationErrorData& window, const ModelStructure& structure,
                                      const std::map<std::string, double>& fixed, double cutoff_hz) {
  constexpr double kInfinity = std::numeric_limits<double>::infinity();
  const ExtendedRegressionResult r =
      SolveExtendedRegression(window, structure, Parameters::kDefaultFrictionVelocity, 1e12, fixed, cutoff_hz);
  if (!r.status.usable() || r.rows == 0) return {kInfinity, kInfinity};
  if (r.residual_sum_squares[0] > kUninformativeShare * r.torque_sum_squares[0] ||
      r.residual_sum_squares[1] > kUninformativeShare * r.torque_sum_squares[1]) {
    return {kInfinity, kInfinity};
  }
  const double rows = static_cast<double>(r.rows);
  return {r.parameters.k1 * window.theta.norm() / std::sqrt(r.residual_sum_squares[0] / rows),
          r.parameters.k3 * window.psi.norm() / std::sqrt(r.residual_sum_squares[1] / rows)};
}

// The springs' evidence: the larger of the two.
double SpringEvidence(const EquationErrorData& window, const ModelStructure& structure,
                      const std::map<std::string, double>& fixed, double cutoff_hz) {
  const std::array<double, 2> t = SpringEvidences(window, structure, fixed, cutoff_hz);
  return std::fmax(t[0], t[1]);  // a NaN side counts as none
}

// Whether the regression of `structure` clearly sees springs: an evidence of at least
// kSpringEvidence (or it cannot tell).
bool SpringsSeen(const EquationErrorData& window, const ModelStructure& structure,
                 const std::map<std::string, double>& fixed, double cutoff_hz) {
  return SpringEvidence(window, structure, fixed, cutoff_hz) >= kSpringEvidence;
}

// The screening's prefilter cutoffs as fractions of the sampling rate, in the order tried.
constexpr double kScreeningPrefilterFractions[] = {0.0, 0.03, 0.01, 0.003, 0.001};
constexpr double kAgreementRowsBelow = 0.3;

// The prefilter of the screening's regressions: the first cutoff of
// kScreeningPrefilterFractions whose inertias agree with the next one's (InertiasAgree;
// none where the unfiltered regression agrees with the first prefilter: the
// records whose derivatives the differentiator resolves), none if no two agree. The
// regression is of `from` with the actuator's groups (below).
double ScreeningCutoff(const EquationErrorData& window, const ModelStructure& from,
                       const std::map<std::string, double>& fixed) {
  // With the actuator's gain (where identifiable) and on the rows whose commands stay
  // below kAgreementRowsBelow of their largest (saturation with that limit given: no limit
  // fitted, and below any limit a record is expected to have): a structure that misses
  // them is misfitted, and its estimates then move with the cutoff for that reason.
  ModelStructure structure = from;
  structure.Set(ModelExtension::kSaturation);
  if (GainsIdentifiable(fixed)) structure.Set(ModelExtension::kGain);
  std::map<std::string, double> known = fixed;
  if (window.size() > 0) {
    known.emplace("tau1_limit", kAgreementRowsBelow * window.tau1.cwiseAbs().maxCoeff());
    known.emplace("tau2_limit", kAgreementRowsBelow * window.tau2.cwiseAbs().maxCoeff());
  }
  std::optional<Parameters> previous;
  double previous_cutoff = 0.0;
  for (const double fraction : kScreeningPrefilterFractions) {
    const double cutoff_hz = fraction / window.sample_time_s;
    const ExtendedRegressionResult r =
        SolveExtendedRegression(window, structure, Parameters::kDefaultFrictionVelocity, 1e12, known, cutoff_hz);
    if (!r.status.usable()) {
      previous.reset();
      continue;
    }
    if (previous && InertiasAgree(*previous, r.parameters)) return previous_cutoff;
    previous = r.parameters;
    previous_cutoff = cutoff_hz;
  }
  return 0.0;
}

// The forward selection of EquationErrorSuggestion on its window.
ModelStructure ComputeSuggestion(const EquationErrorData& window, const ModelStructure& from,
                                 const std::map<std::string, double>& fixed) {
  ModelStructure current = from;
  const double cutoff_hz = ScreeningCutoff(window, from, fixed);
  double score = EquationErrorScore(window, current, fixed, cutoff_hz);
  const double gain = kEquationErrorGain * static_cast<double>(window.size());
  while (true) {
    ModelExtension winner = ModelExtension::kOffsets;
    double round = std::numeric_limits<double>::infinity();
    for (ModelExtension e : kAllModelExtensions) {
      const bool constant = e == ModelExtension::kOffsets || e == ModelExtension::kBias;
      if (current.Has(e) || e == ModelExtension::kDelay ||
          (constant && (current.Has(ModelExtension::kOffsets) || current.Has(ModelExtension::kBias) ||
                        e != (current.springs ? ModelExtension::kOffsets : ModelExtension::kBias))) ||
          (e == ModelExtension::kGain && !GainsIdentifiable(fixed))) {
        continue;
      }
      ModelStructure trial = current;
      trial.Set(e);
      const double value = EquationErrorScore(window, trial, fixed, cutoff_hz);
      if (value < round) {
        round = value;
        winner = e;
      }
    }
    if (!(round < score - gain)) break;
    current.Set(winner);
    score = round;
  }
  // Springs the regression does not clearly see (a spring-free gyroscope), with the
  // groups above in (the nominal regression's springs absorb what a saturation or a gain
  // does): removed, which conditions the fits of a drifting record far better; the
  // output-error fit puts them back if its BIC wants them. Clearly: k1 or k3 at least
  // kSpringEvidence of its standard error σ_e / √Σ angle² (σ_e the channel's
  // equation-error RMS; a negative spring counts as none). The equation errors are
  // coloured and biased by the derivative estimates, so this is an effect size, not a
  // test: on the studies' records the paper's springs stand at 250–970, the spring-free
  // gyroscopes' at −22…5.4.
  if (current.springs && !fixed.count("k1") && !fixed.count("k3") && !SpringsSeen(window, current, fixed, cutoff_hz)) {
    current.springs = false;
  }
  return current;
}

// ComputeSuggestion, remembered: the
// segments' decision and model selection ask it of one record (core/memo.h).
ModelStructure SuggestionOn(const EquationErrorData& window, const ModelStructure& from,
                            const std::map<std::string, double>& fixed) {
  static RecentResults<ModelStructure> memo(4);
  std::vector<double> key{static_cast<double>(window.size()), from.springs ? 1.0 : 0.0};
  for (bool on : from.on) key.push_back(on ? 1.0 : 0.0);
  std::uint64_t h = 0x9E3779B97F4A7C15ULL;
  for (const Eigen::VectorXd* c : {&window.theta, &window.theta_d, &window.psi, &window.psi_d, &window.theta_dd,
                                   &window.psi_dd, &window.tau1, &window.tau2}) {
    h = HashBytes(c->data(), static_cast<std::size_t>(c->size()) * sizeof(double), h);
  }
  for (const auto& [name, value] : fixed) {
    h = HashBytes(name.data(), name.size(), h);
    h = HashBytes(&value, sizeof value, h);
  }
  key.push_back(HashKey(h));
  if (std::optional<ModelStructure> known = memo.Find(key)) return *known;
  ModelStructure suggested = ComputeSuggestion(window, from, fixed);
  memo.Remember(std::move(key), suggested);
  return suggested;
}

}  // namespace

ModelStructure EquationErrorSuggestion(const DifferentiatedDataset& dataset, const ModelStructure& from,
                                       const std::map<std::string, double>& fixed) {
  const EquationErrorData window = ExtractValidWindow(dataset, TorqueAlignment::kAutomatic);
  if (window.size() < static_cast<Eigen::Index>(kMinEquationErrorSamples)) return from;
  return SuggestionOn(window, from, fixed);
}

namespace {

// Whether both gimbals have a spring by the regression's evidences t (k1's, k3's): a
// gimbal is spring-free when its evidence is below half the suggestion's and below
// kMarginalSpringShare of the other gimbal's (a NaN one counts as none), or its k is fixed
// at 0. The records measured: the Quanser NR002 and R002 at 1.6 and 7.7 against their yaw
// springs' 51 and 50; the paper's gyroscope's weaker spring at 17.7 (x0 at rest,
// OutputErrorEstimatorTest).
bool BothSprung(const std::array<double, 2>& t, const std::map<std::string, double>& fixed) {
  auto spring_free = [&](int i, const char* name) {
    const auto it = fixed.find(name);
    if (it != fixed.end()) return it->second == 0.0;
    const double own = t[static_cast<std::size_t>(i)], other = t[static_cast<std::size_t>(1 - i)];
    return !(own >= 0.5 * kSpringEvidence) && !(own >= kMarginalSpringShare * other);
  };
  return !spring_free(0, "k1") && !spring_free(1, "k3");
}

}  // namespace

bool RegressionSeesBothSprings(const DifferentiatedDataset& dataset, const ModelStructure& from,
                               const std::map<std::string, double>& fixed) {
  if (!from.springs) return false;
  const EquationErrorData window = ExtractValidWindow(dataset, TorqueAlignment::kAutomatic);
  if (window.size() < static_cast<Eigen::Index>(kMinEquationErrorSamples)) return true;
  return BothSprung(SpringEvidences(window, from, fixed, 0.0), fixed);
}

bool SpringsHoldBothGimbals(const DifferentiatedDataset& dataset, const ModelStructure& from,
                            const std::map<std::string, double>& fixed) {
  if (!from.springs) return false;
  const EquationErrorData window = ExtractValidWindow(dataset, TorqueAlignment::kAutomatic);
  if (window.size() < static_cast<Eigen::Index>(kMinEquationErrorSamples)) return true;
  // One regression for both verdicts: each gimbal's spring, then the suggestion's.
  const std::array<double, 2> t = SpringEvidences(window, from, fixed, 0.0);
  if (!BothSprung(t, fixed)) return false;
  if (fixed.count("k1") || fixed.count("k3")) return true;
  const double evidence = std::fmax(t[0], t[1]);  // a NaN side counts as none
  if (std::isfinite(evidence) && evidence >= kClearSpringEvidence) return true;
  return SuggestionOn(window, from, fixed).springs;
}

bool OneShootingIntervalDrifts(const DifferentiatedDataset& dataset, const ModelStructure& structure,
                               const std::map<std::string, double>& fixed, double friction_velocity) {
  const EquationErrorData window = ExtractValidWindow(dataset, TorqueAlignment::kAutomatic);
  if (window.size() < static_cast<Eigen::Index>(kMinEquationErrorSamples)) return false;
  const OutputErrorData data = ToOutputErrorData(dataset);
  const double motion = MotionRms(data);
  const double step = (data.t.back() - data.t.front()) / static_cast<double>(data.size() - 1);
  double whole = std::numeric_limits<double>::infinity(), segmented = whole;
  for (const Parameters& start : ExtendedRegressionStarts(window, structure, friction_velocity, fixed)) {
    const Parameters p = StartInStructure(start, structure, data, fixed, friction_velocity, false);
    if (!p.IsValid(nullptr)) continue;
    const State4d x0 = StateFromAngles(data, 0, data.size(), p.theta_offset.value_or(0.0), p.psi_offset.value_or(0.0));
    const int substeps = AutomaticSubsteps(p, step);
    whole = std::min(whole, SegmentedResidualRms(data, p, x0, substeps, {}));
    if (!(whole <= motion)) {
      segmented = std::min(segmented, SegmentedResidualRms(data, p, x0, substeps,
                                                           SegmentStartsFromAngles(data, kAutoSegmentS, p)));
    }
  }
  return motion > 0.0 && whole > motion && segmented <= motion;
}

namespace {

// The score test of `groups` at the fit `fit` of `structure`: its estimate, initial states
// (of its segments, if any), substeps and left-out samples; nullopt where the test does not
// apply (the predictor, no estimate).
std::optional<ExtensionScores> ScoreAt(const DifferentiatedDataset& dataset, const Summary& fit,
                                       const ModelStructure& structure, const std::vector<ModelExtension>& groups,
                                       const FitPlan& plan, const OutputErrorEstimator::Options& options) {
  const OutputErrorDetails* d = fit.Details<OutputErrorDetails>();
  if (plan.noise != NoiseModel::kOutput || !fit.IsUsable() || d == nullptr || !fit.estimate.initial_state ||
      fit.estimate.disturbance || d->substeps <= 0) {
    return std::nullopt;
  }
  OutputErrorData data = ToOutputErrorData(dataset);
  if (!d->outlier_samples.empty()) {
    if (data.excluded.empty()) data.excluded.assign(data.size(), 0);
    for (std::size_t k : d->outlier_samples) data.excluded[k] = 1;
  }
  std::vector<std::string> fixed;
  for (const auto& [name, value] : options.fixed) fixed.push_back(name);
  const std::optional<ExtensionScores> scores = ScoreExtensions(data, fit.estimate.parameters, *fit.estimate.initial_state,
                                                                fit.estimate.segment_starts, d->substeps,
                                                                structure, groups, fixed,
                                                                options.fit.estimate_inertia_difference);
  if (!scores || !(scores->rss > 0.0)) return std::nullopt;
  return scores;
}

// The group's parameters that are fitted (not fixed).
int FreeParameters(ModelExtension e, const OutputErrorEstimator::Options& options) {
  int free = 0;
  for (std::string_view name : ExtensionParameterNames(e)) free += options.fixed.count(std::string(name)) ? 0 : 1;
  return free;
}

// n ln((RSS − ΔRSS)/RSS) + Δp ln n: the BIC change of an RSS decrease and Δp more unknowns.
double BicChange(const ExtensionScores& s, double rss_decrease, int more_unknowns) {
  const double n = static_cast<double>(s.residual_count);
  return n * std::log1p(-std::min(rss_decrease / s.rss, 1.0 - 1e-15)) + more_unknowns * std::log(n);
}

}  // namespace

std::vector<ModelExtension> PromisingGroups(const DifferentiatedDataset& dataset, const Summary& best,
                                            const ModelStructure& current, const std::vector<ModelExtension>& groups,
                                            const FitPlan& plan, const OutputErrorEstimator::Options& options) {
  const std::optional<ExtensionScores> scores =
      ScoreAt(dataset, best, current, groups, plan, options);
  if (!scores) return groups;
  std::vector<std::pair<double, ModelExtension>> ranked;
  for (ModelExtension e : groups) {
    const double change = BicChange(*scores, scores->rss_decrease.at(e), FreeParameters(e, options));
    if (change < -options.min_bic_decrease) ranked.emplace_back(change, e);
  }
  std::stable_sort(ranked.begin(), ranked.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  // The best, with the other of its nearly collinear pair where it has one (the fits tell
  // them apart), else with the second best: one fit per core.
  std::vector<ModelExtension> out;
  if (ranked.empty()) {
    // The saturation's score is a lower bound (its scan holds the other parameters): where
    // nothing is promising, it is fitted.
    if (std::find(groups.begin(), groups.end(), ModelExtension::kSaturation) != groups.end()) {
      out.push_back(ModelExtension::kSaturation);
    }
    return out;
  }
  const ModelExtension top = ranked.front().second;
  out.push_back(top);
  for (const auto& [a, b] : kNearlyCollinearGroups) {
    const ModelExtension other = top == a ? b : top == b ? a : top;
    if (other != top && std::find(groups.begin(), groups.end(), other) != groups.end()) out.push_back(other);
  }
  if (out.size() == 1 && ranked.size() > 1) out.push_back(ranked[1].second);
  // The saturation's score is a lower bound: promising at all, it is fitted too.
  const bool saturation = std::any_of(ranked.begin(), ranked.end(),
                                      [](const auto& r) { return r.second == ModelExtension::kSaturation; });
  if (saturation && std::find(out.begin(), out.end(), ModelExtension::kSaturation) == out.end()) {
    out.push_back(ModelExtension::kSaturation);
  }
  return out;
}

hosmid::Estimate EquivalentStart(hosmid::Estimate e, ModelExtension has, ModelExtension swap,
                                 const ModelStructure& trial, const StructureDefaults& defaults) {
  Parameters& p = e.parameters;
  const Parameters before = p;
  p = WithStructure(p, trial, defaults);
  // The measured-angle shifts of θ and ψ from `e` to the result.
  double shift_theta = 0.0, shift_psi = 0.0;
  if (has == ModelExtension::kOffsets && swap == ModelExtension::kBias) {
    shift_theta = before.theta_offset.value_or(0.0);
    shift_psi = before.psi_offset.value_or(0.0);
    p.tau1_bias = before.k1 * shift_theta;
    p.tau2_bias = before.k3 * shift_psi;
  } else if (has == ModelExtension::kBias && swap == ModelExtension::kOffsets) {
    p.theta_offset = before.k1 > 0.0 ? before.tau1_bias.value_or(0.0) / before.k1 : 0.0;
    p.psi_offset = before.k3 > 0.0 ? before.tau2_bias.value_or(0.0) / before.k3 : 0.0;
    shift_theta = -*p.theta_offset;
    shift_psi = -*p.psi_offset;
  } else if (has == ModelExtension::kDelay && swap == ModelExtension::kLag) {
    if (before.input_delay.value_or(0.0) > 0.0) p.actuator_lag = before.input_delay;
  } else if (has == ModelExtension::kLag && swap == ModelExtension::kDelay) {
    p.input_delay = before.actuator_lag;
  }
  auto move = [&](State4d* x) {
    (*x)[0] += shift_theta;
    (*x)[2] += shift_psi;
  };
  if (e.initial_state) move(&*e.initial_state);
  for (SegmentStart& s : e.segment_starts) move(&s.state);
  return e;
}

std::pair<ModelExtension, ModelExtension> PreferredFirst(std::pair<ModelExtension, ModelExtension> pair,
                                                         const Summary* delay_fit, double sample_time_s) {
  if (pair.second != ModelExtension::kDelay || delay_fit == nullptr) return pair;
  const std::optional<double> d = delay_fit->estimate.parameters.input_delay;
  if (d && std::abs(*d) <= sample_time_s) return {pair.second, pair.first};
  return pair;
}

std::string CannotTellApart(ModelExtension preferred, double a, double b) {
  const bool constant = preferred == ModelExtension::kOffsets || preferred == ModelExtension::kBias;
  return fmt::format("{} (BIC {:.1f} and {:.1f}); {} kept",
                     constant ? "offsets and torque biases cannot be told apart at these deflections"
                              : "an actuator lag and an input delay cannot be told apart on this record",
                     a, b, ToString(preferred));
}

std::vector<ModelExtension> AddableGroups(const ModelStructure& current, const std::map<std::string, double>& fixed) {
  std::vector<ModelExtension> groups;
  for (ModelExtension e : kAllModelExtensions) {
    if (!current.Has(e) && (e != ModelExtension::kGain || GainsIdentifiable(fixed))) groups.push_back(e);
  }
  return groups;
}

ModelStructure GroupsOfFixedParameters(const std::map<std::string, double>& fixed) {
  ModelStructure forced;
  for (const auto& [name, value] : fixed) {
    for (ModelExtension e : kAllModelExtensions) {
      const std::vector<std::string_view> names = ExtensionParameterNames(e);
      if (std::find(names.begin(), names.end(), name) != names.end()) forced.Set(e);
    }
  }
  return forced;
}

}  // namespace hosmid
