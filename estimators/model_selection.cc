// OutputErrorEstimator's fits of one model structure with the glitch pass
// (FitStructure), and its automatic model structure (options.model = "auto"): forward
// selection over the extension groups by the Bayesian information criterion
// (docs/output_error.md, "Model structure"). One fit is FitStructureOnce's
// (estimators/output_error.cc).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "core/model_structure.h"
#include "estimators/equation_error_data.h"
#include "estimators/extended_regression.h"
#include "estimators/output_error.h"
#include "estimators/residual_diagnostics.h"
#include "solvers/output_error_fit.h"

namespace hosmid {

namespace {

// Samples whose residual in either channel exceeds threshold × the robust σ̂ of that
// channel (1.4826 median |r|), not already excluded.
std::vector<std::size_t> ResidualOutliers(const DifferentiatedDataset& dataset, const Summary& s,
                                          double threshold) {
  std::vector<std::size_t> out;
  if (!s.IsUsable() || !s.estimate.initial_state) return out;
  const OutputErrorData d = ToOutputErrorData(dataset);
  const OutputErrorDetails* details = s.Details<OutputErrorDetails>();
  const int substeps = details != nullptr ? details->substeps : 0;
  const std::vector<double> r = OutputErrorResiduals(d, s.estimate.parameters, *s.estimate.initial_state, substeps,
                                                   s.estimate.segment_starts, s.estimate.disturbance);
  if (r.empty()) return out;
  const std::size_t n = d.size();
  double sigma[2];
  for (int c = 0; c < 2; ++c) {
    std::vector<double> a;
    a.reserve(n);
    for (std::size_t k = 0; k < n; ++k) {
      if (dataset.excluded.empty() || dataset.excluded[k] == 0) a.push_back(std::abs(r[2 * k + c]));
    }
    if (a.empty()) return out;
    auto middle = a.begin() + static_cast<std::ptrdiff_t>(a.size() / 2);
    std::nth_element(a.begin(), middle, a.end());
    sigma[c] = 1.482602218505602 * *middle;
  }
  for (std::size_t k = 0; k < n; ++k) {
    if (!dataset.excluded.empty() && dataset.excluded[k] != 0) continue;
    if (std::abs(r[2 * k]) > threshold * sigma[0] || std::abs(r[2 * k + 1]) > threshold * sigma[1]) out.push_back(k);
  }
  return out;
}

// The output-error details of a Summary of this estimator (set by every path of
// FitStructureOnce), made if missing.
OutputErrorDetails& MutableDetails(Summary* s) {
  if (s->details.Get<OutputErrorDetails>() == nullptr) s->details.Set(OutputErrorDetails{});
  return *s->details.GetMutable<OutputErrorDetails>();
}

std::vector<std::size_t> ExcludedSamples(const DifferentiatedDataset& d) {
  std::vector<std::size_t> out;
  for (std::size_t k = 0; k < d.excluded.size(); ++k) {
    if (d.excluded[k] != 0) out.push_back(k);
  }
  return out;
}

}  // namespace

Summary OutputErrorEstimator::FitStructure(const DifferentiatedDataset& dataset,
                                           const hosmid::Estimate* start,
                                           const ModelStructure& structure, const FitPlan& plan,
                                           Effort effort) const {
  Summary s = FitStructureOnce(dataset, start, structure, plan, effort);
  const std::vector<std::size_t> extra = ResidualOutliers(dataset, s, options_.outlier_threshold);
  // A handful of samples far outside the noise are glitches the screen before
  // differentiation missed: leave them out and refit from this estimate. Many are not
  // glitches but a model that does not fit; they stay.
  if (!extra.empty() && extra.size() <= dataset.size() / 100) {
    DifferentiatedDataset screened = dataset;
    if (screened.excluded.empty()) screened.excluded.assign(screened.size(), 0);
    for (std::size_t k : extra) screened.excluded[k] = 1;
    hosmid::Estimate warm = s.estimate;
    Summary again = FitStructureOnce(screened, &warm, structure, plan, effort);
    if (again.IsUsable()) {
      MutableDetails(&again).outlier_samples = ExcludedSamples(screened);
      again.stages.insert(again.stages.begin(), s.stages.begin(), s.stages.end());
      return again;
    }
  }
  MutableDetails(&s).outlier_samples = ExcludedSamples(dataset);
  return s;
}

namespace {

// The BIC of a fit's Summary; NaN when it has none (an unusable fit).
double BicOf(const Summary& s) {
  const OutputErrorDetails* d = s.Details<OutputErrorDetails>();
  return s.IsUsable() && d != nullptr && d->bic ? *d->bic : std::numeric_limits<double>::quiet_NaN();
}

// σ̂ over the angles' own noise; NaN when the fit did not get that far.
double NoiseRatioOf(const Summary& s) {
  const OutputErrorDetails* d = s.Details<OutputErrorDetails>();
  return d != nullptr && d->residual_to_noise_ratio ? *d->residual_to_noise_ratio
                                                    : std::numeric_limits<double>::quiet_NaN();
}

// A candidate's record; `begin`: when its fit started.
ModelCandidate CandidateOf(const ModelStructure& structure, const Summary& s,
                           std::chrono::steady_clock::time_point begin) {
  ModelCandidate c;
  c.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  c.structure = structure.ToString();
  const OutputErrorDetails* d = s.Details<OutputErrorDetails>();
  if (d != nullptr && d->noise_model != "output") c.structure += " (" + d->noise_model + " noise)";
  c.bic = BicOf(s);
  c.residual_rms_rad = s.residual_rms_rad;
  c.residual_to_noise_ratio = NoiseRatioOf(s);
  c.status = std::string(ToString(s.status));
  return c;
}

}  // namespace

namespace {

// The effect the residuals of a fit that misses the noise point to, from their tests:
// correlated with a torque → an actuator effect the lag does not cover; not white but
// uncorrelated with the torques → dynamics or a disturbance outside the model (a
// resonance, vibration, another friction law); neither → noise that is not white or
// Gaussian beyond what the screening removed.
std::string WhatTheResidualsPointTo(const DifferentiatedDataset& dataset, const Summary& s) {
  const ResidualDiagnostics d = DiagnoseResiduals(dataset, s.estimate);
  if (!d.available) return "the record holds an effect outside the model (see model.candidates)";
  const ChannelResidualTests& worse =
      d.theta.input_correlation.statistic >= d.psi.input_correlation.statistic ? d.theta : d.psi;
  const char* channel = &worse == &d.theta ? "theta" : "psi";
  if (!d.theta.input_correlation.passed || !d.psi.input_correlation.passed) {
    return fmt::format("the {} residual is correlated with {} at lag {} (statistic {:.1f} > {:.1f}): an "
                       "actuator effect outside the model (a lag of another form, a torque nonlinearity, a gain "
                       "or limit the structure lacks)",
                       channel, worse.input, worse.input_correlation.worst_lag, worse.input_correlation.statistic,
                       worse.input_correlation.threshold);
  }
  if (!d.theta.whiteness.passed || !d.psi.whiteness.passed) {
    const ChannelResidualTests& w = d.theta.whiteness.statistic >= d.psi.whiteness.statistic ? d.theta : d.psi;
    return fmt::format("the residuals are not white ({} autocorrelation {:.1f} > {:.1f} at lag {}) but "
                       "uncorrelated with the torques: dynamics or a disturbance outside the model "
                       "(a resonance, vibration, another friction law)",
                       &w == &d.theta ? "theta" : "psi", w.whiteness.statistic, w.whiteness.threshold,
                       w.whiteness.worst_lag);
  }
  return "the residuals are white and uncorrelated with the torques: noise that is larger than the angles' "
         "own noise estimate (not white or not Gaussian), rather than a missing effect";
}

// Groups the data can hardly tell apart, the first preferred: offsets and biases at small
// deflections (b ≈ k·offset; a sensor zero is the commoner cause), a lag and a delay of
// the same size (both shift the torque in time; a leading delay, which no lag can mimic,
// wins clearly anyway). Which of the lag and the delay is preferred depends on the shift
// (PreferredFirst): within a sample it is the logger's timing, a delay; longer, the
// amplifier's dynamics, a lag.
constexpr std::pair<ModelExtension, ModelExtension> kNearlyCollinearGroups[] = {
    {ModelExtension::kOffsets, ModelExtension::kBias},
    {ModelExtension::kLag, ModelExtension::kDelay},
};

// The pair in preference order, given the fit with the delay (if any): the delay first
// when its |input_delay| is within one sample time T.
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

// The round's winner, or the preferred group of a nearly collinear pair when the winner
// is the other one and beats it by less than `min_bic_decrease`; *note says so.
template <typename Bic>
ModelExtension PreferredOfNearlyCollinear(const std::map<ModelExtension, Summary>& tried, ModelExtension winner,
                                          double min_bic_decrease, double sample_time_s, const Bic& bic,
                                          std::string* note) {
  for (const auto& pair : kNearlyCollinearGroups) {
    const auto it = tried.find(ModelExtension::kDelay);
    const auto [preferred, other] = PreferredFirst(pair, it == tried.end() ? nullptr : &it->second, sample_time_s);
    if (!tried.count(preferred) || !tried.count(other) || (winner != preferred && winner != other)) continue;
    const double a = bic(tried.at(preferred)), b = bic(tried.at(other));
    if (!(std::abs(a - b) < min_bic_decrease) || !tried.at(preferred).IsUsable()) continue;
    *note += (note->empty() ? "" : "; ") + CannotTellApart(preferred, a, b);
    return preferred;
  }
  return winner;
}

// Whether the fit's springs k1 and k3 are both within kZeroStandardErrors of their
// standard errors of zero (the candidates of the springs' removal).
bool SpringsLookZero(const Summary& s) {
  if (!s.IsUsable() || !s.estimate.standard_errors) return false;
  const ParameterVector se = *s.estimate.standard_errors;
  return IsIndistinguishableFromZero(s.estimate.parameters.k1, se[3]) &&
         IsIndistinguishableFromZero(s.estimate.parameters.k3, se[5]);
}

// A structure's score on the extended equation-error regression: Σ over the channels of
// rows · ln(RSS / rows) (a BIC without its penalty; the equation errors are coloured by
// the differentiation, so the penalty is an effect size instead); +∞ if it does not solve.
double EquationErrorScore(const EquationErrorData& window, const ModelStructure& structure,
                          const std::map<std::string, double>& fixed) {
  const ExtendedRegressionResult r =
      SolveExtendedRegression(window, structure, Parameters::kDefaultFrictionVelocity, 1e12, fixed);
  if (!r.status.usable() || r.rows == 0) return std::numeric_limits<double>::infinity();
  double score = 0.0;
  const double rows = static_cast<double>(r.rows);
  for (double rss : r.residual_sum_squares) score += rows * std::log(std::max(rss, 1e-300) / rows);
  return score;
}

// The structure a forward selection on the extended equation-error regression suggests,
// from `from`: each round adds the group that lowers the score most, while it lowers it
// by at least kEquationErrorGain × rows (about a 5 % smaller RSS in each channel). The
// regression cannot see a delay (it is not linear in it) and cannot tell offsets from
// biases (one constant per row): those are left to the output-error rounds (the bias
// stands for both without springs, where an offset does nothing in the regression).
// Last, springs the regression finds zero are removed (below).
constexpr double kEquationErrorGain = 0.1;
constexpr double kSpringEvidence = 20.0;

// Whether the regression of `structure` clearly sees springs: k1 or k3 at least
// kSpringEvidence of its standard error (below).
bool SpringsSeen(const EquationErrorData& window, const ModelStructure& structure,
                 const std::map<std::string, double>& fixed) {
  const ExtendedRegressionResult r =
      SolveExtendedRegression(window, structure, Parameters::kDefaultFrictionVelocity, 1e12, fixed);
  if (!r.status.usable() || r.rows == 0) return true;
  const double rows = static_cast<double>(r.rows);
  const double t1 = r.parameters.k1 * window.theta.norm() / std::sqrt(r.residual_sum_squares[0] / rows);
  const double t3 = r.parameters.k3 * window.psi.norm() / std::sqrt(r.residual_sum_squares[1] / rows);
  return t1 >= kSpringEvidence || t3 >= kSpringEvidence;
}

ModelStructure EquationErrorSuggestion(const DifferentiatedDataset& dataset, const ModelStructure& from,
                                       const std::map<std::string, double>& fixed) {
  const EquationErrorData window = ExtractValidWindow(dataset, TorqueAlignment::kAutomatic);
  if (window.size() < static_cast<Eigen::Index>(kMinEquationErrorSamples)) return from;
  ModelStructure current = from;
  double score = EquationErrorScore(window, current, fixed);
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
      const double value = EquationErrorScore(window, trial, fixed);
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
  if (current.springs && !fixed.count("k1") && !fixed.count("k3") && !SpringsSeen(window, current, fixed)) {
    current.springs = false;
  }
  return current;
}

}  // namespace

bool SpringsSeenByRegression(const DifferentiatedDataset& dataset, const ModelStructure& structure,
                             const std::map<std::string, double>& fixed) {
  const EquationErrorData window = ExtractValidWindow(dataset, TorqueAlignment::kAutomatic);
  return window.size() < static_cast<Eigen::Index>(kMinEquationErrorSamples) || SpringsSeen(window, structure, fixed);
}

namespace {

// The record's duration, s.
double Duration(const DifferentiatedDataset& d) { return d.t.empty() ? 0.0 : d.t.back() - d.t.front(); }

// Under "auto" (no length given), whether the record is long enough for segments.
bool AutoSegmentsMayApply(const std::string& segments, const DifferentiatedDataset& d) {
  return !ParseSegments(segments) && Duration(d) >= kAutoSegmentMinCount * kAutoSegmentS;
}

}  // namespace

Summary OutputErrorEstimator::ChooseNoiseModel(const DifferentiatedDataset& dataset, const ModelStructure& structure,
                                               Summary output, FitPlan* plan) const {
  // With segments the predictor is not tried: the segments' states and its corrections
  // explain the same drift, and together they leave the information singular (the Quanser
  // logs: reciprocal condition 1e-29).
  if (ParseNoiseModel(options_.noise_model) || plan->noise != NoiseModel::kOutput || plan->segment_s > 0.0) {
    return output;
  }
  // White residuals at the noise are the measurement noise: nothing to model. A fit
  // beyond kInsufficientDataResidualRatio × the noise misses an effect or drifts (the
  // rounds' groups, the segments come first): a predictor would only track what it misses.
  const double ratio = NoiseRatioOf(output);
  if (output.IsUsable() && !(ratio > options_.nominal_residual_ratio && ratio <= kInsufficientDataResidualRatio)) {
    return output;
  }
  if (output.IsUsable()) {
    const ResidualDiagnostics d = DiagnoseResiduals(dataset, output.estimate);
    if (d.available && d.theta.whiteness.passed && d.psi.whiteness.passed) return output;
  }
  FitPlan process = *plan;
  process.noise = NoiseModel::kProcess;
  hosmid::Estimate warm = output.estimate;
  Summary s = FitStructure(dataset, output.IsUsable() ? &warm : nullptr, structure, process, Effort::kCandidate);
  // Kept where it whitens the residuals: a missing deterministic effect (an offset, a
  // friction, an actuator's lag) also lowers the BIC under a predictor that tracks it,
  // but leaves its innovations coloured or correlated with the torques.
  const bool better = s.IsUsable() && (!output.IsUsable() || BicOf(s) < BicOf(output) - options_.min_bic_decrease);
  if (!better || !DiagnoseResiduals(dataset, s.estimate).passed()) return output;
  *plan = process;
  s.stages.insert(s.stages.begin(), output.stages.begin(), output.stages.end());
  return s;
}

Summary OutputErrorEstimator::FitGivenStructure(const DifferentiatedDataset& dataset, const hosmid::Estimate* start,
                                                const ModelStructure& structure, FitPlan plan) const {
  Summary s = FitGivenStructureAnyPlan(dataset, start, structure, plan);
  // A given structure that misses the noise: say what its residuals point to.
  if (s.IsUsable() && NoiseRatioOf(s) > options_.max_residual_to_noise_ratio) {
    s.message += "; the residuals point to " + WhatTheResidualsPointTo(dataset, s);
  }
  return s;
}

Summary OutputErrorEstimator::FitGivenStructureAnyPlan(const DifferentiatedDataset& dataset,
                                                       const hosmid::Estimate* start, const ModelStructure& structure,
                                                       FitPlan plan) const {
  Summary s = ChooseNoiseModel(dataset, structure, FitStructure(dataset, start, structure, plan), &plan);
  const bool drifts = !s.IsUsable() || NoiseRatioOf(s) > kInsufficientDataResidualRatio;
  // A record whose commands cannot support any model (insufficient-data) is not retried.
  if (plan.segment_s > 0.0 || !drifts || !AutoSegmentsMayApply(options_.segments, dataset) ||
      !WhyTheRecordCannotSupportTheModel(ToOutputErrorData(dataset)).empty()) {
    return s;
  }
  FitPlan segments = plan;
  segments.segment_s = kAutoSegmentS;
  Summary segmented = ChooseNoiseModel(dataset, structure, FitStructure(dataset, start, structure, segments), &segments);
  const bool better = segmented.IsUsable() &&
                      (!s.IsUsable() || BicOf(segmented) < BicOf(s) - options_.min_bic_decrease);
  return better ? segmented : s;
}

double OutputErrorEstimator::RecordSegmentLength(const DifferentiatedDataset& dataset) const {
  // Marginally stable: the regression is run only where its answer matters.
  bool marginally_stable = false;
  // A record whose commands cannot support any model (insufficient-data) is decided by its
  // single-shooting fit: segments would only spend their iterations on it.
  if (AutoSegmentsMayApply(options_.segments, dataset) &&
      WhyTheRecordCannotSupportTheModel(ToOutputErrorData(dataset)).empty()) {
    const ModelStructure given = options_.model == "auto" ? ModelStructure{} : ModelStructure::Parse(options_.model);
    marginally_stable = HasNoSprings(given, options_.fixed) ||
                        (options_.model == "auto" && !SpringsSeenByRegression(dataset, given, options_.fixed));
  }
  return SegmentLength(options_.segments, marginally_stable, Duration(dataset));
}

namespace {

// Effects that need each other (a gain and a saturation: neither alone fits) defeat a
// selection one group at a time: the structure the equation-error regression suggests,
// when it changes two groups or more, is fitted first (`fit`: a candidate's fit); the lag
// and the delay, offsets and biases swapped where the BIC says so; each of its groups
// dropped again unless the BIC keeps it; springs it removed put back if the BIC wants
// them. *current and *best are replaced where the suggestion wins — only where it fits
// markedly better (at the noise, or at most kSuggestionMisfitShare of the misfit).
// Returns the structure suggested.
constexpr double kSuggestionMisfitShare = 0.5;
constexpr double kInfinity = std::numeric_limits<double>::infinity();

template <typename Fit, typename Bic>
ModelStructure AdoptSuggestion(const DifferentiatedDataset& dataset, const OutputErrorEstimator::Options& options,
                     const ModelStructure& forced, double sample_time_s, const Fit& fit, const Bic& bic,
                     ModelStructure* current, Summary* best, std::string* note) {
  const ModelStructure suggested = EquationErrorSuggestion(dataset, *current, options.fixed);
  const auto changes = [](const ModelStructure& s) { return s.Names().size() + (s.springs ? 0 : 1); };
  if (changes(suggested) >= changes(*current) + 2) {
    Summary s = fit(suggested, nullptr);
    // Adopted when it fits markedly better: at the noise, or at most half the misfit of
    // the structure it replaces (coloured residuals — a vibration, a disturbance — lower
    // the BIC of any extra group without bringing the fit nearer the noise).
    const double ratio = NoiseRatioOf(s), before = best->IsUsable() ? NoiseRatioOf(*best) : kInfinity;
    const bool markedly = s.IsUsable() && std::isfinite(ratio) && (ratio <= options.max_residual_to_noise_ratio ||
                                           !(ratio > kSuggestionMisfitShare * before));
    if (markedly && bic(s) < bic(*best) - options.min_bic_decrease) {
      *current = suggested;
      *best = std::move(s);
      // The regression sees a delay as a lag and offsets as biases: the other of each
      // nearly collinear pair replaces the suggested one where the BIC says so (the
      // preferred one kept when they cannot be told apart).
      for (const auto& pair : kNearlyCollinearGroups) {
        for (const auto& [has, swap] : {pair, std::pair{pair.second, pair.first}}) {
          if (!current->Has(has) || current->Has(swap) || forced.Has(has)) continue;
          ModelStructure trial = *current;
          trial.Set(has, false);
          trial.Set(swap);
          Summary swapped = fit(trial, nullptr);
          const Summary* delay_fit = has == ModelExtension::kDelay ? best : swap == ModelExtension::kDelay ? &swapped
                                                                                                         : nullptr;
          const ModelExtension preferred = PreferredFirst(pair, delay_fit, sample_time_s).first;
          const double a = bic(swapped), b = bic(*best);
          if (std::abs(a - b) < options.min_bic_decrease && swapped.IsUsable() && best->IsUsable()) {
            *note += (note->empty() ? "" : "; ") + CannotTellApart(preferred, preferred == swap ? a : b,
                                                                 preferred == swap ? b : a);
          }
          const double margin = swap == preferred ? options.min_bic_decrease : -options.min_bic_decrease;
          if (a < b + margin) {
            *current = trial;
            *best = std::move(swapped);
          }
          break;
        }
      }
      for (ModelExtension e : kAllModelExtensions) {
        if (!current->Has(e) || forced.Has(e)) continue;
        ModelStructure trial = *current;
        trial.Set(e, false);
        hosmid::Estimate warm = best->estimate;
        warm.parameters = WithStructure(warm.parameters, trial, FitStartDefaults(ToOutputErrorData(dataset)));
        Summary without = fit(trial, &warm);
        if (bic(without) < bic(*best) + options.min_bic_decrease) {
          *current = trial;
          *best = std::move(without);
        }
      }
      if (!current->springs && forced.springs) {
        // Springs the regression removed come back when the BIC says so.
        ModelStructure trial = *current;
        trial.springs = true;
        hosmid::Estimate warm = best->estimate;
        Summary with = fit(trial, &warm);
        if (bic(with) < bic(*best) - options.min_bic_decrease) {
          *current = trial;
          *best = std::move(with);
        }
      }
    }
  }
  return suggested;
}

}  // namespace

// Forward selection: from the nominal fit (kept at once when its residual is at the
// noise), add in each round the group that lowers the BIC most, while it lowers it by
// at least min_bic_decrease. Nearly collinear groups (kNearlyCollinearGroups: offsets
// and biases, a lag and a delay): when the better of the two beats the other by less
// than min_bic_decrease, the preferred one is kept and the message says they cannot be
// told apart. Last, springs that look zero are removed when the BIC says so.
Summary OutputErrorEstimator::SelectStructure(const DifferentiatedDataset& dataset,
                                              const hosmid::Estimate* start, FitPlan plan) const {
  ModelStructure forced;
  for (const auto& [name, value] : options_.fixed) {
    for (ModelExtension e : kAllModelExtensions) {
      const std::vector<std::string_view> names = ExtensionParameterNames(e);
      if (std::find(names.begin(), names.end(), name) != names.end()) forced.Set(e);
    }
  }
  std::vector<ModelCandidate> candidates;
  // Fits one candidate, records it, returns its Summary.
  auto fit = [&](const ModelStructure& structure, const hosmid::Estimate* from, Effort effort) {
    const auto begin = std::chrono::steady_clock::now();
    Summary s = FitStructure(dataset, from, structure, plan, effort);
    candidates.push_back(CandidateOf(structure, s, begin));
    return s;
  };
  auto at_noise = [&](const Summary& s, double ratio) { return s.IsUsable() && NoiseRatioOf(s) <= ratio; };
  ModelStructure current = forced;
  // ChooseNoiseModel on the current structure's fit, the predictor recorded if chosen.
  auto with_noise_model = [&](Summary output) {
    const auto begin = std::chrono::steady_clock::now();
    Summary s = ChooseNoiseModel(dataset, current, std::move(output), &plan);
    if (plan.noise == NoiseModel::kProcess) candidates.push_back(CandidateOf(current, s, begin));
    return s;
  };
  auto bic = [&](const Summary& s) {
    return s.IsUsable() ? BicOf(s) : std::numeric_limits<double>::infinity();
  };
  const double sample_time_s = dataset.size() > 1 ? (dataset.t.back() - dataset.t.front()) /
                                                        static_cast<double>(dataset.size() - 1)
                                                  : 0.0;
  // The base structure first, without the slow rescues: a record it fits is decided here;
  // its noise model then holds for every candidate.
  Summary best = fit(current, start, Effort::kBase);
  if (!(best.converged() && at_noise(best, options_.nominal_residual_ratio))) {
    best = with_noise_model(std::move(best));
  }
  std::string note;
  bool base_thorough = false;  // the base structure's thorough fit has run
  if (!(best.converged() && at_noise(best, options_.nominal_residual_ratio))) {
    auto candidate = [&](const ModelStructure& structure, const hosmid::Estimate* from) {
      return fit(structure, from, Effort::kCandidate);
    };
    const ModelStructure suggested =
        AdoptSuggestion(dataset, options_, forced, sample_time_s, candidate, bic, &current, &best, &note);
    if (suggested == forced && !at_noise(best, options_.max_residual_to_noise_ratio)) {
      // The regression sees no effect beyond the base structure, whose fit misses the
      // noise: a local minimum (or an effect no group models) — the base's thorough fit
      // (global fallback) before any group is tried from it.
      Summary thorough = fit(current, start, Effort::kFull);
      if (bic(thorough) < bic(best)) best = std::move(thorough);
      base_thorough = true;
    }
  }
  // On a record that cannot support the model (a chattering loop) the rounds would only
  // try structure after structure far from the noise: a fit still that far off ends
  // here (EstimateOne reports it as insufficient data).
  const bool hopeless = !WhyTheRecordCannotSupportTheModel(ToOutputErrorData(dataset)).empty() &&
                        !at_noise(best, kInsufficientDataResidualRatio);
  if (!hopeless && !(best.converged() && at_noise(best, options_.nominal_residual_ratio))) {
    while (true) {
      // Every group not in the structure yet, each fitted added to it.
      std::map<ModelExtension, Summary> tried;
      for (ModelExtension e : kAllModelExtensions) {
        // The gains are identifiable only as gain/h: tried when h or a gain is fixed.
        if (current.Has(e) || (e == ModelExtension::kGain && !GainsIdentifiable(options_.fixed))) continue;
        ModelStructure trial = current;
        trial.Set(e);
        // The first round starts from the extended equation-error regression (the base
        // fit's parameters are biased by the missing effect); later rounds from the
        // current fit (its extensions kept, the new group's at 0), and from the
        // regression when that fails.
        hosmid::Estimate warm = best.estimate;
        const bool use_warm = best.IsUsable() && current != forced;
        Summary s = fit(trial, use_warm ? &warm : nullptr, Effort::kCandidate);
        if (use_warm && !s.IsUsable()) s = fit(trial, nullptr, Effort::kCandidate);
        tried.emplace(e, std::move(s));
      }
      ModelExtension winner = ModelExtension::kOffsets;
      double round_bic = std::numeric_limits<double>::infinity();
      for (const auto& [e, s] : tried) {
        if (bic(s) < round_bic) {
          round_bic = bic(s);
          winner = e;
        }
      }
      if (!(round_bic < bic(best) - options_.min_bic_decrease)) break;
      if (current == forced) {
        // The base fit may have stopped in a local minimum, which would credit the new
        // group with what a better base fit explains: refit the base structure from the
        // winner's parameters (the group dropped) and compare again.
        hosmid::Estimate from = tried.at(winner).estimate;
        from.parameters = WithStructure(from.parameters, current, FitStartDefaults(ToOutputErrorData(dataset)));
        Summary base = fit(current, &from, Effort::kCandidate);
        if (bic(base) < bic(best)) best = std::move(base);
        if (!(round_bic < bic(best) - options_.min_bic_decrease)) break;
      }
      winner = PreferredOfNearlyCollinear(tried, winner, options_.min_bic_decrease, sample_time_s, bic, &note);
      current.Set(winner);
      best = std::move(tried.at(winner));
      if (at_noise(best, options_.nominal_residual_ratio)) break;
    }
  }
  // Springs that the record says are zero: the group removed when the BIC says so.
  if (current.springs && SpringsLookZero(best)) {
    ModelStructure trial = current;
    trial.springs = false;
    hosmid::Estimate warm = best.estimate;
    Summary s = fit(trial, &warm, Effort::kCandidate);
    if (bic(s) < bic(best) - options_.min_bic_decrease) {
      current = trial;
      best = std::move(s);
    }
  }
  // A structure that still misses the noise with coloured residuals: its predictor, if that
  // whitens them (an unmeasured disturbance on top of the effects the rounds found).
  if (plan.noise == NoiseModel::kOutput && current != forced && best.IsUsable() &&
      !at_noise(best, options_.max_residual_to_noise_ratio)) {
    best = with_noise_model(std::move(best));
  }
  // A candidate's fit has a short iteration budget: the chosen one at the noise continues
  // from where it stopped with the whole budget.
  if (best.IsUsable() && best.status == StatusCode::kNotConverged &&
      at_noise(best, options_.max_residual_to_noise_ratio)) {
    hosmid::Estimate warm = best.estimate;
    Summary again = fit(current, &warm, Effort::kContinuation);
    if (bic(again) <= bic(best)) best = std::move(again);
  }
  if (!hopeless && !at_noise(best, options_.max_residual_to_noise_ratio) && !(base_thorough && current == forced)) {
    // The chosen structure still misses the noise: the thorough fit (inertia restarts,
    // global fallback).
    Summary thorough = fit(current, current == forced ? start : nullptr, Effort::kFull);
    if (bic(thorough) <= bic(best) || !best.IsUsable()) best = std::move(thorough);
  }
  if (best.IsUsable() && !at_noise(best, options_.max_residual_to_noise_ratio)) {
    best.status = StatusCode::kNotConverged;
    best.message += fmt::format(
        "; no model structure tried brings the residual to the noise (best: {}, {:.3g} × the angles' noise): {}",
        current.ToString(), NoiseRatioOf(best), WhatTheResidualsPointTo(dataset, best));
  }
  MutableDetails(&best).model_candidates = std::move(candidates);
  best.model_extensions = current.Names();
  best.model_removed = current.Removed();
  if (!note.empty()) best.message += (best.message.empty() ? "" : "; ") + note;
  return best;
}

}  // namespace hosmid
