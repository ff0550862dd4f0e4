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

#include <cmath>
#include <limits>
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
#include "experiments/support/study.h"
#include "solvers/cramer_rao_bound.h"

namespace hosmid::experiments {
namespace {

// --- what it studies ------------------------------------------------------------------

struct Spec {
  double duration_s = 6.0;                                     // record length, s
  double rate_hz = 3000.0;                                     // sample rate, Hz
  std::vector<double> sigmas{0.0, 1e-8, 1e-7, 1e-6, 1e-5, 1e-4};  // noise levels 1σ, rad
  void AddOptions(CLI::App* app) {
    app->add_option("--duration", duration_s, "record length, s")->capture_default_str();
    app->add_option("--rate", rate_hz, "sample rate, Hz")->capture_default_str();
    app->add_option("--sigmas", sigmas, "noise levels 1σ, rad")->capture_default_str();
  }
  void Quick(CommonOptions* common) {
    duration_s = 4.0;
    sigmas = {0.0, 1e-6, 1e-4};
    common->seeds = 1;
  }
  void Validate() const { ValidateSigmas("--sigmas", sigmas, false); }
};

// Every pipeline × σ × --seeds (σ = 0 once); output-error last.
PipelineStudy Study(const CommonOptions& common, const Spec& spec) {
  PipelineStudy study;
  study.pipelines = {PaperPipeline(),     Eq9Pipeline(),   Eq11Pipeline(),
                     SeparatedPipeline(), JointPipeline(), OutputErrorPipeline("separated")};
  study.grid.noise = {spec.sigmas, common.seeds, true};
  return study;
}

// --- rows: one per (σ, pipeline) over the usable trials ---------------------------------

struct Cell {
  double sigma = 0.0;
  const Pipeline* pipeline = nullptr;
  ParameterVector bias = ParameterVector::Constant(std::nan(""));
  ParameterVector rmse = ParameterVector::Constant(std::nan(""));
  ParameterVector relative_rmse = ParameterVector::Constant(std::nan(""));
  ParameterVector crlb = ParameterVector::Constant(std::nan(""));  // σ × the unit bound
  ParameterVector relative_crlb = ParameterVector::Constant(std::nan(""));
  ParameterVector efficiency = ParameterVector::Constant(std::nan(""));  // RMSE / CRLB
  int usable = 0;
  int trials = 0;
};

// Cells σ-major: cells[s * pipelines + p].
std::vector<Cell> Cells(const PipelineStudy& study, const PipelineResults& results,
                        const ParameterVector& crlb_unit) {
  const ParameterVector truth = ToVector(Parameters::Paper());
  std::vector<Cell> cells;
  for (std::size_t s = 0; s < study.grid.noise.sigmas_rad.size(); ++s) {
    const std::vector<std::size_t> trials = results.Cell({}, s);
    for (std::size_t p = 0; p < study.pipelines.size(); ++p) {
      Cell c;
      c.sigma = study.grid.noise.sigmas_rad[s];
      c.pipeline = &study.pipelines[p];
      c.crlb = c.sigma * crlb_unit;
      c.relative_crlb = c.crlb.cwiseQuotient(truth.cwiseAbs());
      ErrorMoments moments;
      for (std::size_t i : trials) {
        ++c.trials;
        const PipelineRun& r = results.results[i][p];
        if (r.usable) moments.Add(ToVector(r.summary.estimate.parameters) - truth);
      }
      c.usable = moments.count;
      if (c.usable > 0) {
        c.bias = moments.Mean();
        c.rmse = moments.Rms();
        c.relative_rmse = c.rmse.cwiseQuotient(truth.cwiseAbs());
        if (c.sigma > 0.0) c.efficiency = c.rmse.cwiseQuotient(c.crlb);
      }
      cells.push_back(std::move(c));
    }
  }
  return cells;
}

// --- criteria -------------------------------------------------------------------------

// The (σ ∈ [1e-8, 1e-4]) cells of output-error (the last pipeline) and of the paper's (the first).
std::vector<std::pair<const Cell*, const Cell*>> Compared(const std::vector<Cell>& cells,
                                                          std::size_t pipelines) {
  std::vector<std::pair<const Cell*, const Cell*>> compared;
  for (std::size_t c = 0; c < cells.size(); c += pipelines) {
    if (cells[c].sigma < 1e-8 || cells[c].sigma > 1e-4) continue;
    compared.push_back({&cells[c + pipelines - 1], &cells[c]});
  }
  return compared;
}

std::vector<Criterion<std::vector<Cell>>> Criteria(std::size_t pipelines) {
  return {
      {"output-error RMSE ≤ 1.5 × CRLB for every parameter at every σ in [1e-8, 1e-4]",
       [pipelines](const std::vector<Cell>& cells) {
         double worst = 0.0;
         std::string where = "-";
         int compared = 0;
         for (const auto& [oe, paper] : Compared(cells, pipelines)) {
           for (int k = 0; k < 7; ++k, ++compared) {
             const double e = oe->efficiency[k];
             if (!(e <= worst)) {
               worst = std::isfinite(e) ? e : std::numeric_limits<double>::infinity();
               where = fmt::format("{} at σ = {:g}", kParameterNames[k], oe->sigma);
             }
           }
         }
         return Measured{worst <= 1.5 && compared > 0,
                         fmt::format("worst {:.3g}× ({})", worst, where)};
       }},
      {"output-error RMSE below the paper pipeline's everywhere",
       [pipelines](const std::vector<Cell>& cells) {
         int beaten = 0, compared = 0;
         for (const auto& [oe, paper] : Compared(cells, pipelines)) {
           for (int k = 0; k < 7; ++k, ++compared) {
             if (oe->rmse[k] < paper->rmse[k] || !std::isfinite(paper->rmse[k])) ++beaten;
           }
         }
         return Measured{beaten == compared && compared > 0,
                         fmt::format("{}/{} (σ, parameter) cells", beaten, compared)};
       }},
  };
}

// --- report ---------------------------------------------------------------------------

// summary.csv: long format, one row per (σ, pipeline, parameter).
void WriteSummary(const CommonOptions& common, const std::vector<Cell>& cells) {
  struct Entry {
    const Cell* cell;
    int k;
  };
  std::vector<Entry> entries;
  for (const Cell& c : cells) {
    for (int k = 0; k < 7; ++k) entries.push_back({&c, k});
  }
  auto value = [](ParameterVector Cell::*field) {
    return [field](const Entry& e) { return CsvNumber((e.cell->*field)[e.k]); };
  };
  const Columns<Entry> columns{
      {"sigma_rad", [](const Entry& e) { return CsvNumber(e.cell->sigma); }},
      {"pipeline", [](const Entry& e) { return e.cell->pipeline->key; }},
      {"parameter", [](const Entry& e) { return std::string(kParameterNames[e.k]); }},
      {"usable", [](const Entry& e) { return std::to_string(e.cell->usable); }},
      {"trials", [](const Entry& e) { return std::to_string(e.cell->trials); }},
      {"bias", value(&Cell::bias)},
      {"rmse", value(&Cell::rmse)},
      {"relative_rmse", value(&Cell::relative_rmse)},
      {"crlb", value(&Cell::crlb)},
      {"relative_crlb", value(&Cell::relative_crlb)},
      {"efficiency", value(&Cell::efficiency)}};
  WriteText(common.out / "summary.csv", MakeTable(columns, entries).ToCsv());
}

void WriteTrials(const CommonOptions& common, const PipelineResults& results) {
  Table trials;
  trials.header = {"sigma_rad", "seed", "pipeline", "status"};
  for (std::string_view n : kParameterNames) trials.header.emplace_back(n);
  for (std::size_t i = 0; i < results.points.size(); ++i) {
    for (const PipelineRun& r : results.results[i]) {
      std::vector<std::string> row{CsvNumber(results.points[i].sigma_rad),
                                   std::to_string(results.points[i].seed), r.key,
                                   std::string(ToString(r.summary.status))};
      const ParameterVector est = ToVector(r.summary.estimate.parameters);
      for (int k = 0; k < 7; ++k) row.push_back(CsvNumber(est[k]));
      trials.rows.push_back(std::move(row));
    }
  }
  WriteText(common.out / "trials.csv", trials.ToCsv());
}

// rmse_vs_noise.csv: one row per σ > 0; the relative CRLB per parameter, then the relative
// RMSE and the efficiency per (pipeline, parameter).
void WritePlotData(const CommonOptions& common, const PipelineStudy& study,
                   const std::vector<Cell>& cells) {
  const std::size_t np = study.pipelines.size();
  Table wide;
  wide.header = {"sigma_rad"};
  for (int k = 0; k < 7; ++k) wide.header.push_back(fmt::format("crlb_{}", kParameterNames[k]));
  for (const char* what : {"rel_rmse", "eff"}) {
    for (const Pipeline& p : study.pipelines) {
      for (int k = 0; k < 7; ++k) wide.header.push_back(fmt::format("{}_{}_{}", what, p.key, kParameterNames[k]));
    }
  }
  for (std::size_t c = 0; c < cells.size(); c += np) {
    if (cells[c].sigma <= 0.0) continue;
    std::vector<std::string> row{CsvNumber(cells[c].sigma)};
    for (int k = 0; k < 7; ++k) row.push_back(CsvNumber(cells[c].relative_crlb[k]));
    for (std::size_t p = 0; p < np; ++p) {
      for (int k = 0; k < 7; ++k) row.push_back(CsvNumber(cells[c + p].relative_rmse[k]));
    }
    for (std::size_t p = 0; p < np; ++p) {
      for (int k = 0; k < 7; ++k) row.push_back(CsvNumber(cells[c + p].efficiency[k]));
    }
    wide.rows.push_back(std::move(row));
  }
  WriteText(common.out / "rmse_vs_noise.csv", wide.ToCsv());
}

// rmse_vs_noise.png and efficiency.png: one panel per parameter, the legend in the ninth.
void WritePlots(const CommonOptions& common, const Spec& spec, const PipelineStudy& study) {
  const char* colors[] = {"#d62728", "#ff7f0e", "#bcbd22", "#1f77b4", "#9467bd", "#2ca02c"};
  const std::vector<Pipeline>& pipelines = study.pipelines;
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
        common.seeds, spec.duration_s, spec.rate_hz);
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

// The relative RMSE per (σ, pipeline) under a CRLB row per σ, and the efficiencies.
std::string Tables(const PipelineStudy& study, const std::vector<Cell>& cells) {
  const std::size_t np = study.pipelines.size();
  Table md;
  md.header = {"σ (rad)", "pipeline", "usable"};
  for (std::string_view n : kParameterNames) md.header.emplace_back(n);
  for (std::size_t c = 0; c < cells.size(); c += np) {
    std::vector<std::string> crlb_row{FormatNumber(cells[c].sigma), "**CRLB**", ""};
    for (int k = 0; k < 7; ++k) crlb_row.push_back(FormatPercent(cells[c].relative_crlb[k]));
    md.rows.push_back(crlb_row);
    for (std::size_t p = c; p < c + np; ++p) {
      std::vector<std::string> row{FormatNumber(cells[p].sigma), cells[p].pipeline->key,
                                   fmt::format("{}/{}", cells[p].usable, cells[p].trials)};
      for (int k = 0; k < 7; ++k) row.push_back(FormatPercent(cells[p].relative_rmse[k]));
      md.rows.push_back(std::move(row));
    }
  }
  std::vector<Cell> noisy;
  for (const Cell& c : cells) {
    if (c.sigma > 0.0) noisy.push_back(c);
  }
  Columns<Cell> efficiency{{"σ (rad)", [](const Cell& c) { return FormatNumber(c.sigma); }},
                           {"pipeline", [](const Cell& c) { return c.pipeline->key; }}};
  AddParameterColumns<Cell>(&efficiency, "", [](const Cell& c) { return c.efficiency; }, ShortNumber);
  return md.ToMarkdown() + "\n## Efficiency RMSE / CRLB (1 = efficient)\n\n" +
         MakeTable(efficiency, noisy).ToMarkdown();
}

nlohmann::json Json(const CommonOptions& common, const Spec& spec, const PipelineStudy& study,
                    const ParameterVector& crlb_unit, const std::vector<Cell>& cells) {
  nlohmann::json json;
  json["config"] = CommonConfigJson(common);
  json["config"]["duration_s"] = spec.duration_s;
  json["config"]["rate_hz"] = spec.rate_hz;
  json["config"]["sigmas_rad"] = spec.sigmas;
  json["config"]["skip_s"] = kSkipSeconds;
  json["config"]["pipelines"] = PipelinesConfigJson(study.pipelines, false);
  json["results"]["crlb_at_unit_sigma"] = ParameterObjectJson(crlb_unit);
  for (const Cell& c : cells) {
    json["results"]["cells"].push_back({{"sigma_rad", c.sigma},
                                        {"pipeline", c.pipeline->key},
                                        {"usable", c.usable},
                                        {"trials", c.trials},
                                        {"bias", ParameterObjectJson(c.bias)},
                                        {"rmse", ParameterObjectJson(c.rmse)},
                                        {"relative_rmse", ParameterObjectJson(c.relative_rmse)},
                                        {"efficiency", ParameterObjectJson(c.efficiency)}});
  }
  return json;
}

Report Run(const CommonOptions& common, const Spec& spec) {
  const Parameters truth = Parameters::Paper();
  const TorqueProfile u = MultisineExcitation(UniformTimeGrid(spec.duration_s, spec.rate_hz));
  const SimulationResult clean = SimulateTruth(truth, u);
  const PipelineStudy study = Study(common, spec);
  // The bound at σ = 1 rad; at σ it is σ times this (F ∝ 1/σ²).
  const ParameterVector crlb_unit = CramerRaoBound(truth, u, State4d::Zero(), 1.0).standard_deviations;
  const PipelineResults results = RunPipelineStudy(common, study, {&clean.recording, 1}, truth);
  const std::vector<Cell> cells = Cells(study, results, crlb_unit);
  Report report{Json(common, spec, study, crlb_unit, cells),
                Evaluate(Criteria(study.pipelines.size()), cells), ""};

  WriteSummary(common, cells);
  WriteTrials(common, results);
  WritePlotData(common, study, cells);
  WritePlots(common, spec, study);
  report.markdown = fmt::format(
      "# Noise sweep ({})\n\n"
      "Paper gyroscope, docs/conventions.md §4 multisine, {:g} s at {:g} Hz; {} seeds per noise level (σ = 0 "
      "once). Relative RMSE over the usable trials; CRLB = Cramér–Rao bound on the standard "
      "deviation for the same record (x(t_0) unknown).\n\n## Relative RMSE\n\n",
      common.name, spec.duration_s, spec.rate_hz, common.seeds);
  report.markdown += Tables(study, cells) + "\n## Pass criterion\n\n" + report.verdict.ToMarkdown();
  WriteText(common.out / "summary.md", report.markdown);
  return report;
}

}  // namespace
}  // namespace hosmid::experiments

int main(int argc, char** argv) {
  using namespace hosmid::experiments;
  return RunExperiment<Spec>(
      argc, argv,
      {"exp_noise_sweep",
       "RMSE, bias and efficiency against the CRLB over noise levels and estimators", 50},
      Run);
}
