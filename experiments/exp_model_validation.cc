// exp_model_validation: the paper's Figs. 4–5 (noiseless identification) and 11–12
// (1e-6 rad noise) — the reconstructed NONLINEAR model against the truth at large
// deflections. Parameters are identified from the small-angle docs/conventions.md §4 multisine record
// (10 s at 3 kHz, < 1°); the models are then driven by the large-deflection manoeuvre
// (core/excitation.h: pitch to +20°, yaw to −20° along quintic paths within 1.5 s, then
// held; the torques are the truth's inverse dynamics), simulated by CVODE, and compared
// with the true gyroscope's response over the whole manoeuvre.
//
// Score: the maximum angle deviation max_k max(|θ̂_k − θ_k|, |ψ̂_k − ψ_k|) in degrees.
// Pipelines: paper (Euler HOSM, Eqs. 28, 31, 11), paper-taylor, separated, output-error
// (experiments/support/pipelines.h).
//
// Pass criterion: the output-error model follows the truth within 0.01° over the whole
// manoeuvre from both the noiseless and the noisy identification, and its deviation is at
// least 10× smaller than the paper pipeline's.
//
// Outputs in --out: results.json, deviations.csv, deviations.md,
// trajectories_<noise>.csv, validation_<noise>.{gp,png}.

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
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
#include "experiments/support/trials.h"

