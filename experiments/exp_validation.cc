// exp_validation: does validation on held-out data rank the estimators the way their true
// parameter errors do? (docs/validation.md)
//
// Per seed and noise level σ ∈ {1e-6, 1e-5} rad (--sigmas): a fitting record of the
// paper gyroscope (docs/conventions.md §4 multisine, --duration s, default 10 s at 3 kHz)
// is identified by every registered estimator (estimators/registry.h: eq9, eq11,
// separated, joint, output-error from separated; experiments/support/pipelines.h) and by
// the paper's pipeline (Euler HOSM, Eqs. 28, 31, 11), and each model is validated
// (estimators/validation.h: only x(t_0) fitted, fit %, residual RMS against the record's
// noise, whiteness and input-correlation tests at an overall 1 %) on a held-out record,
// in two variants:
//   independent  identified on the whole record; validated on an independent record of
//                the same gyroscope: --held-out-duration s (default 5 s) of the same
//                multisine frequencies and amplitudes with phases drawn from the seed,
//                another noise seed;
//   last-30%     identified on the first 70 % of the record; validated on its last 30 %
//                (not from rest: x(t_0) fitted).
// The true parameters are validated too (the noise floor of fit % and the tests'
// false-alarm rate). Beside the validation figures: the relative parameter errors
// |p̂ − p|/|p| (RMS over the seeds) and, for output-error, RMSE / Cramér–Rao bound (at the
// truth, for the fitting record). The ranking question is answered by Spearman's ρ
// between the estimators' mean validation misfit 100 − fit % and their worst relative
// RMS parameter error, and by the fraction of estimator pairs that the per-trial misfit
// orders as the per-trial worst error does.
//
// Pass criterion: in every (σ, variant), the output-error model validates as consistent
// in ≥ 90 % of the seeds (the verdict's false-alarm rate is 1 %) with a mean fit % within
// 0.01 of the true model's on both channels, and output-error has both the smallest
// worst parameter error and the smallest validation misfit of all estimators.
//
// Outputs in --out: results.json, validation.md, summary.csv, trials.csv,
// ranking.{csv,gp,png}.
//
// The study (spec, trial, rows, criteria) is here; the report (tables, plot, JSON) in
// exp_validation_support.cc.

#include "experiments/exp_validation_support.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "core/excitation.h"
#include "core/recording.h"
#include "estimators/registry.h"
#include "estimators/validation.h"
#include "experiments/support/multisine.h"
#include "solvers/cramer_rao_bound.h"
#include "solvers/simulator.h"

