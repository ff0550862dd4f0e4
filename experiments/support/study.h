#ifndef HOSMID_EXPERIMENTS_SUPPORT_STUDY_H_
#define HOSMID_EXPERIMENTS_SUPPORT_STUDY_H_

// The declarative runner: an experiment declares WHAT it studies — its spec (options with
// defaults and their --quick size), the grid of its trials (axes × noise levels × seeds),
// the trial (usually the pipelines of experiments/support/pipelines.h on one noisy
// record), the columns of its tables, the criteria of its verdict — and the runner does
// the rest: the command line, expanding the grid into trials on RunTrials (MPI ranks,
// threads, --resume; results identical whatever the ranks and threads), grouping the
// trials of one cell (the same point but for its seed), building the tables from the
// columns, evaluating the criteria into the Verdict, and the common end (results.json
// with the config and the git revision, PASS/FAIL).
//
//   struct Spec {                       // what the experiment studies, with defaults
//     double duration_s = 10.0;         // record length, s
//     void AddOptions(CLI::App* app);   // its options beside the common ones
//     void Quick(CommonOptions* common);  // the --quick size
//     void Validate() const;            // std::invalid_argument on a bad option
//   };
//   Report Run(const CommonOptions& common, const Spec& spec);   // study → rows → report
//   int main(int argc, char** argv) {
//     return RunExperiment<Spec>(argc, argv, {"exp_x", "what it studies", 10}, Run);
//   }
//
// The grid, outermost first: the outer axes (e.g. the excitation or the record), the noise
// levels σ, the seeds of each level (σ = 0 is deterministic: one seed unless declared
// otherwise), the inner axes (e.g. a variant run on the same noisy record). Seed index i
// of a level is the seed base_seed + i (--seed), the same at every level, so the levels
// are paired by seed. docs/experiments.md, "Declaring an experiment", has an example.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "core/parameters.h"
#include "core/recording.h"
#include "experiments/support/experiment.h"
#include "experiments/support/pipelines.h"
#include "experiments/support/plots.h"
#include "experiments/support/trials.h"

