// exp_paper_tables: the paper's Tables 1 and 2, reproduced, beside our variants.
//
// Record: the paper's gyroscope (Eq. 35) under the docs/conventions.md §4 multisine, 10 s at 3 kHz,
// simulated by CVODE; equation-error windows start at 2.5 s. Table 1 is noiseless;
// Table 2 adds 1e-6 rad 1σ Gaussian noise to θ and ψ, over --seeds seeds (default 10),
// and reports the MEDIAN relative error over seeds per parameter (the RMS over seeds is in
// table2.csv too). Pipelines (experiments/support/pipelines.h):
//   paper        explicit-Euler HOSM (n = 5), h by Eq. 28, Jy, Jz by Eq. 31, A by Eq. 11
//   paper-taylor the same estimator on Livne–Levant Taylor HOSM derivatives
//   joint        exact nonlinear model, all seven parameters in one regression
//   separated    Eqs. 33–34 with exact regressors, h, Jy, Jz from the joint regression
//   output-error nonlinear output-error fit (Ceres) started from separated
//
// Pass criterion: the output-error pipeline beats the paper's published relative error
// on every parameter in both tables (a published 0.000% counts as < 0.0005%, the
// rounding of the table), with the Table 2 figure taken as the median over seeds.
//
// Outputs in --out: results.json, table1.csv, table2.csv, trials.csv, tables.md,
// table1_bars.{csv,gp,png}, table2_bars.{csv,gp,png}.

#include <algorithm>
#include <cmath>
#include <iostream>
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

