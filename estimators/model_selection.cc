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
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "core/model_structure.h"
#include "core/parallel.h"
#include "estimators/output_error.h"
#include "estimators/residual_diagnostics.h"
#include "estimators/structure_screening.h"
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

// Seconds since `begin`.
double SecondsSince(std::chrono::steady_clock::time_point begin) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
}

// A candidate's record; wall_time_s: its fit's.
ModelCandidate CandidateOf(const ModelStructure& structure, const Summary& s, double wall_time_s) {
  ModelCandidate c;
  c.wall_time_s = wall_time_s;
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
    s.message += "; the residuals point to " + WhatTheResidualsPointTo(DiagnoseResiduals(dataset, s.estimate));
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
    // One spring-free gimbal suffices: its angle has no restoring torque (a zero mode).
    marginally_stable = HasNoSprings(given, options_.fixed) ||
                        (options_.model == "auto" && !SpringsHoldBothGimbals(dataset, given, options_.fixed));
    // Springs or not, a regression start that drifts off in one piece but not in segments.
    const double v_s = options_.friction_velocity > 0.0 ? options_.friction_velocity
                                                        : Parameters::kDefaultFrictionVelocity;
    if (!marginally_stable) marginally_stable = OneShootingIntervalDrifts(dataset, given, options_.fixed, v_s);
  }
  return SegmentLength(options_.segments, marginally_stable, Duration(dataset));
}