namespace hosmid::experiments {

// --- the experiment ------------------------------------------------------------------

/// What an experiment hands the common end: results.json (config, results), the verdict
/// and the Markdown report (printed up to its "## Pass criterion" section).
struct Report {
  nlohmann::json json;
  Verdict verdict;
  std::string markdown;
};

/// The name (results/<name>/, the trial files, the report), the one-line --help
/// description and the default of --seeds.
struct ExperimentInfo {
  std::string name;
  std::string description;
  int default_seeds = 1;
};

/// The engine of RunExperiment: the common options and the experiment's (add_options),
/// parsed from argv; --quick applies `quick`; FinishCommonOptions; `validate`; then
/// `run` and FinishExperiment. Returns the exit code (CLI11's for --help or a parse error).
int RunDeclaredExperiment(int argc, char** argv, const ExperimentInfo& info,
                          const std::function<void(CLI::App*)>& add_options,
                          const std::function<void(CommonOptions*)>& quick,
                          const std::function<void()>& validate,
                          const std::function<Report(const CommonOptions&)>& run);

/// main() of an experiment: RunMain (MPI, errors → exit codes) around
/// RunDeclaredExperiment with `Spec`'s AddOptions, Quick and Validate.
template <class Spec>
int RunExperiment(int argc, char** argv, const ExperimentInfo& info,
                  Report (*run)(const CommonOptions&, const Spec&)) {
  Spec spec;
  return RunMain(info.name, [&] {
    return RunDeclaredExperiment(
        argc, argv, info, [&](CLI::App* app) { spec.AddOptions(app); },
        [&](CommonOptions* common) { spec.Quick(common); }, [&] { spec.Validate(); },
        [&](const CommonOptions& common) { return run(common, spec); });
  });
}

/// Throws std::invalid_argument unless every σ is finite and ≥ 0 (> 0 when `positive`):
/// "<option> must be …, got σ".
void ValidateSigmas(std::string_view option, const std::vector<double>& sigmas, bool positive);

// --- the grid ------------------------------------------------------------------------

/// One axis of the grid: a name (for the reader) and its number of values; the
/// experiment keeps the values, the grid their indices.
struct Axis {
  std::string name;
  std::size_t size = 0;
};

/// The noise levels of a study and the Monte Carlo seeds per level.
struct NoiseLevels {
  std::vector<double> sigmas_rad;  // 1σ Gaussian noise on θ and ψ, rad
  int seeds = 1;                   // seeds per level (base_seed + 0 … seeds − 1)
  bool noiseless_once = true;      // σ = 0 is deterministic: one seed
  /// The seeds of level `noise`.
  int SeedsAt(std::size_t noise) const;
};

/// outer axes × noise levels × seeds × inner axes, outermost first (by default one
/// noiseless level, one seed, no axes: a single trial).
struct Grid {
  std::vector<Axis> outer;
  NoiseLevels noise{{0.0}, 1, true};
  std::vector<Axis> inner;
};

/// One trial of the grid.
struct GridPoint {
  std::vector<std::size_t> outer, inner;  // index along each axis
  std::size_t noise = 0;                  // index into Grid::noise.sigmas_rad
  double sigma_rad = 0.0;
  int seed_index = 0;                     // 0 … seeds − 1 within the level
  std::uint64_t seed = 0;                 // base_seed + seed_index
  std::size_t cell = 0;  // the trials of one cell differ only in their seed
};

/// The trials of `grid` in order (outer axes, noise level, seed, inner axes; the last
/// varies fastest).
std::vector<GridPoint> ExpandGrid(const Grid& grid, std::uint64_t base_seed);

/// The trials of a grid and their results, in trial order.
template <class Result>
struct StudyResults {
  std::vector<GridPoint> points;
  std::vector<Result> results;
  /// The trial indices of every cell, in cell order (each in trial order).
  std::vector<std::vector<std::size_t>> Cells() const;
  /// The trial indices of one cell: outer indices, noise level, inner indices.
  std::vector<std::size_t> Cell(const std::vector<std::size_t>& outer, std::size_t noise,
                                const std::vector<std::size_t>& inner = {}) const;
};

/// A study whose trial is any function of its grid point.
template <class Result>
struct GridStudy {
  std::string stage;  // trial files: letters, digits, '-', '_'
  std::string label;  // progress line
  Grid grid;
  std::function<Result(const GridPoint&)> trial;
  std::function<nlohmann::json(const Result&)> to_json;
  std::function<Result(const nlohmann::json&)> from_json;
};

/// Expands the grid and runs its trials on RunTrials (trials.h).
template <class Result>
StudyResults<Result> RunStudy(const CommonOptions& common, const GridStudy<Result>& study) {
  StudyResults<Result> out;
  out.points = ExpandGrid(study.grid, common.base_seed);
  out.results = RunTrials<Result>(
      common, study.stage, study.label, out.points.size(),
      [&](std::size_t i) { return study.trial(out.points[i]); }, study.to_json,
      study.from_json);
  return out;
}

std::vector<std::vector<std::size_t>> CellsOf(const std::vector<GridPoint>& points);
std::vector<std::size_t> CellOf(const std::vector<GridPoint>& points,
                                const std::vector<std::size_t>& outer, std::size_t noise,
                                const std::vector<std::size_t>& inner);

template <class Result>
std::vector<std::vector<std::size_t>> StudyResults<Result>::Cells() const {
  return CellsOf(points);
}

template <class Result>
std::vector<std::size_t> StudyResults<Result>::Cell(const std::vector<std::size_t>& outer,
                                                    std::size_t noise,
                                                    const std::vector<std::size_t>& inner) const {
  return CellOf(points, outer, noise, inner);
}

// --- the pipelines study -------------------------------------------------------------

/// The common study: `pipelines` (in order; an estimator that refines a start comes after
/// the pipeline it starts from) on every noisy record of the grid — the clean record of
/// the first outer axis (or the only one) with N(0, σ²) noise from the trial's seed
/// (AddNoise). Inner axes are not allowed: the pipelines are the inner loop.
struct PipelineStudy {
  std::string stage = "records";
  std::string label = "records identified";
  std::vector<Pipeline> pipelines;
  Grid grid;
  OutputErrorEstimator::Options output_error = ExperimentOutputErrorOptions(false);
};

/// Per trial, one PipelineRun per pipeline (RunPipelines against `truth`).
using PipelineResults = StudyResults<std::vector<PipelineRun>>;
PipelineResults RunPipelineStudy(const CommonOptions& common, const PipelineStudy& study,
                                 std::span<const Recording> clean, const Parameters& truth);

// --- rows → tables -------------------------------------------------------------------

/// One column of a table: its header and its cell for a row.
template <class Row>
struct Column {
  std::string header;
  std::function<std::string(const Row&)> cell;
};
template <class Row>
using Columns = std::vector<Column<Row>>;

/// The table of `rows` under `columns`.
template <class Row>
Table MakeTable(const Columns<Row>& columns, std::span<const Row> rows) {
  Table table;
  for (const Column<Row>& c : columns) table.header.push_back(c.header);
  for (const Row& row : rows) {
    std::vector<std::string> cells;
    cells.reserve(columns.size());
    for (const Column<Row>& c : columns) cells.push_back(c.cell(row));
    table.rows.push_back(std::move(cells));
  }
  return table;
}
template <class Row>
Table MakeTable(const Columns<Row>& columns, const std::vector<Row>& rows) {
  return MakeTable(columns, std::span<const Row>(rows));
}

/// Seven columns, one per parameter (kParameterNames): header prefix + name + suffix,
/// cell format(value(row)[k]).
template <class Row>
void AddParameterColumns(Columns<Row>* columns, const std::string& prefix,
                         std::function<ParameterVector(const Row&)> value,
                         std::string (*format)(double), const std::string& suffix = "") {
  for (int k = 0; k < 7; ++k) {
    columns->push_back({prefix + std::string(kParameterNames[k]) + suffix,
                        [value, format, k](const Row& row) { return format(value(row)[k]); }});
  }
}

/// FormatNumber(value) at its default 3 significant digits: a cell formatter for
/// AddParameterColumns (a function of one double).
std::string ShortNumber(double value);

// --- rows → verdict ------------------------------------------------------------------

/// What a criterion measured: whether it passed and the figure reported beside it.
struct Measured {
  bool passed = false;
  std::string value;
};

/// One criterion of the pass criterion, over the experiment's rows.
template <class Rows>
struct Criterion {
  std::string description;
  std::function<Measured(const Rows&)> measure;
};

/// Every criterion, in order, as the checks of the verdict.
template <class Rows>
Verdict Evaluate(const std::vector<Criterion<Rows>>& criteria, const Rows& rows) {
  Verdict verdict;
  for (const Criterion<Rows>& c : criteria) {
    const Measured m = c.measure(rows);
    verdict.Check(c.description, m.passed, m.value);
  }
  return verdict;
}

// --- statistics and JSON shared by the studies ----------------------------------------

/// Sums of the errors p̂ − p (or of any vector) and of their squares over the counted
/// trials, in the order added: bias = Σe / n, RMSE = √(Σe² / n) per parameter.
struct ErrorMoments {
  ParameterVector sum = ParameterVector::Zero();
  ParameterVector sum_of_squares = ParameterVector::Zero();
  int count = 0;
  void Add(const ParameterVector& error);
  ParameterVector Mean() const;  // NaN when count = 0
  ParameterVector Rms() const;   // NaN when count = 0
};

/// Per parameter, the median / RMS of the finite values (NaN if none; Median, RootMeanSquare).
ParameterVector ParameterMedian(const std::vector<ParameterVector>& values);
ParameterVector ParameterRootMeanSquare(const std::vector<ParameterVector>& values);

/// {"h": v[0], "Jy": v[1], …} (kParameterNames).
nlohmann::json ParameterObjectJson(const ParameterVector& v);

/// The pipelines of a study for results.json config: key and label, and with `details`
/// the estimator and the differentiator (name, order, discretization, mode).
nlohmann::json PipelinesConfigJson(const std::vector<Pipeline>& pipelines, bool details);

}  // namespace hosmid::experiments

#endif  // HOSMID_EXPERIMENTS_SUPPORT_STUDY_H_