namespace hosmid::experiments::validation {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// --- what it studies ------------------------------------------------------------------

// The docs/conventions.md §4 multisine's frequencies and amplitudes with phases uniform in
// [0, 2π) from `seed`, faded in over 0.5 s: another record of the same kind. (Its own fade
// and sum, not exp_excitation_design's RandomPhaseMultisine: the two differ in the last bits.)
TorqueProfile MultisineWithPhases(const std::vector<double>& t, std::uint64_t seed) {
  std::mt19937_64 generator(seed);
  std::uniform_real_distribution<double> uniform(0.0, kTwoPi);
  double phase[2][3];
  for (auto& channel : phase) {
    for (double& p : channel) p = uniform(generator);
  }
  TorqueProfile u;
  u.t = t;
  u.tau1.assign(t.size(), 0.0);
  u.tau2.assign(t.size(), 0.0);
  for (std::size_t k = 0; k < t.size(); ++k) {
    const double s = t[k] - t.front();
    const double fade = s >= 0.5 ? 1.0 : 0.5 * (1.0 - std::cos(kTwoPi * s));
    for (int i = 0; i < 3; ++i) {
      u.tau1[k] += fade * kMultisineAmplitude[i] * std::sin(kTwoPi * kMultisineFrequency[0][i] * s + phase[0][i]);
      u.tau2[k] += fade * kMultisineAmplitude[i] * std::sin(kTwoPi * kMultisineFrequency[1][i] * s + phase[1][i]);
    }
  }
  return u;
}

// One registered estimator's pipeline (an estimator that refines a start starts from
// separated).
Pipeline PipelineFor(const std::string& name) {
  if (RefinesStart(name)) return OutputErrorPipeline("separated");
  Pipeline p = SeparatedPipeline();
  p.key = name;
  p.label = name + " (Taylor HOSM)";
  p.estimator = name;
  return p;
}

// The paper's pipeline, every registered estimator (those that refine a start last, after
// separated, which they start from).
std::vector<Pipeline> Pipelines() {
  std::vector<Pipeline> pipelines{PaperPipeline()};
  std::vector<std::string> names = KnownEstimatorNames();
  std::stable_partition(names.begin(), names.end(), [](const std::string& n) { return !RefinesStart(n); });
  for (const std::string& name : names) pipelines.push_back(PipelineFor(name));
  return pipelines;
}

Outcome ValidateOn(const Parameters& model, const Recording& held_out) {
  Outcome o;
  std::string why;
  if (!model.IsValid(&why)) {
    o.status = "invalid parameters";
    return o;
  }
  Validation v;
  try {
    v = ValidateModel(model, std::nullopt, held_out);
  } catch (const std::exception& e) {
    o.status = e.what();
    return o;
  }
  if (!v.status.succeeded()) {
    o.status = v.message;
    return o;
  }
  o.validated = true;
  o.status = "validated";
  o.fit_theta = v.theta.fit_percent;
  o.fit_psi = v.psi.fit_percent;
  o.rms_to_noise = std::max(v.theta.residual_rms_rad / v.theta.noise_sigma_rad,
                            v.psi.residual_rms_rad / v.psi.noise_sigma_rad);
  o.white = v.tests.theta.whiteness.passed && v.tests.psi.whiteness.passed;
  o.uncorrelated = v.tests.theta.input_correlation.passed && v.tests.psi.input_correlation.passed;
  o.consistent = v.consistent;
  return o;
}

// One trial: the seed's fitting record and held-out records; per variant every pipeline's
// model and the truth validated.
SeedOutcomes ValidateSeed(const Context& context, const Spec& spec, const GridPoint& point) {
  const Parameters& truth = context.truth;
  const std::size_t models = context.pipelines.size() + 1;
  const Recording record = AddNoise(context.clean.recording, point.sigma_rad, point.seed);
  // Held-out records: independent (new phases, new noise), and the last 30 %.
  SimulationOptions so;
  so.noise_sigma_rad = point.sigma_rad;
  so.seed = 1000003 + point.seed;
  const Recording independent =
      Simulate(truth, MultisineWithPhases(UniformTimeGrid(spec.held_out_s, spec.rate_hz), 7000 + point.seed), so)
          .recording;
  const std::size_t n = context.clean.recording.size();
  const Recording fitting[2] = {record, SliceRecording(record, 0, context.split)};
  const Recording held_out[2] = {independent, SliceRecording(record, context.split, n)};
  SeedOutcomes outcomes;
  for (int variant = 0; variant < 2; ++variant) {
    const std::vector<PipelineRun> runs =
        RunPipelines(context.pipelines, fitting[variant], truth, ExperimentOutputErrorOptions(false));
    std::vector<Outcome>& out = outcomes[static_cast<std::size_t>(variant)];
    out.resize(models);
    for (std::size_t m = 0; m + 1 < models; ++m) {
      const PipelineRun& r = runs[m];
      if (!r.usable) {
        out[m].status = fmt::format("{}: {}", ToString(r.summary.status), r.summary.message);
        continue;
      }
      out[m] = ValidateOn(r.summary.estimate.parameters, held_out[variant]);
      out[m].relative_error = r.relative_error;
      out[m].error = ToVector(r.summary.estimate.parameters) - ToVector(truth);
    }
    out[models - 1] = ValidateOn(truth, held_out[variant]);
    out[models - 1].relative_error = ParameterVector::Zero();
    out[models - 1].error = ParameterVector::Zero();
    out[models - 1].status = "truth";
  }
  return outcomes;
}

// σ × --seeds, each seed one trial.
GridStudy<SeedOutcomes> Study(const CommonOptions& common, const Spec& spec, const Context& context) {
  Grid grid;
  grid.noise = {spec.sigmas, common.seeds, true};
  return {"seeds", "seeds validated", grid,
          [&context, &spec](const GridPoint& p) { return ValidateSeed(context, spec, p); },
          SeedOutcomesToJson, SeedOutcomesFromJson};
}

// --- rows -----------------------------------------------------------------------------

// One (σ, variant, model) over the seeds of σ.
Cell MakeCell(const StudyResults<SeedOutcomes>& results, const std::vector<std::size_t>& trials,
              int variant, std::size_t m, const Context& context, double sigma) {
  const ParameterVector truth = ToVector(context.truth);
  Cell c;
  double fit_theta = 0, fit_psi = 0, rms = 0, white = 0, uncorrelated = 0, consistent = 0;
  ErrorMoments moments;
  for (std::size_t i : trials) {
    ++c.trials;
    const Outcome& o = results.results[i][static_cast<std::size_t>(variant)][m];
    consistent += o.consistent ? 1 : 0;
    if (o.relative_error.allFinite()) moments.Add(o.error);
    if (!o.validated) continue;
    ++c.validated;
    fit_theta += o.fit_theta;
    fit_psi += o.fit_psi;
    rms += o.rms_to_noise;
    white += o.white ? 1 : 0;
    uncorrelated += o.uncorrelated ? 1 : 0;
  }
  // Fractions over all trials (a model not validated fails every test).
  c.consistent = consistent / c.trials;
  c.white = white / c.trials;
  c.uncorrelated = uncorrelated / c.trials;
  if (c.validated > 0) {
    c.fit_theta = fit_theta / c.validated;
    c.fit_psi = fit_psi / c.validated;
    c.rms_to_noise = rms / c.validated;
    c.misfit = 100.0 - 0.5 * (c.fit_theta + c.fit_psi);
  }
  if (moments.count > 0) {
    const ParameterVector rmse = moments.Rms();
    c.relative_rmse = rmse.cwiseQuotient(truth.cwiseAbs());
    c.efficiency = rmse.cwiseQuotient(sigma * context.crlb_unit[variant]);
  }
  return c;
}

// Spearman's ρ of two samples (average ranks for ties; infinities rank last).
double Spearman(const std::vector<double>& a, const std::vector<double>& b) {
  auto ranks = [](const std::vector<double>& x) {
    std::vector<std::size_t> order(x.size());
    for (std::size_t i = 0; i < x.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](std::size_t i, std::size_t j) { return x[i] < x[j]; });
    std::vector<double> r(x.size());
    for (std::size_t i = 0; i < order.size();) {
      std::size_t j = i;
      while (j + 1 < order.size() && x[order[j + 1]] == x[order[i]]) ++j;
      for (std::size_t k = i; k <= j; ++k) r[order[k]] = 0.5 * static_cast<double>(i + j);
      i = j + 1;
    }
    return r;
  };
  const std::vector<double> ra = ranks(a), rb = ranks(b);
  const double n = static_cast<double>(a.size());
  const double mean = 0.5 * (n - 1.0);
  double sab = 0.0, saa = 0.0, sbb = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    sab += (ra[i] - mean) * (rb[i] - mean);
    saa += (ra[i] - mean) * (ra[i] - mean);
    sbb += (rb[i] - mean) * (rb[i] - mean);
  }
  return saa > 0.0 && sbb > 0.0 ? sab / std::sqrt(saa * sbb) : std::nan("");
}

