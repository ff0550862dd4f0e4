// exp_disturbance: the output-error estimator's noise models on records with an unmeasured
// torque disturbance — whether the parameters and, above all, their standard errors hold.
//
// Record: paper gyroscope, docs/conventions.md §4 multisine, --duration s (default 10) at
// --rate Hz (default 3000), angle noise N(0, σ²) with σ = --noise (default 1e-6 rad). The
// torque applied on each channel is the logged command plus white Gaussian noise of
// `level` × that channel's command RMS, a new value per sample held over the sample
// (core/excitation.h WithWhiteTorqueDisturbance from seed + 2, τ1 then τ2); the
// gyroscope is simulated under the applied torques (CVODE, the angle noise from
// std::mt19937_64(seed)) and the record keeps the commands, as `hosmid simulate
// --disturbance` writes it. Grid: level ∈ --levels (default 0.01, 0.02, 0.03) × --seeds
// seeds (default 16; each a different angle noise and disturbance) × noise model ∈
// {output, process}. Each trial is `hosmid identify` (estimators/identify.h Identify with
// the registry's output-error estimator and identify's defaults but --model (default
// nominal, the record's true structure: the study is of the noise model) — the
// offline differentiator of the start, uncertainty) with the noise model forced.
//
// Per (level, noise model, parameter), over the usable trials: bias, RMSE, the relative
// RMSE, the RMS of the reported standard errors and the honesty ratio RMSE / RMS(SE)
// (1 = the standard errors describe the scatter; ≫ 1 = they are optimistic), with the
// usable and successful trials and the median wall time of an identification.
//
// Pass criterion, at every level: (1) with the process noise model every parameter's
// RMSE / RMS(SE) lies in [0.5, 1.8]; (2) its relative RMSE is within h 2e-4, Jy 1e-2,
// Jz 1e-2, k1 4e-2, k2 3.5e-2, k3 6.5e-2, k4 3.5e-2; (3) every process trial ends with
// status success. The output noise model is reported beside it (its white-noise standard
// errors ignore the disturbance: a ratio far above 1 is the point of the study).
//
// --quick: one level (0.02), 2 seeds, 4 s records.
//
// Outputs in --out: results.json, summary.csv, trials.csv, summary.md,
// honesty.{csv,gp,png}.

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/excitation.h"
#include "core/parameters.h"
#include "core/recording.h"
#include "estimators/identify.h"
#include "estimators/output_error.h"
#include "estimators/output_error_details.h"
#include "experiments/support/experiment.h"
#include "experiments/support/pipelines.h"
#include "experiments/support/plots.h"
#include "experiments/support/study.h"
#include "experiments/support/trials.h"
#include "solvers/simulator.h"

