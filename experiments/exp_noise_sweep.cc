// exp_noise_sweep: accuracy of every estimator against the measurement noise, and how
// close it comes to the Cramér–Rao bound.
//
// σ ∈ {0, 1e-8, 1e-7, 1e-6, 1e-5, 1e-4} rad (1σ Gaussian on θ and ψ) × every pipeline
// (paper: Euler HOSM + Eqs. 28, 31, 11; eq9, eq11, separated, joint on Taylor HOSM; the
// output-error fit started from separated) × --seeds Monte Carlo seeds (default 50; σ = 0
// is deterministic and runs once). Record: paper gyroscope, docs/conventions.md §4 multisine at 3 kHz,
// --duration s (default 6 s: with the 2.5 s fade-in skipped, 3.5 s of equation-error data;
// chosen so that the full sweep of 251 records × 6 pipelines finishes in minutes on 2
// cores). Per (σ, pipeline, parameter): bias (mean error), RMSE, RMSE relative to the
// truth, the Cramér–Rao bound of that record (x(t_0) as nuisance; it scales as σ, so it
// is computed once at σ = 1 rad and scaled) and the efficiency RMSE / CRLB.
//
// Pass criterion: for every σ ∈ [1e-8, 1e-4] and every parameter, the output-error
// RMSE is within 1.5× the Cramér–Rao bound (an efficient estimator), and it is below the
// paper pipeline's RMSE.
//
// Outputs in --out: results.json, summary.csv, trials.csv, summary.md,
// rmse_vs_noise.{csv,gp,png}, efficiency.{gp,png}.

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <iostream>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/excitation.h"
#include "core/parameters.h"
#include "experiments/support/experiment.h"
#include "experiments/support/pipelines.h"
#include "experiments/support/plots.h"
#include "experiments/support/trials.h"
#include "solvers/cramer_rao_bound.h"

