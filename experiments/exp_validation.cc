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

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/excitation.h"
#include "core/parameters.h"
#include "estimators/registry.h"
#include "estimators/validation.h"
#include "experiments/support/experiment.h"
#include "experiments/support/trials.h"
#include "experiments/support/pipelines.h"
#include "experiments/support/plots.h"
#include "solvers/cramer_rao_bound.h"
#include "solvers/simulator.h"

namespace hosmid::experiments {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
// Fraction of the fitting record the last-30% variant identifies on.
constexpr double kFitFraction = 0.7;
constexpr const char* kVariants[2] = {"independent", "last-30%"};

// The docs/conventions.md §4 multisine's frequencies and amplitudes with phases uniform in
// [0, 2π) from `seed`, faded in over 0.5 s: another record of the same kind.
TorqueProfile MultisineWithPhases(const std::vector<double>& t, std::uint64_t seed) {
  static constexpr double kAmplitude[3] = {5e-3, 3e-3, 2e-3};
  static constexpr double kFrequency[2][3] = {{0.31, 1.13, 2.71}, {0.23, 1.57, 2.93}};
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
      u.tau1[k] += fade * kAmplitude[i] * std::sin(kTwoPi * kFrequency[0][i] * s + phase[0][i]);
      u.tau2[k] += fade * kAmplitude[i] * std::sin(kTwoPi * kFrequency[1][i] * s + phase[1][i]);
    }
  }
  return u;
}

// Rows [begin, end) of a recording.
Recording Slice(const Recording& r, std::size_t begin, std::size_t end) {
  auto cut = [&](const std::vector<double>& v) {
    return std::vector<double>(v.begin() + static_cast<std::ptrdiff_t>(begin),
                               v.begin() + static_cast<std::ptrdiff_t>(end));
  };
  Recording s;
  s.t = cut(r.t);
  s.theta = cut(r.theta);
  s.psi = cut(r.psi);
  s.tau1 = cut(r.tau1);
  s.tau2 = cut(r.tau2);
  return s;
}

// One registered estimator's pipeline (the output-error fit starts from separated).
Pipeline PipelineFor(const std::string& name) {
  if (name == "output-error") return OutputErrorPipeline("separated");
  Pipeline p = SeparatedPipeline();
  p.key = name;
  p.label = name + " (Taylor HOSM)";
  p.estimator = name;
  return p;
}

// The paper's pipeline, every registered estimator (separated before output-error, which
// starts from it).
std::vector<Pipeline> Pipelines() {
  std::vector<Pipeline> pipelines{PaperPipeline()};
  std::vector<std::string> names = KnownEstimatorNames();
  std::stable_partition(names.begin(), names.end(), [](const std::string& n) { return n != "output-error"; });
  for (const std::string& name : names) pipelines.push_back(PipelineFor(name));
  return pipelines;
}

// One model validated on one held-out record.
struct Outcome {
  bool validated = false;  // a usable estimate with valid parameters, simulated
  std::string status;      // the estimator's status, or why not validated
  double fit_theta = std::nan(""), fit_psi = std::nan("");
  double rms_to_noise = std::nan("");  // max over channels of residual RMS / σ̂
  bool white = false, uncorrelated = false, consistent = false;
  ParameterVector relative_error = ParameterVector::Constant(std::nan(""));
  ParameterVector error = ParameterVector::Constant(std::nan(""));  // p̂ − p
  double misfit() const { return 100.0 - 0.5 * (fit_theta + fit_psi); }
  double worst_relative_error() const {
    return relative_error.allFinite() ? relative_error.maxCoeff() : std::numeric_limits<double>::infinity();
  }
};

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

// An outcome through the trial files (experiments/support/trials.h): every field the
// statistics read.
nlohmann::json OutcomeToJson(const Outcome& o) {
  return {{"validated", o.validated}, {"status", o.status}, {"fit_theta", o.fit_theta}, {"fit_psi", o.fit_psi},
          {"rms_to_noise", o.rms_to_noise}, {"white", o.white}, {"uncorrelated", o.uncorrelated},
          {"consistent", o.consistent}, {"relative_error", ParameterVectorJson(o.relative_error)},
          {"error", ParameterVectorJson(o.error)}};
}