namespace hosmid::experiments {
namespace {

constexpr double kDegree = 180.0 / std::numbers::pi;

// --- what it studies ------------------------------------------------------------------

struct Spec {
  double duration_s = 10.0;   // identification record length, s
  double rate_hz = 3000.0;    // sample rate, Hz
  double sigma = 1e-6;        // noise 1σ of the noisy identification record, rad
  double validation_s = 4.0;  // large-deflection manoeuvre length, s
  void AddOptions(CLI::App* app) {
    app->add_option("--duration", duration_s, "identification record length, s")->capture_default_str();
    app->add_option("--rate", rate_hz, "sample rate, Hz")->capture_default_str();
    app->add_option("--noise", sigma, "noise 1σ of the noisy identification record, rad")
        ->capture_default_str();
    app->add_option("--validation-duration", validation_s, "large-deflection manoeuvre length, s")
        ->capture_default_str();
  }
  void Quick(CommonOptions*) {
    duration_s = 5.0;
    validation_s = 2.0;
  }
  void Validate() const {}
};

// Four pipelines (output-error last) on the noiseless and the noisy record, one seed each.
PipelineStudy Study(const Spec& spec) {
  PipelineStudy study;
  study.stage = "identifications";
  study.label = "identifications";
  study.pipelines = {PaperPipeline(), PaperTaylorPipeline(), SeparatedPipeline(),
                     OutputErrorPipeline("separated")};
  study.grid.noise = {{0.0, spec.sigma}, 1, true};
  return study;
}

// --- the second stage: every identified model on the manoeuvre --------------------------

struct Validation {
  bool simulated = false;
  std::string message;                  // why not, if not
  double max_theta_deviation_deg = std::nan("");
  double max_psi_deviation_deg = std::nan("");
  std::vector<double> theta_deg, psi_deg;  // the model's response
  double max_deviation_deg() const {
    return std::max(max_theta_deviation_deg, max_psi_deviation_deg);
  }
};

nlohmann::json ValidationToJson(const Validation& v) {
  return {{"simulated", v.simulated},
          {"message", v.message},
          {"max_theta_deviation_deg", v.max_theta_deviation_deg},
          {"max_psi_deviation_deg", v.max_psi_deviation_deg},
          {"theta_deg", v.theta_deg},
          {"psi_deg", v.psi_deg}};
}

Validation ValidationFromJson(const nlohmann::json& j) {
  Validation v;
  v.simulated = j.at("simulated").get<bool>();
  v.message = j.at("message").get<std::string>();
  v.max_theta_deviation_deg = TrialDouble(j.at("max_theta_deviation_deg"));
  v.max_psi_deviation_deg = TrialDouble(j.at("max_psi_deviation_deg"));
  v.theta_deg = TrialDoubles(j.at("theta_deg"));
  v.psi_deg = TrialDoubles(j.at("psi_deg"));
  return v;
}

Validation Validate(const Parameters& model, const TorqueProfile& u, const SimulationResult& truth) {
  Validation v;
  std::string why;
  if (!model.IsValid(&why)) {
    v.message = "invalid parameters: " + why;
    return v;
  }
  try {
    const SimulationResult r = Simulate(model, u, SimulationOptions{});
    const std::size_t n = r.recording.size();
    v.theta_deg.resize(n);
    v.psi_deg.resize(n);
    double mt = 0.0, mp = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      v.theta_deg[k] = kDegree * r.recording.theta[k];
      v.psi_deg[k] = kDegree * r.recording.psi[k];
      mt = std::max(mt, kDegree * std::abs(r.recording.theta[k] - truth.recording.theta[k]));
      mp = std::max(mp, kDegree * std::abs(r.recording.psi[k] - truth.recording.psi[k]));
    }
    v.max_theta_deviation_deg = mt;
    v.max_psi_deviation_deg = mp;
    v.simulated = true;
  } catch (const std::exception& e) {
    v.message = std::string("simulation failed: ") + e.what();
  }
  return v;
}

// The noise levels × the pipelines: each identified model simulated on the manoeuvre.
GridStudy<Validation> ValidationStudy(const PipelineStudy& study, const PipelineResults& runs,
                                      const TorqueProfile& manoeuvre,
                                      const SimulationResult& true_response) {
  Grid grid = study.grid;
  grid.inner = {{"pipeline", study.pipelines.size()}};
  return {"validations", "large-deflection simulations", grid,
          [&runs, &manoeuvre, &true_response](const GridPoint& p) {
            const PipelineRun& r = runs.results[p.noise][p.inner[0]];
            if (!r.usable) {
              Validation v;
              v.message = "no usable estimate: " + r.summary.message;
              return v;
            }
            return Validate(r.summary.estimate.parameters, manoeuvre, true_response);
          },
          ValidationToJson, ValidationFromJson};
}

// --- rows: one per (noise level, pipeline) ----------------------------------------------

struct Row {
  double sigma = 0.0;
  std::size_t noise = 0;
  const Pipeline* pipeline = nullptr;
  const PipelineRun* run = nullptr;
  const Validation* validation = nullptr;
};

std::vector<Row> Rows(const PipelineStudy& study, const PipelineResults& runs,
                      const StudyResults<Validation>& validations) {
  std::vector<Row> rows;
  for (std::size_t i = 0; i < validations.points.size(); ++i) {
    const GridPoint& p = validations.points[i];
    rows.push_back({p.sigma_rad, p.noise, &study.pipelines[p.inner[0]],
                    &runs.results[p.noise][p.inner[0]], &validations.results[i]});
  }
  return rows;
}

// --- criteria: per noise level, output-error (the last pipeline) against paper (the first)

std::vector<Criterion<std::vector<Row>>> Criteria(const PipelineStudy& study) {
  const std::size_t np = study.pipelines.size();
  std::vector<Criterion<std::vector<Row>>> criteria;
  for (std::size_t s = 0; s < study.grid.noise.sigmas_rad.size(); ++s) {
    const double sigma = study.grid.noise.sigmas_rad[s];
    const std::string what = s == 0 ? "noiseless" : fmt::format("{:g} rad noise", sigma);
    criteria.push_back({fmt::format("{}: output-error model within 0.01° of the truth", what),
                        [s, np](const std::vector<Row>& rows) {
                          const Validation& ours = *rows[s * np + np - 1].validation;
                          return Measured{ours.simulated && ours.max_deviation_deg() < 0.01,
                                          FormatNumber(ours.max_deviation_deg()) + "°"};
                        }});
    criteria.push_back(
        {fmt::format("{}: paper pipeline's deviation ≥ 10× output-error's", what),
         [s, np](const std::vector<Row>& rows) {
           const Validation& ours = *rows[s * np + np - 1].validation;
           const Validation& paper = *rows[s * np].validation;
           // A paper model that cannot even be simulated counts as infinitely far off.
           const double paper_deviation = paper.simulated ? paper.max_deviation_deg()
                                                          : std::numeric_limits<double>::infinity();
           const double ratio = paper_deviation / ours.max_deviation_deg();
           return Measured{ours.simulated && ratio >= 10.0, fmt::format("{:.3g}×", ratio)};
         }});
  }
  return criteria;
}

// --- report ---------------------------------------------------------------------------

struct TrueResponse {
  const SimulationResult* simulation;
  std::vector<double> theta_deg, psi_deg;
  double peak_theta = 0.0, peak_psi = 0.0;  // deg
};

TrueResponse InDegrees(const SimulationResult& simulation) {
  TrueResponse r{&simulation, {}, {}, 0.0, 0.0};
  const std::size_t n = simulation.recording.size();
  r.theta_deg.resize(n);
  r.psi_deg.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    r.theta_deg[k] = kDegree * simulation.recording.theta[k];
    r.psi_deg[k] = kDegree * simulation.recording.psi[k];
    r.peak_theta = std::max(r.peak_theta, std::abs(r.theta_deg[k]));
    r.peak_psi = std::max(r.peak_psi, std::abs(r.psi_deg[k]));
  }
  return r;
}

