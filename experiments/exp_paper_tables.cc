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

namespace hosmid::experiments {
namespace {

constexpr double kTable2Sigma = 1e-6;  // rad, 1σ (the paper's Table 2)

// --- what it studies ------------------------------------------------------------------

struct Spec {
  double duration_s = 10.0;  // record length, s
  double rate_hz = 3000.0;   // sample rate, Hz
  void AddOptions(CLI::App* app) {
    app->add_option("--duration", duration_s, "record length, s")->capture_default_str();
    app->add_option("--rate", rate_hz, "sample rate, Hz")->capture_default_str();
  }
  void Quick(CommonOptions* common) {
    duration_s = 5.0;
    common->seeds = 1;
  }
  void Validate() const {}
};

// The five pipelines × {noiseless (Table 1), 1e-6 rad (Table 2)} × --seeds (σ = 0 once).
PipelineStudy Study(const CommonOptions& common) {
  PipelineStudy study;
  study.pipelines = {PaperPipeline(), PaperTaylorPipeline(), JointPipeline(), SeparatedPipeline(),
                     OutputErrorPipeline("separated")};
  study.grid.noise = {{0.0, kTable2Sigma}, common.seeds, true};
  return study;
}

// --- rows -----------------------------------------------------------------------------

// One line of a table: a pipeline (or the published figures), a statistic, 7 values.
struct Line {
  std::string key;        // CSV
  std::string label;      // Markdown
  std::string statistic;  // table2.csv only
  ParameterVector relative;
};

// One pipeline over the study: Table 1 (the noiseless trial), Table 2 (the noisy seeds).
struct PipelineRow {
  const Pipeline* pipeline = nullptr;
  const PipelineRun* noiseless = nullptr;
  ParameterVector table1, table2_median, table2_rms;
  int table2_usable = 0;
};

std::vector<PipelineRow> Rows(const PipelineStudy& study, const PipelineResults& results) {
  const std::vector<std::size_t> noiseless = results.Cell({}, 0), noisy = results.Cell({}, 1);
  std::vector<PipelineRow> rows;
  for (std::size_t p = 0; p < study.pipelines.size(); ++p) {
    PipelineRow row{&study.pipelines[p], &results.results[noiseless.front()][p], {}, {}, {}, 0};
    row.table1 = row.noiseless->relative_error;
    std::vector<ParameterVector> errors;
    for (std::size_t i : noisy) {
      errors.push_back(results.results[i][p].relative_error);
      row.table2_usable += results.results[i][p].usable ? 1 : 0;
    }
    row.table2_median = ParameterMedian(errors);
    row.table2_rms = ParameterRootMeanSquare(errors);
    rows.push_back(std::move(row));
  }
  return rows;
}

// --- criteria -------------------------------------------------------------------------

// Output-error (the last pipeline) below every published figure of both tables.
std::vector<Criterion<std::vector<PipelineRow>>> Criteria() {
  std::vector<Criterion<std::vector<PipelineRow>>> criteria;
  for (int table = 1; table <= 2; ++table) {
    const ParameterVector published =
        table == 1 ? PaperTable1RelativeErrors() : PaperTable2RelativeErrors();
    for (int k = 0; k < 7; ++k) {
      criteria.push_back(
          {fmt::format("Table {}: output-error {} error below published {}", table,
                       kParameterNames[k], FormatPercent(published[k])),
           [table, k, published](const std::vector<PipelineRow>& rows) {
             const PipelineRow& oe = rows.back();
             const double ours = table == 1 ? oe.table1[k] : oe.table2_median[k];
             const double bound = std::max(published[k], 5e-6);  // 0.000% means < 0.0005%
             return Measured{ours < bound, FormatPercent(ours)};
           }});
    }
  }
  return criteria;
}

// --- report ---------------------------------------------------------------------------

Columns<Line> LineColumns(const std::string& first, bool statistic, bool markdown) {
  Columns<Line> columns{{first, [markdown](const Line& l) { return markdown ? l.label : l.key; }}};
  if (statistic) columns.push_back({"statistic", [](const Line& l) { return l.statistic; }});
  AddParameterColumns<Line>(&columns, "", [](const Line& l) { return l.relative; },
                            markdown ? FormatPercent : CsvNumber);
  return columns;
}

// Table 1 and Table 2 as Markdown (returned) and CSV.
std::string WriteTables(const CommonOptions& common, const std::vector<PipelineRow>& rows) {
  std::vector<Line> table1{{"paper-published", "paper, published", "", PaperTable1RelativeErrors()}};
  std::vector<Line> table2{{"paper-published", "paper, published", "published",
                            PaperTable2RelativeErrors()}};
  std::vector<Line> table2_csv = table2;
  for (const PipelineRow& r : rows) {
    const std::string& key = r.pipeline->key;
    const std::string label = fmt::format("{} ({})", key, r.pipeline->label);
    table1.push_back({key, label, "", r.table1});
    table2.push_back({key, label, "median", r.table2_median});
    table2_csv.push_back({key, label, "median", r.table2_median});
    table2_csv.push_back({key, label, "rms", r.table2_rms});
  }
  WriteText(common.out / "table1.csv", MakeTable(LineColumns("pipeline", false, false), table1).ToCsv());
  WriteText(common.out / "table2.csv", MakeTable(LineColumns("pipeline", true, false), table2_csv).ToCsv());
  const std::string title2 = fmt::format("Table 2, {:g} rad 1σ (median of {} seeds)", kTable2Sigma,
                                         common.seeds);
  return MakeTable(LineColumns("Table 1, noiseless", false, true), table1).ToMarkdown() + "\n" +
         MakeTable(LineColumns(title2, false, true), table2).ToMarkdown() + "\n";
}

// trials.csv: every pipeline run of every trial, for re-analysis.
void WriteTrials(const CommonOptions& common, const PipelineResults& results) {
  struct TrialRun {
    std::size_t trial;
    const GridPoint* point;
    const PipelineRun* run;
  };
  std::vector<TrialRun> runs;
  for (std::size_t i = 0; i < results.points.size(); ++i) {
    for (const PipelineRun& r : results.results[i]) runs.push_back({i, &results.points[i], &r});
  }
  Columns<TrialRun> columns{
      {"trial", [](const TrialRun& t) { return std::to_string(t.trial); }},
      {"sigma_rad", [](const TrialRun& t) { return CsvNumber(t.point->sigma_rad); }},
      {"seed", [](const TrialRun& t) {
         return t.point->sigma_rad == 0.0 ? std::string("-") : std::to_string(t.point->seed);
       }},
      {"pipeline", [](const TrialRun& t) { return t.run->key; }},
      {"status", [](const TrialRun& t) { return std::string(ToString(t.run->summary.status)); }},
      {"wall_time_s", [](const TrialRun& t) { return CsvNumber(t.run->wall_time_s); }}};
  AddParameterColumns<TrialRun>(&columns, "rel_", [](const TrialRun& t) { return t.run->relative_error; },
                                CsvNumber);
  AddParameterColumns<TrialRun>(
      &columns, "est_", [](const TrialRun& t) { return ToVector(t.run->summary.estimate.parameters); },
      CsvNumber);
  columns.push_back({"message", [](const TrialRun& t) { return t.run->summary.message; }});
  WriteText(common.out / "trials.csv", MakeTable(columns, runs).ToCsv());
}

void WriteBarCharts(const CommonOptions& common, const std::vector<PipelineRow>& rows) {
  std::vector<BarSeries> bars1{{"paper, published", PaperTable1RelativeErrors()}};
  std::vector<BarSeries> bars2{{"paper, published", PaperTable2RelativeErrors()}};
  for (const PipelineRow& r : rows) {
    bars1.push_back({r.pipeline->key, r.table1});
    bars2.push_back({r.pipeline->key, r.table2_median});
  }
  WriteRelativeErrorBarChart(common.out, "table1_bars",
                             "Table 1 (noiseless): relative error per parameter", bars1);
  WriteRelativeErrorBarChart(
      common.out, "table2_bars",
      fmt::format("Table 2 ({:g} rad noise): median relative error over {} seeds", kTable2Sigma,
                  common.seeds),
      bars2);
}

nlohmann::json Json(const CommonOptions& common, const Spec& spec, const PipelineStudy& study,
                    const std::vector<PipelineRow>& rows) {
  nlohmann::json json;
  json["config"] = CommonConfigJson(common);
  json["config"]["duration_s"] = spec.duration_s;
  json["config"]["rate_hz"] = spec.rate_hz;
  json["config"]["skip_s"] = kSkipSeconds;
  json["config"]["table2_sigma_rad"] = kTable2Sigma;
  json["config"]["table2_statistic"] = "median over seeds";
  json["config"]["truth"] = ParameterObjectJson(ToVector(Parameters::Paper()));
  json["config"]["pipelines"] = PipelinesConfigJson(study.pipelines, true);
  json["results"]["published"]["table1"] = ParameterObjectJson(PaperTable1RelativeErrors());
  json["results"]["published"]["table2"] = ParameterObjectJson(PaperTable2RelativeErrors());
  for (const PipelineRow& r : rows) {
    nlohmann::json& j = json["results"]["pipelines"][r.pipeline->key];
    j["table1_relative_error"] = ParameterObjectJson(r.table1);
    j["table1_status"] = std::string(ToString(r.noiseless->summary.status));
    j["table1_message"] = r.noiseless->summary.message;
    j["table1_estimate"] = ParameterObjectJson(ToVector(r.noiseless->summary.estimate.parameters));
    j["table2_median_relative_error"] = ParameterObjectJson(r.table2_median);
    j["table2_rms_relative_error"] = ParameterObjectJson(r.table2_rms);
    j["table2_usable"] = r.table2_usable;
  }
  return json;
}

Report Run(const CommonOptions& common, const Spec& spec) {
  const Parameters truth = Parameters::Paper();
  const TorqueProfile u = MultisineExcitation(UniformTimeGrid(spec.duration_s, spec.rate_hz));
  Note(fmt::format("{}: simulating {} s at {} Hz", common.name, spec.duration_s, spec.rate_hz));
  const SimulationResult clean = SimulateTruth(truth, u);
  const PipelineStudy study = Study(common);
  const PipelineResults results = RunPipelineStudy(common, study, {&clean.recording, 1}, truth);
  const std::vector<PipelineRow> rows = Rows(study, results);
  Report report{Json(common, spec, study, rows), Evaluate(Criteria(), rows), ""};

  WriteTrials(common, results);
  WriteBarCharts(common, rows);
  std::string& markdown = report.markdown;
  markdown = fmt::format(
      "# Tables 1 and 2 reproduced ({})\n\n"
      "Paper gyroscope (Eq. 35), docs/conventions.md §4 multisine, {:g} s at {:g} Hz, equation-error "
      "window from {:g} s. Relative error |p̂ − p| / |p|.\n\n",
      common.name, spec.duration_s, spec.rate_hz, kSkipSeconds);
  markdown += WriteTables(common, rows);
  markdown += fmt::format(
      "Table 2 is the median over {} noise seeds (seeds {}…{}); RMS over seeds in "
      "table2.csv. Usable estimates per pipeline: ",
      common.seeds, common.base_seed, common.base_seed + common.seeds - 1);
  for (std::size_t p = 0; p < rows.size(); ++p) {
    markdown += fmt::format("{}{} {}/{}", p ? ", " : "", rows[p].pipeline->key, rows[p].table2_usable,
                            common.seeds);
  }
  markdown += ".\n\n## Pass criterion\n\n" + report.verdict.ToMarkdown();
  WriteText(common.out / "tables.md", markdown);
  return report;
}

}  // namespace
}  // namespace hosmid::experiments

int main(int argc, char** argv) {
  using namespace hosmid::experiments;
  return RunExperiment<Spec>(
      argc, argv,
      {"exp_paper_tables",
       "Tables 1 and 2 of Brown & Shtessel (2011) reproduced, beside our variants", 10},
      Run);
}
