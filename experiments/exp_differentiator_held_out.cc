// exp_differentiator_held_out: the automatic L of the HOSM differentiator on records that
// were not looked at while its time-varying L(t) rule was developed (docs/differentiators.md,
// "Held-out records"), and, for the one record it misses, where the error comes from.
//
// Records (CVODE truth, noiseless; docs/conventions.md §4 multisine unless stated):
//  - the paper's gyroscope at 2 kHz, 8 s, started in motion x0 = (−3e-3, 2e-2, 1e-3, −1.5e-2);
//  - the paper's gyroscope at 4 kHz, 5 s, started in motion x0 = (1e-3, −5e-3, 4e-3, 1e-2);
//  - another gyroscope (h 0.3, Jy 1.1e-3, Jz 1.4e-3, k 6e-3/2e-3/5e-3/2.5e-3: nutation
//    242 rad/s, 38 Hz) at 2.5 kHz, 6 s, rates out of balance x0 = (1e-3, 8e-3, −2e-3, −6e-3);
//  - the paper's gyroscope under torque pulses, 3 kHz, 5 s, at rest.
// Differentiator: Levant order 5 (DifferentiateRecording), in five settings: the automatic
// L (default; DifferentiateRecording turns L(t) off under step torques), L(t) forced on,
// one constant L (profile off), forward–backward, and the paper's explicit Euler. Score:
// relative RMS of θ̇, ψ̇ pooled, RMS(ẑ1 − ḟ) / RMS(ḟ), against the smooth-equivalent truth
// (SmoothDerivativeTruth), over the valid window from 2.5 s for the multisines (their
// fade-in) and over the whole valid window for the pulses (as for the large-deflection
// manoeuvre of tests/core/differentiator_accuracy_test.cc).
//
// Study on the other gyroscope: the same score per half second from 2.5 s for the
// automatic L(t), the unrefined profile at safety factors 30, 10, … (÷3) down to 0.0015,
// and constant L = 1e10, 1e9, …, 1e3 rad/s⁶: the best of these per window is an oracle
// that picks L with the truth.
//
// Pass criterion: (1) on both records of the paper's gyroscope in motion the automatic
// L(t) meets the target of the records it was developed on: rates ≤ 1e-5 and ≥ 10× better
// than Euler; (2) the other gyroscope's miss is the differentiator's limit, not the
// rule's: in every window the automatic L(t) is within 3× of the oracle (one step of the
// refinement's 3^j grid), and over [2.5 s, 3 s) even the oracle stays above 5e-5.
//
// Outputs in --out: results.json, held_out.md, records.csv, windows.csv, windows.{gp,png}.
// --quick runs the same (about ten seconds of CPU).

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/differentiate_recording.h"
#include "core/differentiator.h"
#include "core/excitation.h"
#include "core/parameters.h"
#include "experiments/support/experiment.h"
#include "experiments/support/pipelines.h"
#include "experiments/support/plots.h"
#include "experiments/support/study.h"
#include "experiments/support/trials.h"