namespace hosmid::experiments {
namespace {

struct Trial {
  std::size_t sigma_index = 0;
  std::uint64_t seed = 0;
};

struct Cell {  // one (σ, pipeline)
  ParameterVector bias = ParameterVector::Constant(std::nan(""));
  ParameterVector rmse = ParameterVector::Constant(std::nan(""));
  ParameterVector relative_rmse = ParameterVector::Constant(std::nan(""));
  ParameterVector efficiency = ParameterVector::Constant(std::nan(""));
  int usable = 0;
  int trials = 0;
};

int Run(int argc, char** argv) {
  CommonOptions common;
  common.name = "exp_noise_sweep";
  double duration_s = 6.0;
  double rate_hz = 3000.0;
  std::vector<double> sigmas{0.0, 1e-8, 1e-7, 1e-6, 1e-5, 1e-4};
  CLI::App app{"RMSE, bias and efficiency against the CRLB over noise levels and estimators"};
  AddCommonOptions(&app, &common, 50);
  app.add_option("--duration", duration_s, "record length, s")->capture_default_str();
  app.add_option("--rate", rate_hz, "sample rate, Hz")->capture_default_str();
  app.add_option("--sigmas", sigmas, "noise levels 1σ, rad")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  if (common.quick) {
    duration_s = 4.0;
    sigmas = {0.0, 1e-6, 1e-4};
    common.seeds = 1;
  }
  FinishCommonOptions(&common);
  for (double s : sigmas) {
    if (!(s >= 0.0) || !std::isfinite(s)) {
      throw std::invalid_argument(fmt::format("--sigmas must be finite and ≥ 0, got {}", s));
    }
  }

  const Parameters truth = Parameters::Paper();
  const ParameterVector truth_vector = ToVector(truth);
  const TorqueProfile u = MultisineExcitation(UniformTimeGrid(duration_s, rate_hz));
  const SimulationResult clean = SimulateTruth(truth, u);
  const std::vector<Pipeline> pipelines{PaperPipeline(), Eq9Pipeline(), Eq11Pipeline(),
                                        SeparatedPipeline(), JointPipeline(),
                                        OutputErrorPipeline("separated")};

  // The bound at σ = 1 rad; at σ it is σ times this (F ∝ 1/σ²).
  const CramerRaoBoundResult crlb = CramerRaoBound(truth, u, State4d::Zero(), 1.0);
  const ParameterVector crlb_unit = crlb.standard_deviations;

  std::vector<Trial> trials;
  for (std::size_t s = 0; s < sigmas.size(); ++s) {
    const int count = sigmas[s] == 0.0 ? 1 : common.seeds;
    for (int i = 0; i < count; ++i) trials.push_back({s, common.base_seed + static_cast<std::uint64_t>(i)});
  }
  const std::vector<std::vector<PipelineRun>> runs = RunTrials<std::vector<PipelineRun>>(
      common, "records", "records identified", trials.size(),
      [&](std::size_t i) {
        const Recording record = AddNoise(clean.recording, sigmas[trials[i].sigma_index], trials[i].seed);
        return RunPipelines(pipelines, record, truth, ExperimentOutputErrorOptions(false));
      },
      PipelineRunsToJson, PipelineRunsFromJson);

  // Statistics per (σ, pipeline) over the usable trials.
  std::vector<std::vector<Cell>> cells(sigmas.size(), std::vector<Cell>(pipelines.size()));
  for (std::size_t s = 0; s < sigmas.size(); ++s) {
    for (std::size_t p = 0; p < pipelines.size(); ++p) {
      Cell& c = cells[s][p];
      ParameterVector sum = ParameterVector::Zero(), sum_sq = ParameterVector::Zero();
      for (std::size_t i = 0; i < trials.size(); ++i) {
        if (trials[i].sigma_index != s) continue;
        ++c.trials;
        const PipelineRun& r = runs[i][p];
        if (!r.usable) continue;
        const ParameterVector error = ToVector(r.summary.estimate.parameters) - truth_vector;
        sum += error;
        sum_sq += error.cwiseProduct(error);
        ++c.usable;
      }
      if (c.usable == 0) continue;
      c.bias = sum / static_cast<double>(c.usable);
      c.rmse = (sum_sq / static_cast<double>(c.usable)).cwiseSqrt();
      c.relative_rmse = c.rmse.cwiseQuotient(truth_vector.cwiseAbs());
      if (sigmas[s] > 0.0) c.efficiency = c.rmse.cwiseQuotient(sigmas[s] * crlb_unit);
    }
  }

  // summary.csv: long format, one row per (σ, pipeline, parameter).
  Table csv;
  csv.header = {"sigma_rad", "pipeline", "parameter", "usable", "trials", "bias", "rmse",
                "relative_rmse", "crlb", "relative_crlb", "efficiency"};
  for (std::size_t s = 0; s < sigmas.size(); ++s) {
    for (std::size_t p = 0; p < pipelines.size(); ++p) {
      const Cell& c = cells[s][p];
      for (int k = 0; k < 7; ++k) {
        const double bound = sigmas[s] * crlb_unit[k];
        csv.rows.push_back({CsvNumber(sigmas[s]), pipelines[p].key, std::string(kParameterNames[k]),
                            std::to_string(c.usable), std::to_string(c.trials), CsvNumber(c.bias[k]),
                            CsvNumber(c.rmse[k]), CsvNumber(c.relative_rmse[k]), CsvNumber(bound),
                            CsvNumber(bound / std::abs(truth_vector[k])), CsvNumber(c.efficiency[k])});
      }
    }
  }
  WriteText(common.out / "summary.csv", csv.ToCsv());

  Table trial_csv;
  trial_csv.header = {"sigma_rad", "seed", "pipeline", "status"};
  for (std::string_view n : kParameterNames) trial_csv.header.emplace_back(n);
  for (std::size_t i = 0; i < trials.size(); ++i) {
    for (const PipelineRun& r : runs[i]) {
      std::vector<std::string> row{CsvNumber(sigmas[trials[i].sigma_index]), std::to_string(trials[i].seed),
                                   r.key, std::string(ToString(r.summary.status))};
      const ParameterVector est = ToVector(r.summary.estimate.parameters);
      for (int k = 0; k < 7; ++k) row.push_back(CsvNumber(est[k]));
      trial_csv.rows.push_back(std::move(row));
    }
  }
  WriteText(common.out / "trials.csv", trial_csv.ToCsv());

  // Plot data: wide, one row per σ > 0, columns per (pipeline, parameter) relative RMSE and
  // efficiency, plus the relative CRLB per parameter.
  {
    Table wide;
    wide.header = {"sigma_rad"};
    for (int k = 0; k < 7; ++k) wide.header.push_back(fmt::format("crlb_{}", kParameterNames[k]));
    for (const Pipeline& p : pipelines) {
      for (int k = 0; k < 7; ++k) wide.header.push_back(fmt::format("rel_rmse_{}_{}", p.key, kParameterNames[k]));
    }
    for (const Pipeline& p : pipelines) {
      for (int k = 0; k < 7; ++k) wide.header.push_back(fmt::format("eff_{}_{}", p.key, kParameterNames[k]));
    }
    for (std::size_t s = 0; s < sigmas.size(); ++s) {
      if (sigmas[s] <= 0.0) continue;
      std::vector<std::string> row{CsvNumber(sigmas[s])};
      for (int k = 0; k < 7; ++k) row.push_back(CsvNumber(sigmas[s] * crlb_unit[k] / std::abs(truth_vector[k])));
      for (std::size_t p = 0; p < pipelines.size(); ++p) {
        for (int k = 0; k < 7; ++k) row.push_back(CsvNumber(cells[s][p].relative_rmse[k]));
      }
      for (std::size_t p = 0; p < pipelines.size(); ++p) {
        for (int k = 0; k < 7; ++k) row.push_back(CsvNumber(cells[s][p].efficiency[k]));
      }
      wide.rows.push_back(std::move(row));
    }
    WriteText(common.out / "rmse_vs_noise.csv", wide.ToCsv());
    const char* colors[] = {"#d62728", "#ff7f0e", "#bcbd22", "#1f77b4", "#9467bd", "#2ca02c"};
    const int np = static_cast<int>(pipelines.size());
    for (int figure = 0; figure < 2; ++figure) {
      const std::string stem = figure == 0 ? "rmse_vs_noise" : "efficiency";
      std::string script = GnuplotPreamble(stem, 1500, 1100);
      script += fmt::format(
          "file = 'rmse_vs_noise.csv'\n"
          "set multiplot layout 3,3 title \"{} ({} seeds per noise level, {:g} s at {:g} Hz)\"\n"
          "set logscale xy\nset format x '10^{{%L}}'\nset format y '10^{{%L}}'\n"
          "set xlabel 'noise 1{{/Symbol s}} (rad)'\nset key off\n",
          figure == 0 ? "Relative RMSE against noise, with the Cramér–Rao bound"
                      : "Efficiency RMSE / CRLB against noise (1 = efficient)",
          common.seeds, duration_s, rate_hz);
      for (int k = 0; k < 7; ++k) {
        script += fmt::format("set title '{}'\nset ylabel '{}'\n", kParameterNames[k],
                              figure == 0 ? "relative RMSE" : "RMSE / CRLB");
        script += "plot ";
        if (figure == 0) {
          script += fmt::format("file using 1:{} with lines lw 3 dt 2 lc rgb 'black' title 'CRLB', ", 2 + k);
        } else {
          script += "1 with lines lw 2 dt 2 lc rgb 'black' title 'CRLB (efficient)', ";
        }
        for (int p = 0; p < np; ++p) {
          const int col = 9 + (figure == 0 ? 0 : 7 * np) + 7 * p + k;
          script += fmt::format("{}file using 1:{} with linespoints lw 1.8 pt 7 ps 0.8 lc rgb '{}' title '{}'",
                                p ? ", " : "", col, colors[p % 6], pipelines[static_cast<std::size_t>(p)].key);
        }
        script += "\n";
      }
      // The ninth panel: the legend alone.
      script += "unset title\nunset logscale\nunset xlabel\nunset ylabel\nunset tics\nunset border\n"
                "unset grid\nset key center center font ',12' box\nset xrange [0:1]\nset yrange [0:1]\nplot ";
      script += figure == 0 ? "NaN with lines lw 3 dt 2 lc rgb 'black' title 'Cramér–Rao bound', "
                            : "NaN with lines lw 2 dt 2 lc rgb 'black' title 'efficient (= CRLB)', ";
      for (int p = 0; p < np; ++p) {
        script += fmt::format("{}NaN with linespoints lw 1.8 pt 7 lc rgb '{}' title '{}'", p ? ", " : "",
                              colors[p % 6], pipelines[static_cast<std::size_t>(p)].label);
      }
      script += "\nunset multiplot\n";
      RunGnuplot(common.out, stem, script);
    }
  }

  // Markdown: relative RMSE per (σ, pipeline), and the efficiency of the best.
  Table md;
  md.header = {"σ (rad)", "pipeline", "usable"};
  for (std::string_view n : kParameterNames) md.header.emplace_back(n);
  for (std::size_t s = 0; s < sigmas.size(); ++s) {
    std::vector<std::string> crlb_row{FormatNumber(sigmas[s]), "**CRLB**", ""};
    for (int k = 0; k < 7; ++k) crlb_row.push_back(FormatPercent(sigmas[s] * crlb_unit[k] / std::abs(truth_vector[k])));
    md.rows.push_back(crlb_row);
    for (std::size_t p = 0; p < pipelines.size(); ++p) {
      const Cell& c = cells[s][p];
      std::vector<std::string> row{FormatNumber(sigmas[s]), pipelines[p].key,
                                   fmt::format("{}/{}", c.usable, c.trials)};
      for (int k = 0; k < 7; ++k) row.push_back(FormatPercent(c.relative_rmse[k]));
      md.rows.push_back(std::move(row));
    }
  }
  Table md_efficiency;
  md_efficiency.header = {"σ (rad)", "pipeline"};
  for (std::string_view n : kParameterNames) md_efficiency.header.emplace_back(n);
  for (std::size_t s = 0; s < sigmas.size(); ++s) {
    if (sigmas[s] <= 0.0) continue;
    for (std::size_t p = 0; p < pipelines.size(); ++p) {
      std::vector<std::string> row{FormatNumber(sigmas[s]), pipelines[p].key};
      for (int k = 0; k < 7; ++k) row.push_back(FormatNumber(cells[s][p].efficiency[k]));
      md_efficiency.rows.push_back(std::move(row));
    }
  }

  Verdict verdict;
  const std::size_t oe = pipelines.size() - 1;
  double worst_efficiency = 0.0;
  std::string worst_where = "-";
  int beaten = 0, compared = 0;
  for (std::size_t s = 0; s < sigmas.size(); ++s) {
    if (sigmas[s] < 1e-8 || sigmas[s] > 1e-4) continue;
    for (int k = 0; k < 7; ++k) {
      const double e = cells[s][oe].efficiency[k];
      if (!(e <= worst_efficiency)) {
        worst_efficiency = std::isfinite(e) ? e : std::numeric_limits<double>::infinity();
        worst_where = fmt::format("{} at σ = {:g}", kParameterNames[k], sigmas[s]);
      }
      ++compared;
      const double paper = cells[s][0].rmse[k];
      if (cells[s][oe].rmse[k] < paper || !std::isfinite(paper)) ++beaten;
    }
  }
  verdict.Check("output-error RMSE ≤ 1.5 × CRLB for every parameter at every σ in [1e-8, 1e-4]",
                worst_efficiency <= 1.5 && compared > 0,
                fmt::format("worst {:.3g}× ({})", worst_efficiency, worst_where));
  verdict.Check("output-error RMSE below the paper pipeline's everywhere", beaten == compared && compared > 0,
                fmt::format("{}/{} (σ, parameter) cells", beaten, compared));

  std::string markdown = fmt::format(
      "# Noise sweep ({})\n\n"
      "Paper gyroscope, docs/conventions.md §4 multisine, {:g} s at {:g} Hz; {} seeds per noise level (σ = 0 "
      "once). Relative RMSE over the usable trials; CRLB = Cramér–Rao bound on the standard "
      "deviation for the same record (x(t_0) unknown).\n\n## Relative RMSE\n\n",
      common.name, duration_s, rate_hz, common.seeds);
  markdown += md.ToMarkdown() + "\n## Efficiency RMSE / CRLB (1 = efficient)\n\n" +
              md_efficiency.ToMarkdown() + "\n## Pass criterion\n\n" + verdict.ToMarkdown();
  WriteText(common.out / "summary.md", markdown);

  nlohmann::json json;
  json["config"] = CommonConfigJson(common);
  json["config"]["duration_s"] = duration_s;
  json["config"]["rate_hz"] = rate_hz;
  json["config"]["sigmas_rad"] = sigmas;
  json["config"]["skip_s"] = kSkipSeconds;
  for (const Pipeline& p : pipelines) json["config"]["pipelines"].push_back({{"key", p.key}, {"label", p.label}});
  for (int k = 0; k < 7; ++k) json["results"]["crlb_at_unit_sigma"][std::string(kParameterNames[k])] = crlb_unit[k];
  for (std::size_t s = 0; s < sigmas.size(); ++s) {
    for (std::size_t p = 0; p < pipelines.size(); ++p) {
      const Cell& c = cells[s][p];
      nlohmann::json j{{"sigma_rad", sigmas[s]}, {"pipeline", pipelines[p].key}, {"usable", c.usable},
                       {"trials", c.trials}};
      for (int k = 0; k < 7; ++k) {
        const std::string name(kParameterNames[k]);
        j["bias"][name] = c.bias[k];
        j["rmse"][name] = c.rmse[k];
        j["relative_rmse"][name] = c.relative_rmse[k];
        j["efficiency"][name] = c.efficiency[k];
      }
      json["results"]["cells"].push_back(j);
    }
  }
  return FinishExperiment(common, std::move(json), verdict, markdown);
}

}  // namespace
}  // namespace hosmid::experiments

int main(int argc, char** argv) {
  return hosmid::experiments::RunMain("exp_noise_sweep",
                                      [&] { return hosmid::experiments::Run(argc, argv); });
}