namespace {

// Appends `text` to the note (once).
void AddNote(std::string* note, const std::string& text) {
  if (note->find(text) != std::string::npos) return;
  *note += (note->empty() ? "" : "; ") + text;
}

// The other group of each nearly collinear pair (kNearlyCollinearGroups) in place of the
// one the structure has, where the BIC says so; the preferred one kept when they cannot be
// told apart (the note says so). `warm`: the swapped fit starts from *best's estimate moved
// to the point that mimics it (EquivalentStart), else from the extended regression (`fit`:
// a candidate's fit); a structure in `tried` is not fitted again.
template <typename Fit, typename Bic>
void SwapNearlyCollinear(const DifferentiatedDataset& dataset, const OutputErrorEstimator::Options& options,
                         const ModelStructure& forced, double sample_time_s, bool warm,
                         const std::vector<ModelCandidate>& tried, const Fit& fit, const Bic& bic,
                         ModelStructure* current, Summary* best, std::string* note) {
  for (const auto& pair : kNearlyCollinearGroups) {
    for (const auto& [has, swap] : {pair, std::pair{pair.second, pair.first}}) {
      if (!current->Has(has) || current->Has(swap) || forced.Has(has)) continue;
      ModelStructure trial = *current;
      trial.Set(has, false);
      trial.Set(swap);
      // Compared already (a round fitted both of the pair on this structure).
      const std::string name = trial.ToString();
      if (std::any_of(tried.begin(), tried.end(), [&](const ModelCandidate& c) { return c.structure == name; })) {
        break;
      }
      std::optional<hosmid::Estimate> from;
      if (warm && best->IsUsable()) {
        from = EquivalentStart(best->estimate, has, swap, trial, FitStartDefaults(ToOutputErrorData(dataset)));
      }
      Summary swapped = fit(trial, from ? &*from : nullptr);
      const Summary* delay_fit = has == ModelExtension::kDelay ? best : swap == ModelExtension::kDelay ? &swapped
                                                                                                     : nullptr;
      const ModelExtension preferred = PreferredFirst(pair, delay_fit, sample_time_s).first;
      const double a = bic(swapped), b = bic(*best);
      if (std::abs(a - b) < options.min_bic_decrease && swapped.IsUsable() && best->IsUsable()) {
        AddNote(note, CannotTellApart(preferred, preferred == swap ? a : b, preferred == swap ? b : a));
      }
      const double margin = swap == preferred ? options.min_bic_decrease : -options.min_bic_decrease;
      if (a < b + margin) {
        *current = trial;
        *best = std::move(swapped);
      }
      break;
    }
  }
}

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

// `structure` without group e, fitted warm from `from` (the fit's start drops e's parameters
// and moves the states with the offsets it drops).
template <typename Fit>
std::pair<ModelStructure, Summary> FitWithout(const Fit& fit, const ModelStructure& structure, const Summary& from,
                                              ModelExtension e) {
  ModelStructure trial = structure;
  trial.Set(e, false);
  hosmid::Estimate warm = from.estimate;
  Summary without = fit(trial, &warm);
  return {trial, std::move(without)};
}

// A fit at the noise that is ill-conditioned: a group of its structure carries no
// information (a saturation limit above every command, a lag at its bound 0). The
// structure without each group in turn, warm from that fit; the best usable one by BIC
// replaces *structure and *s (unchanged when none is usable).
template <typename Fit, typename Bic>
void WithoutAnUninformedGroup(const ModelStructure& forced, const Fit& fit, const Bic& bic, ModelStructure* structure,
                              Summary* s) {
  std::optional<std::pair<ModelStructure, Summary>> chosen;
  for (ModelExtension e : kAllModelExtensions) {
    if (!structure->Has(e) || forced.Has(e)) continue;
    auto [trial, without] = FitWithout(fit, *structure, *s, e);
    if (without.IsUsable() && (!chosen || bic(without) < bic(chosen->second))) {
      chosen.emplace(trial, std::move(without));
    }
  }
  if (!chosen) return;
  *structure = chosen->first;
  *s = std::move(chosen->second);
}

// Springs that the record says are zero (SpringsLookZero): the group removed when the BIC
// says so.
template <typename Fit, typename Bic>
void WithoutZeroSprings(const Fit& fit, const Bic& bic, double min_bic_decrease, ModelStructure* current,
                        Summary* best) {
  if (!current->springs || !SpringsLookZero(*best)) return;
  ModelStructure trial = *current;
  trial.springs = false;
  hosmid::Estimate warm = best->estimate;
  Summary s = fit(trial, &warm);
  if (bic(s) < bic(*best) - min_bic_decrease) {
    *current = trial;
    *best = std::move(s);
  }
}

// Step 6b of the selection (docs/output_error.md, "Model structure"): a chosen fit not at
// the noise was reached through warm starts, each from a fit biased by what its structure
// lacked, and may sit in such a basin (a saturated 1 kHz record behind a 0.09° encoder:
// 1.44 × the noise, Jz 2.7 × off; its structure from its own regression 1.00 ×). A gain and
// a saturation need each other, and a warm start scans a limit with the gain that made up
// for it: where only one of the two is in, the other is added. The structure is fitted
// from its extended regression (`fit`: base effort, no start) where near the noise (within
// options.max_residual_to_noise_ratio) or with the other added, and kept where the BIC
// says so. With the other added, the groups that may have stood in for it are dropped in a
// second fit (the forced ones, the gain, the saturation and a delay or lag of the structure
// kept): a bias and a friction had come in
// before the saturation on a 1 kHz record behind a 0.09° encoder, and with them its
// regression's start stops at 2.1 × the noise. The lowest BIC of the fits is kept. Nothing
// unless `may` (a record that can support the model, a structure beyond `forced`), or
// where *best is at the noise (options.nominal_residual_ratio) or not usable.
template <typename Fit, typename Bic>
void FromTheRegressionAgain(const Fit& fit, const Bic& bic, const OutputErrorEstimator::Options& options,
                            const ModelStructure& forced, bool may, ModelStructure* current, Summary* best) {
  // Beyond kInsufficientDataResidualRatio the record lacks more than one group (the Quanser
  // logs: 18–42 ×), and these fits would only cost.
  if (!may || !best->IsUsable() || NoiseRatioOf(*best) <= options.nominal_residual_ratio ||
      NoiseRatioOf(*best) > kInsufficientDataResidualRatio) {
    return;
  }
  const bool near_noise = NoiseRatioOf(*best) <= options.max_residual_to_noise_ratio;
  ModelStructure trial = *current;
  const std::vector<ModelExtension> addable = AddableGroups(*current, options.fixed);
  for (const auto& [have, other] : {std::pair{ModelExtension::kGain, ModelExtension::kSaturation},
                                    std::pair{ModelExtension::kSaturation, ModelExtension::kGain}}) {
    if (current->Has(have) && std::find(addable.begin(), addable.end(), other) != addable.end()) trial.Set(other);
  }
  if (trial == *current && !near_noise) return;
  std::vector<ModelStructure> trials = {trial};
  if (trial != *current) {
    ModelStructure actuator = forced;
    actuator.springs = current->springs;
    for (ModelExtension e : {ModelExtension::kGain, ModelExtension::kSaturation, ModelExtension::kDelay,
                             ModelExtension::kLag}) {
      if (trial.Has(e)) actuator.Set(e);
    }
    if (actuator != trial) trials.push_back(actuator);
  }
  for (const ModelStructure& t : trials) {
    Summary s = fit(t);
    if (bic(s) < bic(*best) - options.min_bic_decrease) {
      *current = t;
      *best = std::move(s);
    }
  }
}

template <typename Fit, typename Bic>
ModelStructure AdoptSuggestion(const DifferentiatedDataset& dataset, const OutputErrorEstimator::Options& options,
                     const ModelStructure& forced, double sample_time_s, const std::vector<ModelCandidate>& tried,
                     const Fit& fit, const Bic& bic, ModelStructure* current, Summary* best, std::string* note) {
  const ModelStructure suggested = EquationErrorSuggestion(dataset, *current, options.fixed);
  const auto changes = [](const ModelStructure& s) { return s.Names().size() + (s.springs ? 0 : 1); };
  if (changes(suggested) >= changes(*current) + 2) {
    Summary s = fit(suggested, nullptr);
    ModelStructure adopted = suggested;
    if (s.status == StatusCode::kIllConditioned && NoiseRatioOf(s) <= options.max_residual_to_noise_ratio) {
      WithoutAnUninformedGroup(forced, fit, bic, &adopted, &s);
    }
    // Adopted when it fits markedly better: at the noise, or at most half the misfit of
    // the structure it replaces (coloured residuals — a vibration, a disturbance — lower
    // the BIC of any extra group without bringing the fit nearer the noise).
    const double ratio = NoiseRatioOf(s), before = best->IsUsable() ? NoiseRatioOf(*best) : kInfinity;
    const bool markedly = s.IsUsable() && std::isfinite(ratio) && (ratio <= options.max_residual_to_noise_ratio ||
                                           !(ratio > kSuggestionMisfitShare * before));
    if (markedly && bic(s) < bic(*best) - options.min_bic_decrease) {
      *current = adopted;
      *best = std::move(s);
      // The regression sees a delay as a lag and offsets as biases: the other of each
      // nearly collinear pair replaces the suggested one where the BIC says so.
      SwapNearlyCollinear(dataset, options, forced, sample_time_s, false, tried, fit, bic, current, best, note);
      for (ModelExtension e : kAllModelExtensions) {
        if (!current->Has(e) || forced.Has(e)) continue;
        auto [trial, without] = FitWithout(fit, *current, *best, e);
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

std::vector<std::pair<Summary, double>> OutputErrorEstimator::FitEachAdded(
    const DifferentiatedDataset& dataset, const Summary& best, const ModelStructure& current, bool warm,
    const std::vector<ModelExtension>& groups, const FitPlan& plan) const {
  std::vector<std::pair<Summary, double>> fitted(groups.size());
  ParallelFor(groups.size(), [&](std::size_t i) {
    const auto begin = std::chrono::steady_clock::now();
    ModelStructure trial = current;
    trial.Set(groups[i]);
    // Where the first start fails, the other (not where the fit is ill-conditioned: the
    // group is then collinear with the structure, whatever the start).
    hosmid::Estimate from = best.estimate;
    Summary s = FitStructure(dataset, warm ? &from : nullptr, trial, plan, Effort::kCandidate);
    if (!s.IsUsable() && s.status != StatusCode::kIllConditioned && best.IsUsable()) {
      s = FitStructure(dataset, warm ? nullptr : &from, trial, plan, Effort::kCandidate);
    }
    fitted[i] = {std::move(s), SecondsSince(begin)};
  });
  return fitted;
}


// Forward selection: from the nominal fit (kept at once when its residual is at the
// noise), add in each round the group that lowers the BIC most, while it lowers it by
// at least min_bic_decrease. Nearly collinear groups (kNearlyCollinearGroups: offsets
// and biases, a lag and a delay): when the better of the two beats the other by less
// than min_bic_decrease, the preferred one is kept and the message says they cannot be
// told apart. Last, springs that look zero are removed when the BIC says so.
Summary OutputErrorEstimator::SelectStructure(const DifferentiatedDataset& dataset,
                                              const hosmid::Estimate* start, FitPlan plan) const {
  const ModelStructure forced = GroupsOfFixedParameters(options_.fixed);
  std::vector<ModelCandidate> candidates;
  // Fits one candidate, records it, returns its Summary.
  auto fit = [&](const ModelStructure& structure, const hosmid::Estimate* from, Effort effort) {
    const auto begin = std::chrono::steady_clock::now();
    Summary s = FitStructure(dataset, from, structure, plan, effort);
    candidates.push_back(CandidateOf(structure, s, SecondsSince(begin)));
    return s;
  };
  auto candidate = [&](const ModelStructure& structure, const hosmid::Estimate* from) {
    return fit(structure, from, Effort::kCandidate);
  };
  auto at_noise = [&](const Summary& s, double ratio) { return s.IsUsable() && NoiseRatioOf(s) <= ratio; };
  // Converged at the noise with no torque left in the residuals (a 1-sample delay at 2 kHz
  // under 1e-5 rad: 0.89 × the noise, input correlation 97). The rounds still end at the
  // noise: a quantized record's true structure may fail that test too (bench-top: 6.7).
  auto settled = [&](const Summary& s) {
    if (!(s.converged() && at_noise(s, options_.nominal_residual_ratio))) return false;
    const ResidualDiagnostics d = DiagnoseResiduals(dataset, s.estimate);
    return !d.available || (d.theta.input_correlation.passed && d.psi.input_correlation.passed);
  };
  ModelStructure current = forced;
  // ChooseNoiseModel on the current structure's fit, the predictor recorded if chosen.
  auto with_noise_model = [&](Summary output) {
    const auto begin = std::chrono::steady_clock::now();
    Summary s = ChooseNoiseModel(dataset, current, std::move(output), &plan);
    if (plan.noise == NoiseModel::kProcess) candidates.push_back(CandidateOf(current, s, SecondsSince(begin)));
    return s;
  };
  auto bic = [&](const Summary& s) { return s.IsUsable() ? BicOf(s) : std::numeric_limits<double>::infinity(); };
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
  std::optional<std::vector<ModelExtension>> first_round;  // PromisingGroups at the base fit
  if (!settled(best)) {
    const ModelStructure suggested =
        AdoptSuggestion(dataset, options_, forced, sample_time_s, candidates, candidate, bic, &current, &best, &note);
    if (suggested == forced && !at_noise(best, options_.max_residual_to_noise_ratio)) {
      first_round = PromisingGroups(dataset, best, current, AddableGroups(current, options_.fixed), plan, options_);
    }
    if (first_round && first_round->empty()) {
      // Neither the regression nor the score test sees an effect beyond the base
      // structure, whose fit misses the noise: a local minimum (or an effect no group
      // models) — the base's thorough fit (global fallback) before any group is tried.
      Summary thorough = fit(current, start, Effort::kFull);
      if (bic(thorough) < bic(best)) best = std::move(thorough);
      base_thorough = true;
      first_round.reset();
    }
  }
  // On a record that cannot support the model (a chattering loop) the rounds would only
  // try structure after structure far from the noise: a fit still that far off ends
  // here (EstimateOne reports it as insufficient data).
  const bool hopeless = !WhyTheRecordCannotSupportTheModel(ToOutputErrorData(dataset)).empty() &&
                        !at_noise(best, kInsufficientDataResidualRatio);
  if (!hopeless && !settled(best)) {
    while (true) {
      // The groups the score test finds promising (PromisingGroups; asked above for the
      // base fit), each fitted added to the structure, side by side on the cores.
      const std::vector<ModelExtension> groups =
          first_round ? *std::exchange(first_round, std::nullopt)
                      : PromisingGroups(dataset, best, current, AddableGroups(current, options_.fixed), plan, options_);
      if (groups.empty()) break;
      // The first round starts from the extended regression (the base fit's parameters are
      // biased by the missing effect); later rounds from the current fit.
      std::vector<std::pair<Summary, double>> fitted =
          FitEachAdded(dataset, best, current, best.IsUsable() && current != forced, groups, plan);
      std::map<ModelExtension, Summary> tried;
      for (std::size_t i = 0; i < groups.size(); ++i) {
        ModelStructure trial = current;
        trial.Set(groups[i]);
        candidates.push_back(CandidateOf(trial, fitted[i].first, fitted[i].second));
        tried.emplace(groups[i], std::move(fitted[i].first));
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
  // Forward selection adds one group at a time to a structure that lacks the others, so a
  // nearly collinear pair (offsets or biases, a delay or a lag) is decided on a poorer fit
  // than the final one: each decided again there.
  if (!hopeless && current != forced && best.IsUsable()) {
    SwapNearlyCollinear(dataset, options_, forced, sample_time_s, true, candidates, candidate, bic, &current, &best, &note);
  }
  WithoutZeroSprings(candidate, bic, options_.min_bic_decrease, &current, &best);
  // A structure that still misses the noise with coloured residuals: its predictor, if that
  // whitens them (an unmeasured disturbance on top of the effects the rounds found).
  if (plan.noise == NoiseModel::kOutput && current != forced && best.IsUsable() &&
      !at_noise(best, options_.max_residual_to_noise_ratio)) {
    best = with_noise_model(std::move(best));
  }
  FromTheRegressionAgain([&](const ModelStructure& st) { return fit(st, nullptr, Effort::kBase); }, bic, options_,
                         forced, !hopeless && current != forced, &current, &best);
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
        current.ToString(), NoiseRatioOf(best), WhatTheResidualsPointTo(DiagnoseResiduals(dataset, best.estimate)));
  }
  MutableDetails(&best).model_candidates = std::move(candidates);
  best.model_extensions = current.Names();
  best.model_removed = current.Removed();
  if (!note.empty()) best.message += (best.message.empty() ? "" : "; ") + note;
  return best;
}

}  // namespace hosmid