namespace hosmid::experiments {
namespace {

// The target of the records the L(t) rule was developed on (docs/differentiators.md).
constexpr double kRateTarget = 1e-5;
constexpr double kEulerRatioTarget = 10.0;
// The oracle check: within one step of the refinement's 3^j grid, and above 5e-5 in the
// first window (the level the study found out of reach there).
constexpr double kOracleRatio = 3.0;
constexpr double kFirstWindowFloor = 5e-5;
// The study's windows: half seconds from kSkipSeconds to the end of the 6 s record.
constexpr double kWindowSeconds = 0.5;

struct HeldOutRecord {
  std::string key, label;
  Parameters parameters;
  std::string excitation;
  double rate_hz, duration_s;
  Eigen::Vector4d initial_state;
  double skip_s;  // scored from t0 + skip_s: the multisines' fade-in, s
  bool targeted;  // pass criterion (1) applies
};

// h, Jy, Jz, k1..k4 of another gyroscope (nutation 242 rad/s, 38 Hz).
Parameters OtherGyroscope() {
  return FromVector((ParameterVector() << 0.3, 1.1e-3, 1.4e-3, 6e-3, 2e-3, 5e-3, 2.5e-3).finished());
}

std::vector<HeldOutRecord> Records() {
  const Parameters paper = Parameters::Paper();
  return {
      {"2khz-motion", "multisine 2 kHz, 8 s, in motion", paper, "multisine", 2000.0, 8.0,
       Eigen::Vector4d(-3e-3, 2e-2, 1e-3, -1.5e-2), kSkipSeconds, true},
      {"4khz-motion", "multisine 4 kHz, 5 s, in motion", paper, "multisine", 4000.0, 5.0,
       Eigen::Vector4d(1e-3, -5e-3, 4e-3, 1e-2), kSkipSeconds, true},
      {"other-gyroscope", "another gyroscope (38 Hz nutation), 2.5 kHz, 6 s, rates out of balance",
       OtherGyroscope(), "multisine", 2500.0, 6.0, Eigen::Vector4d(1e-3, 8e-3, -2e-3, -6e-3),
       kSkipSeconds, false},
      {"pulses", "torque pulses 3 kHz, 5 s, at rest", paper, "pulses", 3000.0, 5.0,
       Eigen::Vector4d::Zero(), 0.0, false},
  };
}
constexpr std::size_t kOtherGyroscope = 2;  // index in Records()

struct Setting {
  std::string key, label;
  DifferentiatorOptions options;
};

std::vector<Setting> Settings() {
  DifferentiatorOptions automatic;  // levant 5, Taylor, causal, automatic L, profile auto
  DifferentiatorOptions on = automatic;
  on.hosm.lipschitz_profile = LipschitzProfileUse::kOn;
  DifferentiatorOptions constant = automatic;
  constant.hosm.lipschitz_profile = LipschitzProfileUse::kOff;
  DifferentiatorOptions forward_backward = automatic;
  forward_backward.mode = DifferentiationMode::kForwardBackward;
  DifferentiatorOptions euler = automatic;
  euler.hosm.discretization = Discretization::kEuler;
  return {{"automatic", "automatic L(t)", automatic},
          {"profile-on", "L(t) forced on", on},
          {"constant", "constant L", constant},
          {"forward-backward", "forward-backward", forward_backward},
          {"euler", "Euler", euler}};
}
constexpr std::size_t kAutomatic = 0, kEuler = 4;  // indices in Settings()

// The study's candidates on the other gyroscope: the automatic L(t) first, then the
// unrefined profile at several safety factors, then constant L.
std::vector<Setting> StudyCandidates() {
  std::vector<Setting> candidates{Settings()[kAutomatic]};
  for (double safety = 30.0; safety > 1e-3; safety /= 3.0) {
    Setting s{fmt::format("profile-x{:.3g}", safety), fmt::format("profile x {:.3g}", safety), {}};
    s.options.hosm.lipschitz_profile = LipschitzProfileUse::kOn;
    s.options.hosm.refine_lipschitz = false;
    s.options.hosm.lipschitz_safety_factor = safety;
    candidates.push_back(std::move(s));
  }
  for (double lipschitz = 1e10; lipschitz > 1e2; lipschitz /= 10.0) {
    Setting s{fmt::format("L{:.0e}", lipschitz), fmt::format("L = {:.0e}", lipschitz), {}};
    s.options.hosm.lipschitz = lipschitz;
    candidates.push_back(std::move(s));
  }
  return candidates;
}

struct Truth {
  SimulationResult simulation;
  SmoothDerivatives smooth;
  double skip_s = 0.0;  // HeldOutRecord::skip_s
};

// Relative RMS rate error (θ̇, ψ̇ pooled) over the samples k ≥ begin with
// t_k < end_s, k < end.
double RateError(const DifferentiatedDataset& d, const Truth& truth, std::size_t begin,
                 std::size_t end, double end_s) {
  double error = 0.0, norm = 0.0;
  for (std::size_t k = begin; k < end && d.t[k] < end_s; ++k) {
    const double theta = truth.smooth.theta_d[k], psi = truth.smooth.psi_d[k];
    error += std::pow(d.x[k][1] - theta, 2) + std::pow(d.x[k][3] - psi, 2);
    norm += theta * theta + psi * psi;
  }
  return std::sqrt(error / norm);
}

// The score of a record: over the valid window from t0 + skip_s.
double RecordRateError(const DifferentiatedDataset& d, const Truth& truth) {
  const std::size_t begin = std::max(d.valid_begin, FirstIndexAfter(d.t, truth.skip_s));
  return RateError(d, truth, begin, d.valid_end, std::numeric_limits<double>::infinity());
}

// The study's score: per half second from kSkipSeconds (the whole record, valid or not).
std::vector<double> WindowRateErrors(const DifferentiatedDataset& d, const Truth& truth,
                                     const std::vector<double>& window_starts) {
  std::vector<double> row;
  for (double t0 : window_starts) {
    row.push_back(RateError(d, truth, FirstIndexAfter(d.t, t0), d.size(), t0 + kWindowSeconds));
  }
  return row;
}

struct StudyResult {
  std::vector<double> window_starts;      // s
  std::vector<std::vector<double>> rows;  // per candidate, per window
  std::vector<double> best;               // per window, over every candidate but the first
  std::vector<std::size_t> best_candidate;
};

StudyResult RunWindowStudy(const Truth& truth, const std::vector<Setting>& candidates,
                     const CommonOptions& common) {
  StudyResult s;
  const double duration = truth.simulation.recording.t.back();
  for (double t0 = kSkipSeconds; t0 < duration - 1e-9; t0 += kWindowSeconds) {
    s.window_starts.push_back(t0);
  }
  Grid grid;
  grid.inner = {{"candidate", candidates.size()}};
  s.rows = RunStudy<std::vector<double>>(
               common, {"study", "study candidates", grid,
                        [&](const GridPoint& p) {
                          const DifferentiatedDataset d = DifferentiateRecording(
                              truth.simulation.recording, candidates[p.inner[0]].options);
                          return WindowRateErrors(d, truth, s.window_starts);
                        },
                        [](const std::vector<double>& row) { return nlohmann::json(row); },
                        TrialDoubles})
               .results;
  s.best.assign(s.window_starts.size(), std::numeric_limits<double>::infinity());
  s.best_candidate.assign(s.window_starts.size(), 0);
  for (std::size_t c = 1; c < candidates.size(); ++c) {
    for (std::size_t w = 0; w < s.window_starts.size(); ++w) {
      if (s.rows[c][w] < s.best[w]) {
        s.best[w] = s.rows[c][w];
        s.best_candidate[w] = c;
      }
    }
  }
  return s;
}

// The record table: rows[record][setting] = relative RMS rate error.
std::vector<std::vector<double>> RunRecords(const std::vector<Truth>& truths,
                                            const std::vector<Setting>& settings,
                                            const CommonOptions& common) {
  // records × settings, noiseless.
  Grid grid;
  grid.outer = {{"record", truths.size()}};
  grid.inner = {{"setting", settings.size()}};
  const StudyResults<double> errors = RunStudy<double>(
      common, {"records", "differentiations", grid,
               [&](const GridPoint& p) {
                 const Truth& truth = truths[p.outer[0]];
                 const DifferentiatedDataset d =
                     DifferentiateRecording(truth.simulation.recording, settings[p.inner[0]].options);
                 return RecordRateError(d, truth);
               },
               [](const double& error) { return nlohmann::json(error); }, TrialDouble});
  std::vector<std::vector<double>> rows(truths.size(), std::vector<double>(settings.size()));
  for (std::size_t i = 0; i < errors.points.size(); ++i) {
    rows[errors.points[i].outer[0]][errors.points[i].inner[0]] = errors.results[i];
  }
  return rows;
}

std::vector<Truth> SimulateRecords(const std::vector<HeldOutRecord>& records,
                                   const CommonOptions& common) {
  // Not trials: every rank simulates the records it differentiates (as the other
  // experiments simulate their clean record), on its threads.
  std::vector<Truth> truths(records.size());
  Progress progress(common.name, "simulations", records.size(), ProgressEnabled(common));
  ParallelFor(
      records.size(), common.threads,
      [&](std::size_t r) {
        const HeldOutRecord& c = records[r];
        SimulationOptions options;
        options.initial_state = c.initial_state;
        truths[r].simulation = Simulate(
            c.parameters,
            MakeExcitation(c.excitation, UniformTimeGrid(c.duration_s, c.rate_hz), c.parameters),
            options);
        truths[r].smooth = SmoothDerivativeTruth(truths[r].simulation, c.parameters);
        truths[r].skip_s = c.skip_s;
      },
      &progress);
  return truths;
}

void CheckRecords(const std::vector<HeldOutRecord>& records,
                  const std::vector<std::vector<double>>& rows, Verdict* verdict) {
  for (std::size_t r = 0; r < records.size(); ++r) {
    if (!records[r].targeted) continue;
    const double automatic = rows[r][kAutomatic], euler = rows[r][kEuler];
    verdict->Check(fmt::format("{}: automatic L(t) rates <= {:g} and >= {:g}x better than Euler",
                               records[r].label, kRateTarget, kEulerRatioTarget),
                   automatic <= kRateTarget && euler >= kEulerRatioTarget * automatic,
                   fmt::format("{} ({:.3g}x Euler)", FormatNumber(automatic), euler / automatic));
  }
}

void CheckStudy(const StudyResult& s, Verdict* verdict) {
  double worst_ratio = 0.0;
  std::size_t worst = 0;
  for (std::size_t w = 0; w < s.best.size(); ++w) {
    const double ratio = s.rows[0][w] / s.best[w];
    if (ratio > worst_ratio) {
      worst_ratio = ratio;
      worst = w;
    }
  }
  verdict->Check(fmt::format("other gyroscope: automatic L(t) within {:g}x of the best L chosen "
                             "with the truth, in every {:g} s window",
                             kOracleRatio, kWindowSeconds),
                 worst_ratio <= kOracleRatio,
                 fmt::format("worst {:.3g}x (window from {:g} s)", worst_ratio, s.window_starts[worst]));
  verdict->Check(fmt::format("other gyroscope: over [{:g} s, {:g} s) no L reaches {:g} (the limit "
                             "is the differentiator's)",
                             s.window_starts[0], s.window_starts[0] + kWindowSeconds, kFirstWindowFloor),
                 s.best[0] > kFirstWindowFloor, FormatNumber(s.best[0]));
}

std::string RecordsMarkdown(const std::vector<HeldOutRecord>& records,
                            const std::vector<Setting>& settings,
                            const std::vector<std::vector<double>>& rows, Table* csv) {
  Table table;
  table.header = {"record"};
  csv->header = {"record", "setting", "rate_relative_rms"};
  for (const Setting& s : settings) table.header.push_back(s.label);
  for (std::size_t r = 0; r < records.size(); ++r) {
    std::vector<std::string> row{records[r].label};
    for (std::size_t s = 0; s < settings.size(); ++s) {
      row.push_back(FormatNumber(rows[r][s]));
      csv->rows.push_back({records[r].key, settings[s].key, CsvNumber(rows[r][s])});
    }
    table.rows.push_back(std::move(row));
  }
  return table.ToMarkdown();
}

std::string StudyMarkdown(const StudyResult& s, const std::vector<Setting>& candidates,
                          Table* csv) {
  Table table;
  table.header = {"rates per window from"};
  csv->header = {"candidate", "window_start_s", "rate_relative_rms"};
  for (double t0 : s.window_starts) table.header.push_back(fmt::format("{:g} s", t0));
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    std::vector<std::string> row{candidates[c].label};
    for (std::size_t w = 0; w < s.window_starts.size(); ++w) {
      row.push_back(FormatNumber(s.rows[c][w]));
      csv->rows.push_back({candidates[c].key, CsvNumber(s.window_starts[w]), CsvNumber(s.rows[c][w])});
    }
    table.rows.push_back(std::move(row));
  }
  std::vector<std::string> best{"best (oracle)"}, which{"best candidate"};
  for (std::size_t w = 0; w < s.window_starts.size(); ++w) {
    best.push_back(FormatNumber(s.best[w]));
    which.push_back(candidates[s.best_candidate[w]].label);
  }
  table.rows.push_back(std::move(best));
  table.rows.push_back(std::move(which));
  return table.ToMarkdown();
}

void PlotStudy(const CommonOptions& common, const std::vector<Setting>& candidates) {
  std::string script = GnuplotPreamble("windows", 1100, 700);
  script += fmt::format(
      "set datafile separator ','\n"
      "set title 'Other gyroscope: relative RMS rate error per {:g} s window, order 5'\n"
      "set logscale y\nset format y '10^{{%L}}'\nset xlabel 'window start (s)'\n"
      "set ylabel 'relative RMS rate error'\nset key outside right top font ',8'\n"
      "plot ",
      kWindowSeconds);
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    const bool automatic = c == 0;
    const bool profile = candidates[c].options.hosm.lipschitz_profile == LipschitzProfileUse::kOn;
    script += fmt::format(
        "{}'windows.csv' using ((strcol(1) eq '{}') ? $2 : 1/0):3 with linespoints lw {} dt {} "
        "title '{}'",
        c ? ", " : "", candidates[c].key, automatic ? 3 : 1, automatic ? 1 : (profile ? 2 : 3),
        candidates[c].label);
  }
  script += "\n";
  RunGnuplot(common.out, "windows", script);
}