// The ranking: Spearman ρ over the pipelines (not the truth) between the mean misfit and
// the worst relative RMSE; and per trial, the fraction of pipeline pairs ordered alike by
// misfit and worst relative error (pairs with a model not validated count as the misfit
// ordering it last).
void Rank(const StudyResults<SeedOutcomes>& results, const std::vector<std::size_t>& trials,
          std::size_t pipelines, Row* row) {
  std::vector<double> misfit, error;
  for (std::size_t m = 0; m < pipelines; ++m) {
    misfit.push_back(row->RankedMisfit(m));
    error.push_back(row->cells[m].worst_relative_rmse());
  }
  row->rho = Spearman(misfit, error);
  int agree = 0, pairs = 0;
  for (std::size_t i : trials) {
    const std::vector<Outcome>& o = results.results[i][static_cast<std::size_t>(row->variant)];
    for (std::size_t a = 0; a < pipelines; ++a) {
      for (std::size_t b = a + 1; b < pipelines; ++b) {
        const double ma = o[a].validated ? o[a].misfit() : std::numeric_limits<double>::infinity();
        const double mb = o[b].validated ? o[b].misfit() : std::numeric_limits<double>::infinity();
        const double ea = o[a].worst_relative_error(), eb = o[b].worst_relative_error();
        if (ma == mb || ea == eb) continue;
        ++pairs;
        agree += (ma < mb) == (ea < eb) ? 1 : 0;
      }
    }
  }
  row->concordance = pairs > 0 ? static_cast<double>(agree) / pairs : std::nan("");
}