Outcome OutcomeFromJson(const nlohmann::json& j) {
  Outcome o;
  o.validated = j.at("validated").get<bool>();
  o.status = j.at("status").get<std::string>();
  o.fit_theta = TrialDouble(j.at("fit_theta"));
  o.fit_psi = TrialDouble(j.at("fit_psi"));
  o.rms_to_noise = TrialDouble(j.at("rms_to_noise"));
  o.white = j.at("white").get<bool>();
  o.uncorrelated = j.at("uncorrelated").get<bool>();
  o.consistent = j.at("consistent").get<bool>();
  o.relative_error = ParameterVectorFromJson(j.at("relative_error"));
  o.error = ParameterVectorFromJson(j.at("error"));
  return o;
}

// A seed's outcomes, [variant][model].
using SeedOutcomes = std::array<std::vector<Outcome>, 2>;

nlohmann::json SeedOutcomesToJson(const SeedOutcomes& s) {
  nlohmann::json j = nlohmann::json::array();
  for (const std::vector<Outcome>& variant : s) {
    nlohmann::json v = nlohmann::json::array();
    for (const Outcome& o : variant) v.push_back(OutcomeToJson(o));
    j.push_back(v);
  }
  return j;
}

SeedOutcomes SeedOutcomesFromJson(const nlohmann::json& j) {
  SeedOutcomes s;
  for (std::size_t variant = 0; variant < 2; ++variant) {
    for (const nlohmann::json& o : j.at(variant)) s[variant].push_back(OutcomeFromJson(o));
  }
  return s;
}

struct Trial {
  std::size_t sigma_index = 0;
  std::uint64_t seed = 0;
  // [variant][model]: model 0 … P−1 the pipelines, P the truth.
  std::vector<Outcome> outcomes[2];
};

struct Cell {  // one (σ, variant, model) over the seeds
  int trials = 0, validated = 0;
  double fit_theta = std::nan(""), fit_psi = std::nan(""), rms_to_noise = std::nan("");
  double white = std::nan(""), uncorrelated = std::nan(""), consistent = std::nan("");
  double misfit = std::nan("");
  ParameterVector relative_rmse = ParameterVector::Constant(std::nan(""));
  ParameterVector efficiency = ParameterVector::Constant(std::nan(""));  // RMSE / CRLB
  double worst_relative_rmse() const {
    return relative_rmse.allFinite() ? relative_rmse.maxCoeff() : std::numeric_limits<double>::infinity();
  }
};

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

std::string Fraction(double f) { return std::isfinite(f) ? fmt::format("{:.0f} %", 100.0 * f) : "n/a"; }
std::string Fit(double f) { return std::isfinite(f) ? fmt::format("{:.4f}", f) : "n/a"; }