// Nothing to set: the records, settings and candidates are the study (--quick runs the same).
struct Spec {
  void AddOptions(CLI::App*) {}
  void Quick(CommonOptions*) {}
  void Validate() const {}
};

nlohmann::json Json(const CommonOptions& common, const std::vector<HeldOutRecord>& records,
                    const std::vector<Setting>& settings, const std::vector<Setting>& candidates,
                    const std::vector<std::vector<double>>& rows, const StudyResult& study) {
  nlohmann::json json;
  json["config"] = CommonConfigJson(common);
  json["config"]["order"] = LevantOptions{}.order;
  json["config"]["score_from_s"] = kSkipSeconds;
  json["config"]["window_s"] = kWindowSeconds;
  nlohmann::json results;
  for (std::size_t r = 0; r < records.size(); ++r) {
    for (std::size_t s = 0; s < settings.size(); ++s) {
      results["records"][records[r].key][settings[s].key] = rows[r][s];
    }
  }
  results["study"]["window_starts_s"] = study.window_starts;
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    results["study"]["rates"][candidates[c].key] = study.rows[c];
  }
  results["study"]["best"] = study.best;
  json["results"] = results;
  return json;
}

Report Run(const CommonOptions& common, const Spec&) {
  const std::vector<HeldOutRecord> records = Records();
  const std::vector<Setting> settings = Settings();
  const std::vector<Setting> candidates = StudyCandidates();
  const std::vector<Truth> truths = SimulateRecords(records, common);
  const std::vector<std::vector<double>> rows = RunRecords(truths, settings, common);
  const StudyResult study = RunWindowStudy(truths[kOtherGyroscope], candidates, common);

  Report report;
  CheckRecords(records, rows, &report.verdict);
  CheckStudy(study, &report.verdict);
  Table records_csv, windows_csv;
  std::string& markdown = report.markdown;
  markdown = fmt::format(
      "# Automatic L on held-out records ({})\n\n"
      "Levant order 5, relative RMS of θ̇, ψ̇ over the valid window (multisines from {:g} s) "
      "against the smooth-equivalent truth; target <= {:g} and >= {:g}x better than Euler.\n\n",
      common.name, kSkipSeconds, kRateTarget, kEulerRatioTarget);
  markdown += RecordsMarkdown(records, settings, rows, &records_csv);
  markdown += fmt::format("\n## Where the other gyroscope's error sits\n\n"
                          "Relative RMS rates per {:g} s window (the whole record, valid or "
                          "not).\n\n",
                          kWindowSeconds);
  markdown += StudyMarkdown(study, candidates, &windows_csv);
  markdown += "\n## Pass criterion\n\n" + report.verdict.ToMarkdown();
  WriteText(common.out / "records.csv", records_csv.ToCsv());
  WriteText(common.out / "windows.csv", windows_csv.ToCsv());
  WriteText(common.out / "held_out.md", markdown);
  PlotStudy(common, candidates);
  report.json = Json(common, records, settings, candidates, rows, study);
  return report;
}

}  // namespace
}  // namespace hosmid::experiments

int main(int argc, char** argv) {
  using namespace hosmid::experiments;
  return RunExperiment<Spec>(
      argc, argv,
      {"exp_differentiator_held_out",
       "The automatic L on held-out records, and the limit on the one it misses", 1},
      Run);
}