namespace hosmid::experiments {
namespace {

// The noise models compared (OutputErrorEstimator::Options::noise_model), the inner axis.
constexpr std::array<const char*, 2> kNoiseModels{"output", "process"};
constexpr std::size_t kProcess = 1;

// The honesty band of criterion (1) and the relative RMSE limits of criterion (2).
constexpr double kHonestyLow = 0.5, kHonestyHigh = 1.8;
ParameterVector RelativeRmseLimits() {
  ParameterVector v;
  v << 2e-4, 1e-2, 1e-2, 4e-2, 3.5e-2, 6.5e-2, 3.5e-2;
  return v;
}

// --- what it studies ------------------------------------------------------------------

struct Spec {
  double duration_s = 10.0;                // record length, s
  double rate_hz = 3000.0;                 // sample rate, Hz
  double sigma = 1e-6;                     // angle noise 1σ, rad
  std::vector<double> levels{0.01, 0.02, 0.03};  // disturbance 1σ / the command's RMS
  // identify --model: the record's true structure by default, so that the study isolates
  // the noise model (under output error identify's selection tries ~20 structures on a
  // disturbed record, minutes per trial); "" = identify's default (auto).
  std::string model = "nominal";
  void AddOptions(CLI::App* app) {
    app->add_option("--duration", duration_s, "record length, s")->capture_default_str();
    app->add_option("--rate", rate_hz, "sample rate, Hz")->capture_default_str();
    app->add_option("--noise", sigma, "angle noise 1σ, rad")->capture_default_str();
    app->add_option("--levels", levels,
                    "torque disturbance levels: white noise 1σ as a fraction of each channel's command RMS")
        ->capture_default_str();
    app->add_option("--model", model, "identify's --model (auto, nominal, groups; empty = identify's default auto)")
        ->capture_default_str();
  }
  // The smoke-test size.
  void Quick(CommonOptions* common) {
    duration_s = 4.0;
    levels = {0.02};
    common->seeds = 2;
  }
  void Validate() const {
    ValidateSigmas("--levels", levels, true);
    ValidateSigmas("--noise", {sigma}, false);
    IdentifyRequest request;
    request.model = model;
    if (std::string why; !request.IsValid(&why)) throw std::invalid_argument("--model: " + why);
  }
};

// --- the trial: one record, one identification ------------------------------------------

struct Fit {
  std::string status;        // ToString(StatusCode)
  std::string message;
  bool usable = false;       // Identification::usable()
  ParameterVector estimate = ParameterVector::Constant(std::nan(""));
  ParameterVector standard_errors = ParameterVector::Constant(std::nan(""));
  std::string noise_model;   // the fit's, from its details
  std::string structure;     // the model structure identified, "nominal" or its groups
  std::array<double, 2> disturbance_rms_nm{std::nan(""), std::nan("")};  // process: estimated, N·m
  int iterations = -1;
  double wall_time_s = std::nan("");  // the Identify call
};

nlohmann::json FitToJson(const Fit& f) {
  return {{"status", f.status},
          {"message", f.message},
          {"usable", f.usable},
          {"estimate", ParameterVectorJson(f.estimate)},
          {"standard_errors", ParameterVectorJson(f.standard_errors)},
          {"noise_model", f.noise_model},
          {"structure", f.structure},
          {"disturbance_rms_nm", {f.disturbance_rms_nm[0], f.disturbance_rms_nm[1]}},
          {"iterations", f.iterations},
          {"wall_time_s", f.wall_time_s}};
}

Fit FitFromJson(const nlohmann::json& j) {
  Fit f;
  f.status = j.at("status").get<std::string>();
  f.message = j.at("message").get<std::string>();
  f.usable = j.at("usable").get<bool>();
  f.estimate = ParameterVectorFromJson(j.at("estimate"));
  f.standard_errors = ParameterVectorFromJson(j.at("standard_errors"));
  f.noise_model = j.at("noise_model").get<std::string>();
  f.structure = j.at("structure").get<std::string>();
  const std::vector<double> rms = TrialDoubles(j.at("disturbance_rms_nm"));
  f.disturbance_rms_nm = {rms.at(0), rms.at(1)};
  f.iterations = j.at("iterations").get<int>();
  f.wall_time_s = TrialDouble(j.at("wall_time_s"));
  return f;
}

// The record of one (level, seed): simulated under the disturbed torques, logging the
// commands `u`.
Recording DisturbedRecord(const Parameters& truth, const TorqueProfile& u, double sigma_rad, double level,
                          std::uint64_t seed) {
  const TorqueProfile applied = WithWhiteTorqueDisturbance(u, level, seed + 2);
  SimulationOptions options;
  options.noise_sigma_rad = sigma_rad;
  options.seed = seed;
  SimulationResult result = Simulate(truth, applied, options);
  result.recording.tau1 = u.tau1;
  result.recording.tau2 = u.tau2;
  return std::move(result.recording);
}

std::string StructureOf(const Summary& s) {
  if (s.model_extensions.empty() && s.model_removed.empty()) return "nominal";
  std::string text = fmt::format("{}", fmt::join(s.model_extensions, "+"));
  for (const std::string& removed : s.model_removed) text += (text.empty() ? "-" : " -") + removed;
  return text;
}

Fit Identified(const Recording& record, const Spec& spec, const char* noise_model) {
  IdentifyRequest request;
  request.estimator = std::string(OutputErrorEstimator::kName);
  request.model = spec.model;
  request.noise_model = noise_model;
  const auto begin = std::chrono::steady_clock::now();
  const Identification id = Identify(std::span<const Recording>(&record, 1), {}, request);
  Fit f;
  f.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  f.status = std::string(ToString(id.summary.status));
  f.message = id.summary.message;
  f.usable = id.usable();
  f.iterations = id.summary.iterations;
  f.structure = StructureOf(id.summary);
  if (f.usable) {
    f.estimate = ToVector(id.summary.estimate.parameters);
    if (id.summary.estimate.standard_errors) f.standard_errors = *id.summary.estimate.standard_errors;
  }
  if (const OutputErrorDetails* d = id.summary.Details<OutputErrorDetails>()) {
    f.noise_model = d->noise_model;
    if (d->disturbance_torque_rms) {
      f.disturbance_rms_nm = {(*d->disturbance_torque_rms)[0], (*d->disturbance_torque_rms)[1]};
    }
  }
  return f;
}

// level × seeds × noise model; both noise models of a seed identify the same record.
GridStudy<Fit> Study(const CommonOptions& common, const Spec& spec, const Parameters& truth,
                     const TorqueProfile& u) {
  Grid grid;
  grid.outer = {{"disturbance level", spec.levels.size()}};
  grid.noise = {{spec.sigma}, common.seeds, false};
  grid.inner = {{"noise model", kNoiseModels.size()}};
  return {"identifications", "identifications", grid,
          [&spec, &truth, &u](const GridPoint& p) {
            const Recording record = DisturbedRecord(truth, u, p.sigma_rad, spec.levels[p.outer[0]], p.seed);
            return Identified(record, spec, kNoiseModels[p.inner[0]]);
          },
          FitToJson, FitFromJson};
}

// --- rows: one per (level, noise model) over the usable trials ---------------------------

struct Cell {
  double level = 0.0;
  std::size_t model = 0;  // index into kNoiseModels
  ParameterVector bias = ParameterVector::Constant(std::nan(""));
  ParameterVector rmse = ParameterVector::Constant(std::nan(""));
  ParameterVector relative_rmse = ParameterVector::Constant(std::nan(""));
  ParameterVector se_rms = ParameterVector::Constant(std::nan(""));   // RMS of the reported SEs
  ParameterVector honesty = ParameterVector::Constant(std::nan(""));  // RMSE / RMS(SE)
  int trials = 0, usable = 0, success = 0, nominal = 0;  // nominal: structures identified as such
  double median_wall_s = std::nan("");
  std::array<double, 2> disturbance_rms_nm{std::nan(""), std::nan("")};  // median estimate
  std::array<double, 2> applied_rms_nm{std::nan(""), std::nan("")};      // level × command RMS
  const char* name() const { return kNoiseModels[model]; }
};

// Cells level-major: cells[l * 2 + m].
std::vector<Cell> Cells(const Spec& spec, const StudyResults<Fit>& results, const TorqueProfile& u) {
  const ParameterVector truth = ToVector(Parameters::Paper());
  const std::array<double, 2> command_rms{RootMeanSquare(u.tau1), RootMeanSquare(u.tau2)};
  std::vector<Cell> cells;
  for (std::size_t l = 0; l < spec.levels.size(); ++l) {
    for (std::size_t m = 0; m < kNoiseModels.size(); ++m) {
      Cell c;
      c.level = spec.levels[l];
      c.model = m;
      c.applied_rms_nm = {c.level * command_rms[0], c.level * command_rms[1]};
      ErrorMoments moments;
      std::vector<ParameterVector> errors;
      std::vector<double> walls, q1, q2;
      for (std::size_t i : results.Cell({l}, 0, {m})) {
        const Fit& f = results.results[i];
        ++c.trials;
        walls.push_back(f.wall_time_s);
        if (f.status == ToString(StatusCode::kSuccess)) ++c.success;
        if (!f.usable) continue;
        if (f.structure == "nominal") ++c.nominal;
        moments.Add(f.estimate - truth);
        errors.push_back(f.standard_errors);
        q1.push_back(f.disturbance_rms_nm[0]);
        q2.push_back(f.disturbance_rms_nm[1]);
      }
      c.usable = moments.count;
      c.median_wall_s = Median(walls);
      c.disturbance_rms_nm = {Median(q1), Median(q2)};
      if (c.usable > 0) {
        c.bias = moments.Mean();
        c.rmse = moments.Rms();
        c.relative_rmse = c.rmse.cwiseQuotient(truth.cwiseAbs());
        c.se_rms = ParameterRootMeanSquare(errors);
        c.honesty = c.rmse.cwiseQuotient(c.se_rms);
      }
      cells.push_back(std::move(c));
    }
  }
  return cells;
}

// --- criteria -------------------------------------------------------------------------

using CellRows = std::vector<Cell>;

std::vector<const Cell*> ProcessCells(const CellRows& cells) {
  std::vector<const Cell*> process;
  for (const Cell& c : cells) {
    if (c.model == kProcess) process.push_back(&c);
  }
  return process;
}

std::vector<Criterion<CellRows>> Criteria() {
  return {
      {fmt::format("process: RMSE / RMS(SE) within [{:g}, {:g}] for every parameter at every level", kHonestyLow,
                   kHonestyHigh),
       [](const CellRows& cells) {
         double low = std::numeric_limits<double>::infinity(), high = 0.0;
         std::string low_at = "-", high_at = "-";
         int compared = 0, missing = 0;
         for (const Cell* c : ProcessCells(cells)) {
           for (int k = 0; k < 7; ++k, ++compared) {
             const double r = c->honesty[k];
             const std::string at = fmt::format("{} at {:g}", kParameterNames[k], c->level);
             if (!std::isfinite(r)) {
               ++missing;
               continue;
             }
             if (r < low) std::tie(low, low_at) = std::pair{r, at};
             if (r > high) std::tie(high, high_at) = std::pair{r, at};
           }
         }
         const bool passed = compared > 0 && missing == 0 && low >= kHonestyLow && high <= kHonestyHigh;
         std::string value = fmt::format("{:.3g} ({}) … {:.3g} ({})", low, low_at, high, high_at);
         if (missing > 0) value += fmt::format("; {} of {} not measured", missing, compared);
         return Measured{passed, value};
       }},
      {"process: relative RMSE within h 2e-4, Jy 1e-2, Jz 1e-2, k1 4e-2, k2 3.5e-2, k3 6.5e-2, k4 3.5e-2 "
       "at every level",
       [](const CellRows& cells) {
         const ParameterVector limits = RelativeRmseLimits();
         double worst = 0.0;
         std::string where = "-";
         bool passed = !ProcessCells(cells).empty();
         for (const Cell* c : ProcessCells(cells)) {
           for (int k = 0; k < 7; ++k) {
             const double used = c->relative_rmse[k] / limits[k];
             passed = passed && used <= 1.0;
             if (!(used <= worst)) {
               worst = std::isfinite(used) ? used : std::numeric_limits<double>::infinity();
               where = fmt::format("{} {} at {:g}", kParameterNames[k], FormatPercent(c->relative_rmse[k]),
                                   c->level);
             }
           }
         }
         return Measured{passed, fmt::format("worst {:.3g} of its limit ({})", worst, where)};
       }},
      {"process: every trial ends with status success",
       [](const CellRows& cells) {
         int success = 0, trials = 0;
         for (const Cell* c : ProcessCells(cells)) {
           success += c->success;
           trials += c->trials;
         }
         return Measured{trials > 0 && success == trials, fmt::format("{}/{} trials", success, trials)};
       }},
  };
}

// --- report ---------------------------------------------------------------------------

// One (cell, parameter) of the long tables.
struct Entry {
  const Cell* cell;
  int k;
};

std::vector<Entry> ParameterEntries(const CellRows& cells) {
  std::vector<Entry> entries;
  for (const Cell& c : cells) {
    for (int k = 0; k < 7; ++k) entries.push_back({&c, k});
  }
  return entries;
}

// summary.csv: long format, one row per (level, noise model, parameter).
void WriteSummary(const CommonOptions& common, const CellRows& cells) {
  const std::vector<Entry> entries = ParameterEntries(cells);
  auto value = [](ParameterVector Cell::*field) {
    return [field](const Entry& e) { return CsvNumber((e.cell->*field)[e.k]); };
  };
  auto count = [](int Cell::*field) {
    return [field](const Entry& e) { return std::to_string(e.cell->*field); };
  };
  const Columns<Entry> columns{
      {"level", [](const Entry& e) { return CsvNumber(e.cell->level); }},
      {"noise_model", [](const Entry& e) { return std::string(e.cell->name()); }},
      {"parameter", [](const Entry& e) { return std::string(kParameterNames[e.k]); }},
      {"trials", count(&Cell::trials)},
      {"usable", count(&Cell::usable)},
      {"success", count(&Cell::success)},
      {"nominal_structure", count(&Cell::nominal)},
      {"median_wall_s", [](const Entry& e) { return CsvNumber(e.cell->median_wall_s); }},
      {"bias", value(&Cell::bias)},
      {"rmse", value(&Cell::rmse)},
      {"relative_rmse", value(&Cell::relative_rmse)},
      {"se_rms", value(&Cell::se_rms)},
      {"rmse_over_se_rms", value(&Cell::honesty)}};
  WriteText(common.out / "summary.csv", MakeTable(columns, entries).ToCsv());
}

void WriteTrials(const CommonOptions& common, const Spec& spec, const StudyResults<Fit>& results) {
  Table trials;
  trials.header = {"level", "seed", "noise_model", "status", "usable", "structure", "fit_noise_model",
                   "iterations", "wall_time_s", "disturbance_rms1_nm", "disturbance_rms2_nm"};
  for (std::string_view n : kParameterNames) trials.header.emplace_back(n);
  for (std::string_view n : kParameterNames) trials.header.push_back(fmt::format("se_{}", n));
  for (std::size_t i = 0; i < results.points.size(); ++i) {
    const GridPoint& p = results.points[i];
    const Fit& f = results.results[i];
    std::vector<std::string> row{CsvNumber(spec.levels[p.outer[0]]), std::to_string(p.seed),
                                 kNoiseModels[p.inner[0]], f.status, f.usable ? "1" : "0", f.structure,
                                 f.noise_model, std::to_string(f.iterations), CsvNumber(f.wall_time_s),
                                 CsvNumber(f.disturbance_rms_nm[0]), CsvNumber(f.disturbance_rms_nm[1])};
    for (int k = 0; k < 7; ++k) row.push_back(CsvNumber(f.estimate[k]));
    for (int k = 0; k < 7; ++k) row.push_back(CsvNumber(f.standard_errors[k]));
    trials.rows.push_back(std::move(row));
  }
  WriteText(common.out / "trials.csv", trials.ToCsv());
}

// honesty.csv (one row per parameter, one column per (noise model, level)) and
// honesty.png: RMSE / RMS(SE) on a log axis over the band of criterion (1).
void WriteHonestyPlot(const CommonOptions& common, const Spec& spec, const CellRows& cells) {
  Table csv;
  csv.header = {"parameter"};
  for (const Cell& c : cells) csv.header.push_back(fmt::format("{}_{:g}", c.name(), c.level));
  for (int k = 0; k < 7; ++k) {
    std::vector<std::string> row{std::string(kParameterNames[k])};
    for (const Cell& c : cells) row.push_back(CsvNumber(c.honesty[k]));
    csv.rows.push_back(std::move(row));
  }
  WriteText(common.out / "honesty.csv", csv.ToCsv());

  const char* reds[] = {"#fc9272", "#ef3b2c", "#a50f15"};
  const char* blues[] = {"#6baed6", "#2171b5", "#08306b"};
  std::string xtics;
  for (int k = 0; k < 7; ++k) xtics += fmt::format("{}'{}' {}", k ? ", " : "", kParameterNames[k], k);
  std::string script = GnuplotPreamble("honesty", 1100, 640);
  script += fmt::format(
      "set title \"Honesty of the standard errors under a torque disturbance: RMSE / RMS(SE)\\n"
      "{} seeds per level, {:g} s at {:g} Hz, {:g} rad angle noise\" noenhanced\n"
      "set ylabel 'RMSE / RMS(reported standard error), log scale'\nset xlabel 'parameter'\n"
      "set logscale y\nset format y '%g'\nset xrange [-0.5:6.5]\nset xtics ({})\n"
      "set key autotitle columnhead outside right top vertical\n"
      "set object 1 rectangle from graph 0, first {:g} to graph 1, first {:g} behind "
      "fillcolor rgb '#d9f0d3' fillstyle solid 0.8 noborder\n",
      common.seeds, spec.duration_s, spec.rate_hz, spec.sigma, xtics, kHonestyLow, kHonestyHigh);
  script += fmt::format("plot 1 with lines lw 1.5 dt 2 lc rgb 'black' title 'honest (1); band [{:g}, {:g}]'",
                        kHonestyLow, kHonestyHigh);
  const double spread = 0.6 / static_cast<double>(std::max<std::size_t>(cells.size(), 1));
  for (std::size_t s = 0; s < cells.size(); ++s) {
    const Cell& c = cells[s];
    if (!c.honesty.array().isFinite().any()) continue;  // gnuplot stops on a series with no point
    const std::size_t shade = (s / kNoiseModels.size()) % 3;
    const double offset = (static_cast<double>(s) - 0.5 * static_cast<double>(cells.size() - 1)) * spread;
    script += fmt::format(
        ", 'honesty.csv' using ($0 + {:.4f}):{} with points pt {} ps 1.6 lc rgb '{}' "
        "title \"{}, level {:g}\" noenhanced",
        offset, s + 2, c.model == kProcess ? 7 : 5, c.model == kProcess ? blues[shade] : reds[shade], c.name(),
        c.level);
  }
  script += "\n";
  RunGnuplot(common.out, "honesty", script);
}

std::string Tables(const CellRows& cells) {
  Columns<Cell> honesty{
      {"level", [](const Cell& c) { return FormatNumber(c.level); }},
      {"noise model", [](const Cell& c) { return std::string(c.name()); }},
      {"usable", [](const Cell& c) { return fmt::format("{}/{}", c.usable, c.trials); }},
      {"success", [](const Cell& c) { return fmt::format("{}/{}", c.success, c.trials); }},
      {"nominal", [](const Cell& c) { return fmt::format("{}/{}", c.nominal, c.usable); }},
      {"median wall (s)", [](const Cell& c) { return FormatNumber(c.median_wall_s); }}};
  AddParameterColumns<Cell>(&honesty, "", [](const Cell& c) { return c.honesty; }, ShortNumber);
  Columns<Cell> relative{{"level", [](const Cell& c) { return FormatNumber(c.level); }},
                         {"noise model", [](const Cell& c) { return std::string(c.name()); }}};
  AddParameterColumns<Cell>(&relative, "", [](const Cell& c) { return c.relative_rmse; }, FormatPercent);
  std::vector<std::string> limit_row{"", "**limit (process)**"};
  for (int k = 0; k < 7; ++k) limit_row.push_back(FormatPercent(RelativeRmseLimits()[k]));
  Table relative_table = MakeTable(relative, cells);
  relative_table.rows.push_back(std::move(limit_row));
  Columns<Cell> disturbance{
      {"level", [](const Cell& c) { return FormatNumber(c.level); }},
      {"applied RMS τ1, τ2 (N·m)",
       [](const Cell& c) {
         return fmt::format("{}, {}", FormatNumber(c.applied_rms_nm[0]), FormatNumber(c.applied_rms_nm[1]));
       }},
      {"estimated, median (N·m)", [](const Cell& c) {
         return fmt::format("{}, {}", FormatNumber(c.disturbance_rms_nm[0]), FormatNumber(c.disturbance_rms_nm[1]));
       }}};
  std::vector<Cell> process;
  for (const Cell* c : ProcessCells(cells)) process.push_back(*c);
  const std::vector<Entry> entries = ParameterEntries(cells);
  const Columns<Entry> details{
      {"level", [](const Entry& e) { return FormatNumber(e.cell->level); }},
      {"noise model", [](const Entry& e) { return std::string(e.cell->name()); }},
      {"parameter", [](const Entry& e) { return std::string(kParameterNames[e.k]); }},
      {"bias", [](const Entry& e) { return FormatNumber(e.cell->bias[e.k]); }},
      {"RMSE", [](const Entry& e) { return FormatNumber(e.cell->rmse[e.k]); }},
      {"RMS(SE)", [](const Entry& e) { return FormatNumber(e.cell->se_rms[e.k]); }},
      {"RMSE / RMS(SE)", [](const Entry& e) { return FormatNumber(e.cell->honesty[e.k]); }},
      {"relative RMSE", [](const Entry& e) { return FormatPercent(e.cell->relative_rmse[e.k]); }}};
  return "## RMSE / RMS(SE) (1 = honest standard errors)\n\n" + MakeTable(honesty, cells).ToMarkdown() +
         "\n## Relative RMSE\n\n" + relative_table.ToMarkdown() +
         "\n## Disturbance torque: applied and estimated by the process noise model\n\n" +
         MakeTable(disturbance, process).ToMarkdown() + "\n## Per parameter\n\n" +
         MakeTable(details, entries).ToMarkdown();
}

nlohmann::json Json(const CommonOptions& common, const Spec& spec, const CellRows& cells) {
  nlohmann::json json;
  json["config"] = CommonConfigJson(common);
  json["config"]["duration_s"] = spec.duration_s;
  json["config"]["rate_hz"] = spec.rate_hz;
  json["config"]["noise_sigma_rad"] = spec.sigma;
  json["config"]["levels"] = spec.levels;
  json["config"]["model"] = spec.model.empty() ? "identify's default" : spec.model;
  json["config"]["noise_models"] = kNoiseModels;
  json["config"]["relative_rmse_limits"] = ParameterObjectJson(RelativeRmseLimits());
  json["config"]["honesty_band"] = {kHonestyLow, kHonestyHigh};
  json["results"]["cells"] = nlohmann::json::array();
  for (const Cell& c : cells) {
    json["results"]["cells"].push_back({{"level", c.level},
                                        {"noise_model", c.name()},
                                        {"trials", c.trials},
                                        {"usable", c.usable},
                                        {"success", c.success},
                                        {"nominal_structure", c.nominal},
                                        {"median_wall_s", c.median_wall_s},
                                        {"bias", ParameterObjectJson(c.bias)},
                                        {"rmse", ParameterObjectJson(c.rmse)},
                                        {"relative_rmse", ParameterObjectJson(c.relative_rmse)},
                                        {"se_rms", ParameterObjectJson(c.se_rms)},
                                        {"rmse_over_se_rms", ParameterObjectJson(c.honesty)},
                                        {"applied_disturbance_rms_nm", c.applied_rms_nm},
                                        {"estimated_disturbance_rms_nm", c.disturbance_rms_nm}});
  }
  return json;
}

Report Run(const CommonOptions& common, const Spec& spec) {
  const Parameters truth = Parameters::Paper();
  const TorqueProfile u = MultisineExcitation(UniformTimeGrid(spec.duration_s, spec.rate_hz));
  const StudyResults<Fit> results = RunStudy(common, Study(common, spec, truth, u));
  const CellRows cells = Cells(spec, results, u);
  Report report{Json(common, spec, cells), Evaluate(Criteria(), cells), ""};

  WriteSummary(common, cells);
  WriteTrials(common, spec, results);
  WriteHonestyPlot(common, spec, cells);
  report.markdown = fmt::format(
      "# Noise models under an unmeasured torque disturbance ({})\n\n"
      "Paper gyroscope, docs/conventions.md §4 multisine, {:g} s at {:g} Hz, angle noise {:g} rad; applied "
      "torque = command + white noise of level × the command's RMS per sample (the record logs the "
      "commands); {} seeds per level. `hosmid identify` (model {}) with the noise model forced. Statistics "
      "over the usable trials; RMS(SE) = RMS of the reported standard errors; `nominal` = usable fits that "
      "kept the nominal structure.\n\n",
      common.name, spec.duration_s, spec.rate_hz, spec.sigma, common.seeds,
      spec.model.empty() ? std::string("identify's default") : spec.model);
  report.markdown += Tables(cells) + "\n## Pass criterion\n\n" + report.verdict.ToMarkdown();
  WriteText(common.out / "summary.md", report.markdown);
  return report;
}

}  // namespace
}  // namespace hosmid::experiments

int main(int argc, char** argv) {
  using namespace hosmid::experiments;
  return RunExperiment<Spec>(
      argc, argv,
      {"exp_disturbance",
       "output and process noise models on records with an unmeasured torque disturbance: RMSE and the "
       "honesty of the standard errors",
       16},
      Run);
}