int Run(int argc, char** argv) {
  CommonOptions common;
  common.name = "exp_validation";
  double duration_s = 10.0;
  double held_out_s = 5.0;
  double rate_hz = 3000.0;
  std::vector<double> sigmas{1e-6, 1e-5};
  CLI::App app{"Held-out validation of every estimator's model beside its true parameter errors"};
  AddCommonOptions(&app, &common, 20);
  app.add_option("--duration", duration_s, "fitting record length, s")->capture_default_str();
  app.add_option("--held-out-duration", held_out_s, "independent held-out record length, s")->capture_default_str();
  app.add_option("--rate", rate_hz, "sample rate, Hz")->capture_default_str();
  app.add_option("--sigmas", sigmas, "noise levels 1σ, rad")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  if (common.quick) {
    duration_s = 6.0;
    held_out_s = 2.0;
    common.seeds = 1;
  }
  FinishCommonOptions(&common);
  for (double s : sigmas) {
    if (!(s > 0.0) || !std::isfinite(s)) throw std::invalid_argument(fmt::format("--sigmas must be > 0, got {}", s));
  }
  if (!(duration_s * kFitFraction > kSkipSeconds + 1.0)) {
    throw std::invalid_argument(fmt::format("--duration must exceed {:g} s", (kSkipSeconds + 1.0) / kFitFraction));
  }
  if (!(held_out_s >= 1.0)) throw std::invalid_argument("--held-out-duration must be at least 1 s");
  if (sigmas.empty() || sigmas.size() > 8) throw std::invalid_argument("--sigmas: one to eight noise levels");

  const Parameters truth = Parameters::Paper();
  const ParameterVector truth_vector = ToVector(truth);
  const TorqueProfile u = MultisineExcitation(UniformTimeGrid(duration_s, rate_hz));
  const SimulationResult clean = SimulateTruth(truth, u);
  const std::size_t n = clean.recording.size();
  const auto split = static_cast<std::size_t>(std::llround(kFitFraction * static_cast<double>(n - 1)));
  const std::vector<Pipeline> pipelines = Pipelines();
  const std::size_t models = pipelines.size() + 1;  // + the truth
  const std::size_t oe = pipelines.size() - 1;
  std::vector<std::string> keys;
  for (const Pipeline& p : pipelines) keys.push_back(p.key);
  keys.emplace_back("truth");

  // The bound at σ = 1 rad for each variant's fitting record (all of it; its first 70 %).
  ParameterVector crlb_unit[2];
  crlb_unit[0] = CramerRaoBound(truth, u, State4d::Zero(), 1.0).standard_deviations;
  {
    TorqueProfile first = u;
    first.t.resize(split);
    first.tau1.resize(split);
    first.tau2.resize(split);
    crlb_unit[1] = CramerRaoBound(truth, first, State4d::Zero(), 1.0).standard_deviations;
  }

  std::vector<Trial> trials;
  for (std::size_t s = 0; s < sigmas.size(); ++s) {
    for (int i = 0; i < common.seeds; ++i) trials.push_back({s, common.base_seed + static_cast<std::uint64_t>(i), {}});
  }
  {
    const std::vector<SeedOutcomes> results = RunTrials<SeedOutcomes>(
        common, "seeds", "seeds validated", trials.size(),
        [&](std::size_t i) {
          const Trial& trial = trials[i];
          SeedOutcomes outcomes;
          const double sigma = sigmas[trial.sigma_index];
          const Recording record = AddNoise(clean.recording, sigma, trial.seed);
          // Held-out records: independent (new phases, new noise), and the last 30 %.
          SimulationOptions so;
          so.noise_sigma_rad = sigma;
          so.seed = 1000003 + trial.seed;
          const Recording independent =
              Simulate(truth, MultisineWithPhases(UniformTimeGrid(held_out_s, rate_hz), 7000 + trial.seed), so)
                  .recording;
          const Recording fitting[2] = {record, Slice(record, 0, split)};
          const Recording held_out[2] = {independent, Slice(record, split, n)};
          for (int variant = 0; variant < 2; ++variant) {
            const std::vector<PipelineRun> runs =
                RunPipelines(pipelines, fitting[variant], truth, ExperimentOutputErrorOptions(false));
            std::vector<Outcome>& out = outcomes[variant];
            out.resize(models);
            for (std::size_t m = 0; m < pipelines.size(); ++m) {
              const PipelineRun& r = runs[m];
              if (!r.usable) {
                out[m].status = fmt::format("{}: {}", ToString(r.summary.status), r.summary.message);
                continue;
              }
              out[m] = ValidateOn(r.summary.estimate.parameters, held_out[variant]);
              out[m].relative_error = r.relative_error;
              out[m].error = ToVector(r.summary.estimate.parameters) - truth_vector;
            }
            out[models - 1] = ValidateOn(truth, held_out[variant]);
            out[models - 1].relative_error = ParameterVector::Zero();
            out[models - 1].error = ParameterVector::Zero();
            out[models - 1].status = "truth";
          }
          return outcomes;
        },
        SeedOutcomesToJson, SeedOutcomesFromJson);
    for (std::size_t i = 0; i < trials.size(); ++i) {
      trials[i].outcomes[0] = results[i][0];
      trials[i].outcomes[1] = results[i][1];
    }
  }

  // Statistics per (σ, variant, model).
  std::vector<std::vector<std::vector<Cell>>> cells(
      sigmas.size(), std::vector<std::vector<Cell>>(2, std::vector<Cell>(models)));
  for (std::size_t s = 0; s < sigmas.size(); ++s) {
    for (int variant = 0; variant < 2; ++variant) {
      for (std::size_t m = 0; m < models; ++m) {
        Cell& c = cells[s][variant][m];
        double fit_theta = 0, fit_psi = 0, rms = 0, white = 0, uncorrelated = 0, consistent = 0;
        ParameterVector sum_sq = ParameterVector::Zero();
        int scored = 0;
        for (const Trial& t : trials) {
          if (t.sigma_index != s) continue;
          ++c.trials;
          const Outcome& o = t.outcomes[variant][m];
          consistent += o.consistent ? 1 : 0;
          if (o.relative_error.allFinite()) {
            sum_sq += o.error.cwiseProduct(o.error);
            ++scored;
          }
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
        if (scored > 0) {
          const ParameterVector rmse = (sum_sq / scored).cwiseSqrt();
          c.relative_rmse = rmse.cwiseQuotient(truth_vector.cwiseAbs());
          c.efficiency = rmse.cwiseQuotient(sigmas[s] * crlb_unit[variant]);
        }
      }
    }
  }

  // The ranking: Spearman ρ over the pipelines (not the truth) between the mean misfit
  // and the worst relative RMSE; and per trial, the fraction of pipeline pairs ordered
  // alike by misfit and worst relative error (pairs with a model not validated count as
  // the misfit ordering it last).
  double rho[8][2], concordance[8][2];
  for (std::size_t s = 0; s < sigmas.size(); ++s) {
    for (int variant = 0; variant < 2; ++variant) {
      std::vector<double> misfit, error;
      for (std::size_t m = 0; m < pipelines.size(); ++m) {
        const Cell& c = cells[s][variant][m];
        misfit.push_back(std::isfinite(c.misfit) && c.validated == c.trials ? c.misfit
                                                                             : std::numeric_limits<double>::infinity());
        error.push_back(c.worst_relative_rmse());
      }
      rho[s][variant] = Spearman(misfit, error);
      int agree = 0, pairs = 0;
      for (const Trial& t : trials) {
        if (t.sigma_index != s) continue;
        const std::vector<Outcome>& o = t.outcomes[variant];
        for (std::size_t a = 0; a < pipelines.size(); ++a) {
          for (std::size_t b = a + 1; b < pipelines.size(); ++b) {
            const double ma = o[a].validated ? o[a].misfit() : std::numeric_limits<double>::infinity();
            const double mb = o[b].validated ? o[b].misfit() : std::numeric_limits<double>::infinity();
            const double ea = o[a].worst_relative_error(), eb = o[b].worst_relative_error();
            if (ma == mb || ea == eb) continue;
            ++pairs;
            agree += (ma < mb) == (ea < eb) ? 1 : 0;
          }
        }
      }
      concordance[s][variant] = pairs > 0 ? static_cast<double>(agree) / pairs : std::nan("");
    }
  }

  // summary.csv: one row per (σ, variant, model).
  Table csv;
  csv.header = {"sigma_rad", "variant", "model", "trials", "validated", "fit_percent_theta", "fit_percent_psi",
                "misfit_percent", "residual_rms_to_noise", "whiteness_passed", "input_correlation_passed",
                "consistent", "worst_relative_rmse"};
  for (std::string_view name : kParameterNames) csv.header.push_back(fmt::format("relative_rmse_{}", name));
  for (std::string_view name : kParameterNames) csv.header.push_back(fmt::format("rmse_to_crlb_{}", name));
  for (std::size_t s = 0; s < sigmas.size(); ++s) {
    for (int variant = 0; variant < 2; ++variant) {
      for (std::size_t m = 0; m < models; ++m) {
        const Cell& c = cells[s][variant][m];
        std::vector<std::string> row{CsvNumber(sigmas[s]), kVariants[variant], keys[m], std::to_string(c.trials),
                                     std::to_string(c.validated), CsvNumber(c.fit_theta), CsvNumber(c.fit_psi),
                                     CsvNumber(c.misfit), CsvNumber(c.rms_to_noise), CsvNumber(c.white),
                                     CsvNumber(c.uncorrelated), CsvNumber(c.consistent),
                                     CsvNumber(c.worst_relative_rmse())};
        for (int k = 0; k < 7; ++k) row.push_back(CsvNumber(c.relative_rmse[k]));
        for (int k = 0; k < 7; ++k) row.push_back(CsvNumber(m == oe ? c.efficiency[k] : std::nan("")));
        csv.rows.push_back(std::move(row));
      }
    }
  }
  WriteText(common.out / "summary.csv", csv.ToCsv());

  // trials.csv, and the plot's data (one row per validated (trial, variant, pipeline)).
  Table trial_csv;
  trial_csv.header = {"sigma_rad", "seed", "variant", "model", "status", "validated", "fit_percent_theta",
                      "fit_percent_psi", "residual_rms_to_noise", "whiteness_passed", "input_correlation_passed",
                      "consistent", "worst_relative_error"};
  Table plot;
  plot.header = {"worst_relative_error_percent", "misfit_percent", "model_index", "sigma_index", "variant"};
  for (const Trial& t : trials) {
    for (int variant = 0; variant < 2; ++variant) {
      for (std::size_t m = 0; m < models; ++m) {
        const Outcome& o = t.outcomes[variant][m];
        trial_csv.rows.push_back({CsvNumber(sigmas[t.sigma_index]), std::to_string(t.seed), kVariants[variant], keys[m],
                                  o.status, o.validated ? "1" : "0", CsvNumber(o.fit_theta), CsvNumber(o.fit_psi),
                                  CsvNumber(o.rms_to_noise), o.white ? "1" : "0", o.uncorrelated ? "1" : "0",
                                  o.consistent ? "1" : "0", CsvNumber(o.worst_relative_error())});
        if (o.validated && m < pipelines.size() && std::isfinite(o.worst_relative_error())) {
          plot.rows.push_back({CsvNumber(100.0 * o.worst_relative_error()), CsvNumber(std::max(o.misfit(), 1e-6)),
                               std::to_string(m), std::to_string(t.sigma_index), std::to_string(variant)});
        }
      }
    }
  }
  WriteText(common.out / "trials.csv", trial_csv.ToCsv());
  WriteText(common.out / "ranking.csv", plot.ToCsv());
  {
    // Validation misfit against the worst parameter error, one point per trial; the
    // truth's mean misfit (the noise floor) as a dashed line per σ.
    const char* colors[] = {"#d62728", "#ff7f0e", "#bcbd22", "#1f77b4", "#9467bd", "#2ca02c", "#17becf", "#8c564b"};
    std::string marks;
    for (std::size_t s = 0; s < sigmas.size(); ++s) {
      marks += fmt::format("{}{} σ = {:g}", s ? ", " : "", s == 0 ? "●" : s == 1 ? "■" : "▲", sigmas[s]);
    }
    std::string script = GnuplotPreamble("ranking", 1600, 650);
    script += fmt::format(
        "set datafile separator ','\nset multiplot layout 1,2 title \"Held-out validation misfit against the "
        "worst parameter error, one point per seed ({} seeds; {:g} s fitting record at {:g} Hz; {})\" font ',13'\n"
        "set logscale xy\nset format x '10^{{%L}}'\nset format y '10^{{%L}}'\n"
        "set xlabel 'worst relative parameter error max_i |p̂_i − p_i|/|p_i| (%)'\n"
        "set ylabel '100 − fit % (mean of θ, ψ)'\nset key top left font ',10' box opaque\n",
        common.seeds, duration_s, rate_hz, marks);
    for (int variant = 0; variant < 2; ++variant) {
      script += fmt::format("set title '{}'\n", variant == 0 ? fmt::format("independent record ({:g} s, new phases)", held_out_s)
                                                              : std::string("last 30 % of the record"));
      script += "plot ";
      bool first = true;
      for (std::size_t s = 0; s < sigmas.size(); ++s) {
        const double floor = cells[s][variant][models - 1].misfit;
        if (std::isfinite(floor) && floor > 0.0) {
          script += fmt::format("{}{} w l dt 2 lw 2 lc rgb '{}' t 'true model, σ = {:g}'", first ? "" : ", ", floor,
                                s == 0 ? "black" : "#777777", sigmas[s]);
          first = false;
        }
        for (std::size_t m = 0; m < pipelines.size(); ++m) {
          script += fmt::format(
              "{}'ranking.csv' u ($3=={} && $4=={} && $5=={} ? $1 : 1/0):2 skip 1 w p pt {} ps 1.2 lc rgb '{}' {}",
              first ? "" : ", ", m, s, variant, s == 0 ? 7 : s == 1 ? 5 : 9, colors[m % 8],
              s == 0 ? fmt::format("t '{}'", keys[m]) : std::string("notitle"));
          first = false;
        }
      }
      script += "\n";
    }
    script += "unset multiplot\n";
    RunGnuplot(common.out, "ranking", script);
  }

  // Markdown.
  Table md;
  md.header = {"σ (rad)", "variant", "model", "validated", "fit % θ", "fit % ψ", "RMS / noise", "white",
               "uncorrelated", "consistent", "worst rel. RMSE", "output-error RMSE / CRLB (worst)"};
  for (std::size_t s = 0; s < sigmas.size(); ++s) {
    for (int variant = 0; variant < 2; ++variant) {
      for (std::size_t m = 0; m < models; ++m) {
        const Cell& c = cells[s][variant][m];
        md.rows.push_back({FormatNumber(sigmas[s]), kVariants[variant], keys[m],
                           fmt::format("{}/{}", c.validated, c.trials), Fit(c.fit_theta), Fit(c.fit_psi),
                           FormatNumber(c.rms_to_noise), Fraction(c.white), Fraction(c.uncorrelated),
                           Fraction(c.consistent), m == models - 1 ? "0" : FormatPercent(c.worst_relative_rmse()),
                           m == oe ? FormatNumber(c.efficiency.maxCoeff()) : ""});
      }
    }
  }
  Table md_errors;
  md_errors.header = {"σ (rad)", "variant", "model"};
  for (std::string_view name : kParameterNames) md_errors.header.emplace_back(name);
  for (std::size_t s = 0; s < sigmas.size(); ++s) {
    for (int variant = 0; variant < 2; ++variant) {
      for (std::size_t m = 0; m < pipelines.size(); ++m) {
        std::vector<std::string> row{FormatNumber(sigmas[s]), kVariants[variant], keys[m]};
        for (int k = 0; k < 7; ++k) row.push_back(FormatPercent(cells[s][variant][m].relative_rmse[k]));
        md_errors.rows.push_back(std::move(row));
      }
      std::vector<std::string> row{FormatNumber(sigmas[s]), kVariants[variant], "output-error RMSE / CRLB"};
      for (int k = 0; k < 7; ++k) row.push_back(FormatNumber(cells[s][variant][oe].efficiency[k]));
      md_errors.rows.push_back(std::move(row));
    }
  }
  Table md_rank;
  md_rank.header = {"σ (rad)", "variant", "order by misfit (best first)", "order by worst error (best first)",
                    "Spearman ρ", "pairs ordered alike per trial"};
  for (std::size_t s = 0; s < sigmas.size(); ++s) {
    for (int variant = 0; variant < 2; ++variant) {
      std::vector<std::size_t> by_misfit(pipelines.size()), by_error(pipelines.size());
      for (std::size_t m = 0; m < pipelines.size(); ++m) by_misfit[m] = by_error[m] = m;
      const auto& row = cells[s][variant];
      auto misfit = [&](std::size_t m) {
        return std::isfinite(row[m].misfit) && row[m].validated == row[m].trials ? row[m].misfit
                                                                                 : std::numeric_limits<double>::infinity();
      };
      std::stable_sort(by_misfit.begin(), by_misfit.end(), [&](std::size_t a, std::size_t b) { return misfit(a) < misfit(b); });
      std::stable_sort(by_error.begin(), by_error.end(), [&](std::size_t a, std::size_t b) {
        return row[a].worst_relative_rmse() < row[b].worst_relative_rmse();
      });
      auto names = [&](const std::vector<std::size_t>& order) {
        std::string text;
        for (std::size_t i = 0; i < order.size(); ++i) text += (i ? " < " : "") + keys[order[i]];
        return text;
      };
      md_rank.rows.push_back({FormatNumber(sigmas[s]), kVariants[variant], names(by_misfit), names(by_error),
                              FormatNumber(rho[s][variant]), Fraction(concordance[s][variant])});
    }
  }

  Verdict verdict;
  for (std::size_t s = 0; s < sigmas.size(); ++s) {
    for (int variant = 0; variant < 2; ++variant) {
      const auto& row = cells[s][variant];
      const Cell& c = row[oe];
      const Cell& t = row[models - 1];
      const std::string where = fmt::format("σ = {:g}, {}", sigmas[s], kVariants[variant]);
      verdict.Check(fmt::format("output-error consistent in ≥ 90 % of the seeds ({})", where), c.consistent >= 0.9,
                    Fraction(c.consistent));
      const double gap = std::max(std::abs(c.fit_theta - t.fit_theta), std::abs(c.fit_psi - t.fit_psi));
      verdict.Check(fmt::format("output-error mean fit % within 0.01 of the true model's ({})", where), gap <= 0.01,
                    fmt::format("θ {} vs {}, ψ {} vs {}", Fit(c.fit_theta), Fit(t.fit_theta), Fit(c.fit_psi),
                                Fit(t.fit_psi)));
      bool best_error = true, best_misfit = true;
      for (std::size_t m = 0; m < pipelines.size(); ++m) {
        if (m == oe) continue;
        best_error = best_error && c.worst_relative_rmse() < row[m].worst_relative_rmse();
        best_misfit = best_misfit && (!(row[m].misfit <= c.misfit) || row[m].validated < row[m].trials);
      }
      verdict.Check(fmt::format("output-error has the smallest worst error and the smallest misfit ({})", where),
                    best_error && best_misfit && c.validated == c.trials,
                    fmt::format("worst error {}, misfit {}", FormatPercent(c.worst_relative_rmse()),
                                FormatNumber(c.misfit)));
    }
  }

  std::string markdown = fmt::format(
      "# Held-out validation of every estimator ({})\n\n"
      "Paper gyroscope; fitting record: docs/conventions.md §4 multisine, {:g} s at {:g} Hz; {} seeds per noise "
      "level. Each model is validated (estimators/validation.h: x(t_0) fitted, tests at an overall 1 %) on "
      "**independent** — a {:g} s record of the same multisine frequencies with random phases and new noise — or, "
      "identified on the first 70 % of the record, on its **last 30 %**. `truth` is the true model on the same "
      "held-out records. Fit % and RMS / noise are means over the validated models; white, uncorrelated, consistent "
      "the fraction of all seeds; worst rel. RMSE the largest over the seven parameters of the relative RMS "
      "error.\n\n## Validation beside the parameter errors\n\n",
      common.name, duration_s, rate_hz, common.seeds, held_out_s);
  markdown += md.ToMarkdown() + "\n## Does the validation misfit rank the estimators as their errors do?\n\n" +
              "Misfit = 100 − fit % (mean of θ and ψ); a model not validated in every seed ranks last.\n\n" +
              md_rank.ToMarkdown() + "\n## Relative RMS parameter errors\n\n" + md_errors.ToMarkdown() +
              "\n## Pass criterion\n\n" + verdict.ToMarkdown();
  WriteText(common.out / "validation.md", markdown);

  nlohmann::json json;
  json["config"] = CommonConfigJson(common);
  json["config"]["duration_s"] = duration_s;
  json["config"]["held_out_duration_s"] = held_out_s;
  json["config"]["rate_hz"] = rate_hz;
  json["config"]["sigmas_rad"] = sigmas;
  json["config"]["fit_fraction"] = kFitFraction;
  for (const Pipeline& p : pipelines) json["config"]["pipelines"].push_back({{"key", p.key}, {"label", p.label}});
  for (std::size_t s = 0; s < sigmas.size(); ++s) {
    for (int variant = 0; variant < 2; ++variant) {
      nlohmann::json ranking{{"sigma_rad", sigmas[s]}, {"variant", kVariants[variant]},
                             {"spearman_rho", rho[s][variant]}, {"pair_concordance", concordance[s][variant]}};
      json["results"]["ranking"].push_back(ranking);
      for (std::size_t m = 0; m < models; ++m) {
        const Cell& c = cells[s][variant][m];
        nlohmann::json j{{"sigma_rad", sigmas[s]},     {"variant", kVariants[variant]},
                         {"model", keys[m]},           {"trials", c.trials},
                         {"validated", c.validated},   {"fit_percent_theta", c.fit_theta},
                         {"fit_percent_psi", c.fit_psi}, {"misfit_percent", c.misfit},
                         {"residual_rms_to_noise", c.rms_to_noise}, {"whiteness_passed", c.white},
                         {"input_correlation_passed", c.uncorrelated}, {"consistent", c.consistent}};
        for (int k = 0; k < 7; ++k) {
          const std::string name(kParameterNames[k]);
          j["relative_rmse"][name] = c.relative_rmse[k];
          if (m == oe) j["rmse_to_crlb"][name] = c.efficiency[k];
        }
        json["results"]["cells"].push_back(j);
      }
    }
  }
  return FinishExperiment(common, std::move(json), verdict, markdown);
}

}  // namespace
}  // namespace hosmid::experiments

int main(int argc, char** argv) {
  return hosmid::experiments::RunMain("exp_validation", [&] { return hosmid::experiments::Run(argc, argv); });
}