namespace hosmid::experiments {
namespace {

constexpr double kTable2Sigma = 1e-6;  // rad, 1σ (the paper's Table 2)

std::vector<Pipeline> TablePipelines() {
  return {PaperPipeline(), PaperTaylorPipeline(), JointPipeline(), SeparatedPipeline(),
          OutputErrorPipeline("separated")};
}

nlohmann::json VectorJson(const ParameterVector& v) {
  nlohmann::json j;
  for (int i = 0; i < 7; ++i) j[std::string(kParameterNames[i])] = v[i];
  return j;
}

std::vector<std::string> PercentRow(const std::string& label, const ParameterVector& v) {
  std::vector<std::string> row{label};
  for (int i = 0; i < 7; ++i) row.push_back(FormatPercent(v[i]));
  return row;
}

std::vector<std::string> CsvRow(const std::string& key, const ParameterVector& v) {
  std::vector<std::string> row{key};
  for (int i = 0; i < 7; ++i) row.push_back(CsvNumber(v[i]));
  return row;
}

Table ParameterTable(const std::string& first) {
  Table t;
  t.header.push_back(first);
  for (std::string_view n : kParameterNames) t.header.emplace_back(n);
  return t;
}

int Run(int argc, char** argv) {
  CommonOptions common;
  common.name = "exp_paper_tables";
  double duration_s = 10.0;
  double rate_hz = 3000.0;
  CLI::App app{"Tables 1 and 2 of Brown & Shtessel (2011) reproduced, beside our variants"};
  AddCommonOptions(&app, &common, 10);
  app.add_option("--duration", duration_s, "record length, s")->capture_default_str();
  app.add_option("--rate", rate_hz, "sample rate, Hz")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  if (common.quick) {
    duration_s = 5.0;
    common.seeds = 1;
  }
  FinishCommonOptions(&common);

  const Parameters truth = Parameters::Paper();
  const TorqueProfile u = MultisineExcitation(UniformTimeGrid(duration_s, rate_hz));
  Note(fmt::format("{}: simulating {} s at {} Hz", common.name, duration_s, rate_hz));
  const SimulationResult clean = SimulateTruth(truth, u);
  const std::vector<Pipeline> pipelines = TablePipelines();
  const OutputErrorEstimator::Options output_error = ExperimentOutputErrorOptions(false);

  // Trial 0 is Table 1 (noiseless); trials 1 … seeds are Table 2.
  const std::size_t trials = 1 + static_cast<std::size_t>(common.seeds);
  const std::vector<std::vector<PipelineRun>> runs = RunTrials<std::vector<PipelineRun>>(
      common, "records", "records identified", trials,
      [&](std::size_t i) {
        const Recording record =
            i == 0 ? clean.recording
                   : AddNoise(clean.recording, kTable2Sigma, common.base_seed + (i - 1));
        return RunPipelines(pipelines, record, truth, output_error);
      },
      PipelineRunsToJson, PipelineRunsFromJson);

  // Table 1: the noiseless run; Table 2: median (and RMS) over seeds.
  std::vector<ParameterVector> table1(pipelines.size()), table2_median(pipelines.size()),
      table2_rms(pipelines.size());
  std::vector<int> table2_usable(pipelines.size(), 0);
  for (std::size_t p = 0; p < pipelines.size(); ++p) {
    table1[p] = runs[0][p].relative_error;
    for (int k = 0; k < 7; ++k) {
      std::vector<double> values;
      for (std::size_t i = 1; i < trials; ++i) values.push_back(runs[i][p].relative_error[k]);
      table2_median[p][k] = Median(values);
      table2_rms[p][k] = RootMeanSquare(values);
    }
    for (std::size_t i = 1; i < trials; ++i) table2_usable[p] += runs[i][p].usable ? 1 : 0;
  }

  // Tables (Markdown and CSV).
  Table md1 = ParameterTable("Table 1, noiseless");
  Table md2 = ParameterTable(fmt::format("Table 2, {:g} rad 1σ (median of {} seeds)",
                                         kTable2Sigma, common.seeds));
  md1.rows.push_back(PercentRow("paper, published", PaperTable1RelativeErrors()));
  md2.rows.push_back(PercentRow("paper, published", PaperTable2RelativeErrors()));
  Table csv1 = ParameterTable("pipeline");
  Table csv2 = ParameterTable("pipeline");
  csv2.header.insert(csv2.header.begin() + 1, "statistic");
  csv1.rows.push_back(CsvRow("paper-published", PaperTable1RelativeErrors()));
  {
    auto row = CsvRow("paper-published", PaperTable2RelativeErrors());
    row.insert(row.begin() + 1, "published");
    csv2.rows.push_back(row);
  }
  for (std::size_t p = 0; p < pipelines.size(); ++p) {
    const std::string label = fmt::format("{} ({})", pipelines[p].key, pipelines[p].label);
    md1.rows.push_back(PercentRow(label, table1[p]));
    md2.rows.push_back(PercentRow(label, table2_median[p]));
    csv1.rows.push_back(CsvRow(pipelines[p].key, table1[p]));
    auto median = CsvRow(pipelines[p].key, table2_median[p]);
    median.insert(median.begin() + 1, "median");
    auto rms = CsvRow(pipelines[p].key, table2_rms[p]);
    rms.insert(rms.begin() + 1, "rms");
    csv2.rows.push_back(median);
    csv2.rows.push_back(rms);
  }
  WriteText(common.out / "table1.csv", csv1.ToCsv());
  WriteText(common.out / "table2.csv", csv2.ToCsv());

  // Every trial, for re-analysis.
  Table trial_csv;
  trial_csv.header = {"trial", "sigma_rad", "seed", "pipeline", "status", "wall_time_s"};
  for (std::string_view n : kParameterNames) trial_csv.header.push_back("rel_" + std::string(n));
  for (std::string_view n : kParameterNames) trial_csv.header.push_back("est_" + std::string(n));
  trial_csv.header.push_back("message");
  for (std::size_t i = 0; i < trials; ++i) {
    for (const PipelineRun& r : runs[i]) {
      std::vector<std::string> row{std::to_string(i), CsvNumber(i == 0 ? 0.0 : kTable2Sigma),
                                   i == 0 ? "-" : std::to_string(common.base_seed + (i - 1)),
                                   r.key, std::string(ToString(r.summary.status)),
                                   CsvNumber(r.wall_time_s)};
      for (int k = 0; k < 7; ++k) row.push_back(CsvNumber(r.relative_error[k]));
      const ParameterVector est = ToVector(r.summary.estimate.parameters);
      for (int k = 0; k < 7; ++k) row.push_back(CsvNumber(est[k]));
      row.push_back(r.summary.message);
      trial_csv.rows.push_back(std::move(row));
    }
  }
  WriteText(common.out / "trials.csv", trial_csv.ToCsv());

  // Bar charts.
  std::vector<BarSeries> bars1{{"paper, published", PaperTable1RelativeErrors()}};
  std::vector<BarSeries> bars2{{"paper, published", PaperTable2RelativeErrors()}};
  for (std::size_t p = 0; p < pipelines.size(); ++p) {
    bars1.push_back({pipelines[p].key, table1[p]});
    bars2.push_back({pipelines[p].key, table2_median[p]});
  }
  WriteRelativeErrorBarChart(common.out, "table1_bars",
                             "Table 1 (noiseless): relative error per parameter", bars1);
  WriteRelativeErrorBarChart(
      common.out, "table2_bars",
      fmt::format("Table 2 ({:g} rad noise): median relative error over {} seeds", kTable2Sigma,
                  common.seeds),
      bars2);

  // Pass criterion: output-error beats every published figure.
  Verdict verdict;
  const std::size_t oe = pipelines.size() - 1;
  for (int table = 1; table <= 2; ++table) {
    const ParameterVector published =
        table == 1 ? PaperTable1RelativeErrors() : PaperTable2RelativeErrors();
    const ParameterVector& ours = table == 1 ? table1[oe] : table2_median[oe];
    for (int k = 0; k < 7; ++k) {
      const double bound = std::max(published[k], 5e-6);  // 0.000% means < 0.0005%
      verdict.Check(fmt::format("Table {}: output-error {} error below published {}", table,
                                kParameterNames[k], FormatPercent(published[k])),
                    ours[k] < bound, FormatPercent(ours[k]));
    }
  }

  std::string markdown = fmt::format(
      "# Tables 1 and 2 reproduced ({})\n\n"
      "Paper gyroscope (Eq. 35), docs/conventions.md §4 multisine, {:g} s at {:g} Hz, equation-error "
      "window from {:g} s. Relative error |p̂ − p| / |p|.\n\n",
      common.name, duration_s, rate_hz, kSkipSeconds);
  markdown += md1.ToMarkdown() + "\n" + md2.ToMarkdown() + "\n";
  markdown += fmt::format(
      "Table 2 is the median over {} noise seeds (seeds {}…{}); RMS over seeds in "
      "table2.csv. Usable estimates per pipeline: ",
      common.seeds, common.base_seed, common.base_seed + common.seeds - 1);
  for (std::size_t p = 0; p < pipelines.size(); ++p) {
    markdown += fmt::format("{}{} {}/{}", p ? ", " : "", pipelines[p].key, table2_usable[p],
                            common.seeds);
  }
  markdown += ".\n\n## Pass criterion\n\n" + verdict.ToMarkdown();
  WriteText(common.out / "tables.md", markdown);

  nlohmann::json json;
  json["config"] = CommonConfigJson(common);
  json["config"]["duration_s"] = duration_s;
  json["config"]["rate_hz"] = rate_hz;
  json["config"]["skip_s"] = kSkipSeconds;
  json["config"]["table2_sigma_rad"] = kTable2Sigma;
  json["config"]["table2_statistic"] = "median over seeds";
  json["config"]["truth"] = VectorJson(ToVector(truth));
  for (const Pipeline& p : pipelines) {
    json["config"]["pipelines"].push_back(
        {{"key", p.key}, {"label", p.label}, {"estimator", p.estimator},
         {"differentiator", p.differentiator.name}, {"order", p.differentiator.order},
         {"discretization", std::string(ToString(p.differentiator.discretization))},
         {"mode", std::string(ToString(p.differentiator.mode))}});
  }
  json["results"]["published"]["table1"] = VectorJson(PaperTable1RelativeErrors());
  json["results"]["published"]["table2"] = VectorJson(PaperTable2RelativeErrors());
  for (std::size_t p = 0; p < pipelines.size(); ++p) {
    nlohmann::json& j = json["results"]["pipelines"][pipelines[p].key];
    j["table1_relative_error"] = VectorJson(table1[p]);
    j["table1_status"] = std::string(ToString(runs[0][p].summary.status));
    j["table1_message"] = runs[0][p].summary.message;
    j["table1_estimate"] = VectorJson(ToVector(runs[0][p].summary.estimate.parameters));
    j["table2_median_relative_error"] = VectorJson(table2_median[p]);
    j["table2_rms_relative_error"] = VectorJson(table2_rms[p]);
    j["table2_usable"] = table2_usable[p];
  }
  return FinishExperiment(common, std::move(json), verdict, markdown);
}

}  // namespace
}  // namespace hosmid::experiments

int main(int argc, char** argv) {
  return hosmid::experiments::RunMain("exp_paper_tables",
                                      [&] { return hosmid::experiments::Run(argc, argv); });
}