std::vector<Row> Rows(const StudyResults<SeedOutcomes>& results, const Context& context) {
  const std::size_t models = context.pipelines.size() + 1;
  std::vector<Row> rows;
  for (std::size_t s = 0; s < context.sigmas.size(); ++s) {
    const std::vector<std::size_t> trials = results.Cell({}, s);
    for (int variant = 0; variant < 2; ++variant) {
      Row row;
      row.sigma_index = s;
      row.sigma = context.sigmas[s];
      row.variant = variant;
      for (std::size_t m = 0; m < models; ++m) {
        row.cells.push_back(MakeCell(results, trials, variant, m, context, row.sigma));
      }
      Rank(results, trials, context.pipelines.size(), &row);
      rows.push_back(std::move(row));
    }
  }
  return rows;
}

// --- criteria: per (σ, variant), output-error (the last pipeline) against the truth and
// against every other pipeline ----------------------------------------------------------

std::vector<Criterion<std::vector<Row>>> Criteria(const Context& context) {
  const std::size_t oe = context.pipelines.size() - 1, truth = context.pipelines.size();
  std::vector<Criterion<std::vector<Row>>> criteria;
  for (std::size_t r = 0; r < 2 * context.sigmas.size(); ++r) {
    const std::string where =
        fmt::format("σ = {:g}, {}", context.sigmas[r / 2], kVariants[r % 2]);
    criteria.push_back({fmt::format("output-error consistent in ≥ 90 % of the seeds ({})", where),
                        [r, oe](const std::vector<Row>& rows) {
                          const Cell& c = rows[r].cells[oe];
                          return Measured{c.consistent >= 0.9, Fraction(c.consistent)};
                        }});
    criteria.push_back(
        {fmt::format("output-error mean fit % within 0.01 of the true model's ({})", where),
         [r, oe, truth](const std::vector<Row>& rows) {
           const Cell& c = rows[r].cells[oe];
           const Cell& t = rows[r].cells[truth];
           const double gap = std::max(std::abs(c.fit_theta - t.fit_theta), std::abs(c.fit_psi - t.fit_psi));
           return Measured{gap <= 0.01, fmt::format("θ {} vs {}, ψ {} vs {}", Fit(c.fit_theta), Fit(t.fit_theta),
                                                    Fit(c.fit_psi), Fit(t.fit_psi))};
         }});
    criteria.push_back(
        {fmt::format("output-error has the smallest worst error and the smallest misfit ({})", where),
         [r, oe](const std::vector<Row>& rows) {
           const std::vector<Cell>& row = rows[r].cells;
           const Cell& c = row[oe];
           bool best_error = true, best_misfit = true;
           for (std::size_t m = 0; m <= oe; ++m) {
             if (m == oe) continue;
             best_error = best_error && c.worst_relative_rmse() < row[m].worst_relative_rmse();
             best_misfit = best_misfit && (!(row[m].misfit <= c.misfit) || row[m].validated < row[m].trials);
           }
           return Measured{best_error && best_misfit && c.validated == c.trials,
                           fmt::format("worst error {}, misfit {}", FormatPercent(c.worst_relative_rmse()),
                                       FormatNumber(c.misfit))};
         }});
  }
  return criteria;
}