std::string Tag(std::size_t s) { return s == 0 ? std::string("noiseless") : std::string("noisy"); }

// trajectories_<noise>.csv: the truth, then per simulated model θ, ψ, |Δθ|, |Δψ| (deg).
void WriteTrajectories(const CommonOptions& common, const std::vector<Row>& rows,
                       const TrueResponse& truth) {
  const std::size_t n = truth.theta_deg.size();
  std::vector<std::string> names{"t", "theta_true_deg", "psi_true_deg"};
  std::vector<const std::vector<double>*> columns{&truth.simulation->recording.t, &truth.theta_deg,
                                                  &truth.psi_deg};
  std::vector<std::vector<double>> deviations;
  deviations.reserve(2 * rows.size());
  for (const Row& r : rows) {
    const Validation& v = *r.validation;
    if (!v.simulated) continue;
    for (const char* what : {"theta_", "psi_", "dtheta_", "dpsi_"}) {
      names.push_back(what + r.pipeline->key + "_deg");
    }
    columns.push_back(&v.theta_deg);
    columns.push_back(&v.psi_deg);
    std::vector<double> dt(n), dp(n);
    for (std::size_t k = 0; k < n; ++k) {
      dt[k] = std::abs(v.theta_deg[k] - truth.theta_deg[k]);
      dp[k] = std::abs(v.psi_deg[k] - truth.psi_deg[k]);
    }
    deviations.push_back(std::move(dt));
    columns.push_back(&deviations.back());
    deviations.push_back(std::move(dp));
    columns.push_back(&deviations.back());
  }
  WriteColumns(common.out / ("trajectories_" + Tag(rows.front().noise) + ".csv"), names, columns);
}

// validation_<noise>.png: angles against the truth, and their errors on a log scale.
void PlotTrajectories(const CommonOptions& common, const std::vector<Row>& rows) {
  const char* colors[] = {"#d62728", "#ff7f0e", "#1f77b4", "#2ca02c"};
  const std::size_t s = rows.front().noise;
  std::vector<std::size_t> plotted;
  std::string missing;
  for (std::size_t p = 0; p < rows.size(); ++p) {
    if (rows[p].validation->simulated) {
      plotted.push_back(p);
      continue;
    }
    missing += fmt::format("{}{} ({})", missing.empty() ? "" : ", ", rows[p].pipeline->key,
                           rows[p].run->usable ? "diverged" : "no usable estimate");
  }
  const std::string stem = "validation_" + Tag(s);
  std::string script = GnuplotPreamble(stem, 1400, 900);
  script += fmt::format(
      "file = '{}'\n"
      "set multiplot layout 2,2 title \"Identified nonlinear models at large deflection, "
      "identification {} (paper Figs. {}){}\"\n"
      "set xlabel 't (s)'\nset key font ',9'\n",
      "trajectories_" + Tag(s) + ".csv",
      s == 0 ? std::string("noiseless") : fmt::format("with {:g} rad noise", rows.front().sigma),
      s == 0 ? "4-5" : "11-12", missing.empty() ? "" : "\\nnot shown: " + missing);
  for (int channel = 0; channel < 2; ++channel) {
    script += fmt::format("unset logscale y\nset format y '%g'\nset ylabel '{} (deg)'\nset key {}\n",
                          channel == 0 ? "pitch {/Symbol q}" : "yaw {/Symbol y}",
                          channel == 0 ? "bottom right" : "top right");
    script += fmt::format("plot file using 1:{} every 3 with lines lw 3 lc rgb 'black' title 'truth'",
                          2 + channel);
    for (std::size_t i = 0; i < plotted.size(); ++i) {
      script += fmt::format(", file using 1:{} every 3 with lines lw 1.5 dt {} lc rgb '{}' title '{}'",
                            4 + 4 * static_cast<int>(i) + channel, i + 2, colors[plotted[i]],
                            rows[plotted[i]].pipeline->key);
    }
    script += "\n";
  }
  for (int channel = 0; channel < 2; ++channel) {
    script += fmt::format(
        "set logscale y\nset format y '10^{{%L}}'\nset ylabel '|{} error| (deg), log scale'\n"
        "set key bottom right\n",
        channel == 0 ? "{/Symbol q}" : "{/Symbol y}");
    script += "plot ";
    for (std::size_t i = 0; i < plotted.size(); ++i) {
      const int col = 6 + 4 * static_cast<int>(i) + channel;
      script += fmt::format("{}file using 1:(${} > 0 ? ${} : 1/0) every 3 with lines lw 1.5 lc rgb '{}' title '{}'",
                            i ? ", " : "", col, col, colors[plotted[i]], rows[plotted[i]].pipeline->key);
    }
    script += "\n";
  }
  script += "unset multiplot\n";
  if (!plotted.empty()) RunGnuplot(common.out, stem, script);
}

// deviations.csv, and the Markdown table returned.
std::string WriteDeviations(const CommonOptions& common, const std::vector<Row>& rows) {
  auto validation = [](double Validation::*field) {
    return [field](const Row& r) { return CsvNumber(r.validation->*field); };
  };
  Columns<Row> csv{
      {"sigma_rad", [](const Row& r) { return CsvNumber(r.sigma); }},
      {"pipeline", [](const Row& r) { return r.pipeline->key; }},
      {"status", [](const Row& r) { return std::string(ToString(r.run->summary.status)); }},
      {"max_theta_deviation_deg", validation(&Validation::max_theta_deviation_deg)},
      {"max_psi_deviation_deg", validation(&Validation::max_psi_deviation_deg)},
      {"max_deviation_deg", [](const Row& r) { return CsvNumber(r.validation->max_deviation_deg()); }}};
  AddParameterColumns<Row>(&csv, "", [](const Row& r) { return ToVector(r.run->summary.estimate.parameters); },
                           CsvNumber);
  WriteText(common.out / "deviations.csv", MakeTable(csv, rows).ToCsv());
  Columns<Row> md{
      {"identification",
       [](const Row& r) { return r.noise == 0 ? "noiseless" : fmt::format("{:g} rad", r.sigma); }},
      {"pipeline", [](const Row& r) { return r.pipeline->key; }},
      {"max |Δθ| (deg)", [](const Row& r) { return ShortNumber(r.validation->max_theta_deviation_deg); }},
      {"max |Δψ| (deg)", [](const Row& r) { return ShortNumber(r.validation->max_psi_deviation_deg); }},
      {"max deviation (deg)", [](const Row& r) { return ShortNumber(r.validation->max_deviation_deg()); }}};
  for (int k = 3; k < 7; ++k) {
    md.push_back({fmt::format("{} err", kParameterNames[k]),
                  [k](const Row& r) { return FormatPercent(r.run->relative_error[k]); }});
  }
  md.push_back({"note", [](const Row& r) { return r.validation->message; }});
  return MakeTable(md, rows).ToMarkdown();
}