// The study's fixed data: the truth, the fitting record, the split, the pipelines, the
// bounds of both variants' fitting records at σ = 1 rad.
Context MakeContext(const Spec& spec) {
  Context context;
  context.truth = Parameters::Paper();
  const TorqueProfile u = MultisineExcitation(UniformTimeGrid(spec.duration_s, spec.rate_hz));
  context.clean = SimulateTruth(context.truth, u);
  const std::size_t n = context.clean.recording.size();
  context.split = static_cast<std::size_t>(std::llround(kFitFraction * static_cast<double>(n - 1)));
  context.pipelines = Pipelines();
  for (const Pipeline& p : context.pipelines) context.keys.push_back(p.key);
  context.keys.emplace_back("truth");
  context.sigmas = spec.sigmas;
  // The bound at σ = 1 rad for each variant's fitting record (all of it; its first 70 %).
  context.crlb_unit[0] = CramerRaoBound(context.truth, u, State4d::Zero(), 1.0).standard_deviations;
  TorqueProfile first = u;
  first.t.resize(context.split);
  first.tau1.resize(context.split);
  first.tau2.resize(context.split);
  context.crlb_unit[1] = CramerRaoBound(context.truth, first, State4d::Zero(), 1.0).standard_deviations;
  return context;
}

Report Run(const CommonOptions& common, const Spec& spec) {
  const Context context = MakeContext(spec);
  const StudyResults<SeedOutcomes> results = RunStudy(common, Study(common, spec, context));
  const std::vector<Row> rows = Rows(results, context);
  Report report{Json(common, spec, context, rows), Evaluate(Criteria(context), rows), ""};
  report.markdown = WriteReport(common, spec, context, results, rows, report.verdict);
  return report;
}

}  // namespace

void Spec::AddOptions(CLI::App* app) {
  app->add_option("--duration", duration_s, "fitting record length, s")->capture_default_str();
  app->add_option("--held-out-duration", held_out_s, "independent held-out record length, s")
      ->capture_default_str();
  app->add_option("--rate", rate_hz, "sample rate, Hz")->capture_default_str();
  app->add_option("--sigmas", sigmas, "noise levels 1σ, rad")->capture_default_str();
}

void Spec::Quick(CommonOptions* common) {
  duration_s = 6.0;
  held_out_s = 2.0;
  common->seeds = 1;
}

void Spec::Validate() const {
  ValidateSigmas("--sigmas", sigmas, true);
  if (!(duration_s * kFitFraction > kSkipSeconds + 1.0)) {
    throw std::invalid_argument(fmt::format("--duration must exceed {:g} s", (kSkipSeconds + 1.0) / kFitFraction));
  }
  if (!(held_out_s >= 1.0)) throw std::invalid_argument("--held-out-duration must be at least 1 s");
  if (sigmas.empty() || sigmas.size() > 8) throw std::invalid_argument("--sigmas: one to eight noise levels");
}

}  // namespace hosmid::experiments::validation

int main(int argc, char** argv) {
  using namespace hosmid::experiments;
  return RunExperiment<validation::Spec>(
      argc, argv,
      {"exp_validation", "Held-out validation of every estimator's model beside its true parameter errors", 20},
      validation::Run);
}