nlohmann::json Json(const CommonOptions& common, const Spec& spec, const TrueResponse& truth,
                    const std::vector<Row>& rows) {
  nlohmann::json json;
  json["config"] = CommonConfigJson(common);
  json["config"]["duration_s"] = spec.duration_s;
  json["config"]["rate_hz"] = spec.rate_hz;
  json["config"]["noise_sigma_rad"] = spec.sigma;
  json["config"]["validation_duration_s"] = spec.validation_s;
  json["config"]["validation_peak_deg"] = {truth.peak_theta, truth.peak_psi};
  json["results"] = nlohmann::json::array();
  for (const Row& r : rows) {
    const Validation& v = *r.validation;
    json["results"].push_back({{"sigma_rad", r.sigma}, {"pipeline", r.pipeline->key},
                               {"status", std::string(ToString(r.run->summary.status))},
                               {"parameters", ParameterObjectJson(ToVector(r.run->summary.estimate.parameters))},
                               {"max_theta_deviation_deg", v.max_theta_deviation_deg},
                               {"max_psi_deviation_deg", v.max_psi_deviation_deg},
                               {"max_deviation_deg", v.max_deviation_deg()}, {"note", v.message}});
  }
  return json;
}

Report Run(const CommonOptions& common, const Spec& spec) {
  const Parameters truth = Parameters::Paper();
  const TorqueProfile u = MultisineExcitation(UniformTimeGrid(spec.duration_s, spec.rate_hz));
  const SimulationResult clean = SimulateTruth(truth, u);
  const TorqueProfile manoeuvre =
      LargeDeflectionExcitation(UniformTimeGrid(spec.validation_s, spec.rate_hz), truth);
  const SimulationResult true_response = Simulate(truth, manoeuvre, SimulationOptions{});

  const PipelineStudy study = Study(spec);
  const PipelineResults runs = RunPipelineStudy(common, study, {&clean.recording, 1}, truth);
  const StudyResults<Validation> validations =
      RunStudy(common, ValidationStudy(study, runs, manoeuvre, true_response));
  const std::vector<Row> rows = Rows(study, runs, validations);
  const TrueResponse degrees = InDegrees(true_response);
  Report report{Json(common, spec, degrees, rows), Evaluate(Criteria(study), rows), ""};

  const std::size_t np = study.pipelines.size();
  for (std::size_t first = 0; first < rows.size(); first += np) {
    const std::vector<Row> level(rows.begin() + static_cast<std::ptrdiff_t>(first),
                                 rows.begin() + static_cast<std::ptrdiff_t>(first + np));
    WriteTrajectories(common, level, degrees);
    PlotTrajectories(common, level);
  }
  report.markdown = fmt::format(
      "# Identified models at large deflection ({})\n\n"
      "Identified from the docs/conventions.md §4 multisine ({:g} s at {:g} Hz, < 1°), validated on the "
      "large-deflection manoeuvre ({:g} s; true peaks |θ| {:.2f}°, |ψ| {:.2f}°). Deviation = "
      "max over the manoeuvre of the angle error of the identified nonlinear model.\n\n",
      common.name, spec.duration_s, spec.rate_hz, spec.validation_s, degrees.peak_theta, degrees.peak_psi);
  report.markdown += WriteDeviations(common, rows) + "\n## Pass criterion\n\n" + report.verdict.ToMarkdown();
  WriteText(common.out / "deviations.md", report.markdown);
  return report;
}

}  // namespace
}  // namespace hosmid::experiments

int main(int argc, char** argv) {
  using namespace hosmid::experiments;
  return RunExperiment<Spec>(
      argc, argv,
      {"exp_model_validation", "Figs. 4-5 and 11-12: identified nonlinear models at large deflections", 1},
      Run);
}
