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
#include <iostream>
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
#include "experiments/support/trials.h"

namespace hosmid::experiments {
namespace {

constexpr double kDegree = 180.0 / std::numbers::pi;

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

int Run(int argc, char** argv) {
  CommonOptions common;
  common.name = "exp_model_validation";
  double duration_s = 10.0;
  double rate_hz = 3000.0;
  double sigma = 1e-6;
  double validation_s = 4.0;
  CLI::App app{"Figs. 4-5 and 11-12: identified nonlinear models at large deflections"};
  AddCommonOptions(&app, &common, 1);
  app.add_option("--duration", duration_s, "identification record length, s")->capture_default_str();
  app.add_option("--rate", rate_hz, "sample rate, Hz")->capture_default_str();
  app.add_option("--noise", sigma, "noise 1σ of the noisy identification record, rad")
      ->capture_default_str();
  app.add_option("--validation-duration", validation_s, "large-deflection manoeuvre length, s")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  if (common.quick) {
    duration_s = 5.0;
    validation_s = 2.0;
  }
  FinishCommonOptions(&common);

  const Parameters truth = Parameters::Paper();
  const TorqueProfile u = MultisineExcitation(UniformTimeGrid(duration_s, rate_hz));
  const SimulationResult clean = SimulateTruth(truth, u);
  const TorqueProfile manoeuvre =
      LargeDeflectionExcitation(UniformTimeGrid(validation_s, rate_hz), truth);
  const SimulationResult true_response = Simulate(truth, manoeuvre, SimulationOptions{});

  const std::vector<Pipeline> pipelines{PaperPipeline(), PaperTaylorPipeline(), SeparatedPipeline(),
                                        OutputErrorPipeline("separated")};
  const std::vector<double> sigmas{0.0, sigma};
  const std::vector<std::vector<PipelineRun>> runs = RunTrials<std::vector<PipelineRun>>(
      common, "identifications", "identifications", sigmas.size(),
      [&](std::size_t s) {
        return RunPipelines(pipelines, AddNoise(clean.recording, sigmas[s], common.base_seed),
                            truth, ExperimentOutputErrorOptions(false));
      },
      PipelineRunsToJson, PipelineRunsFromJson);
  const std::size_t jobs = sigmas.size() * pipelines.size();
  const std::vector<Validation> validations = RunTrials<Validation>(
      common, "validations", "large-deflection simulations", jobs,
      [&](std::size_t job) {
        const PipelineRun& r = runs[job / pipelines.size()][job % pipelines.size()];
        if (!r.usable) {
          Validation v;
          v.message = "no usable estimate: " + r.summary.message;
          return v;
        }
        return Validate(r.summary.estimate.parameters, manoeuvre, true_response);
      },
      ValidationToJson, ValidationFromJson);

  const std::size_t n = true_response.recording.size();
  std::vector<double> true_theta(n), true_psi(n);
  double peak_theta = 0.0, peak_psi = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    true_theta[k] = kDegree * true_response.recording.theta[k];
    true_psi[k] = kDegree * true_response.recording.psi[k];
    peak_theta = std::max(peak_theta, std::abs(true_theta[k]));
    peak_psi = std::max(peak_psi, std::abs(true_psi[k]));
  }

  auto tag = [](std::size_t s) { return s == 0 ? std::string("noiseless") : std::string("noisy"); };
  const char* colors[] = {"#d62728", "#ff7f0e", "#1f77b4", "#2ca02c"};
  for (std::size_t s = 0; s < sigmas.size(); ++s) {
    std::vector<std::string> names{"t", "theta_true_deg", "psi_true_deg"};
    std::vector<const std::vector<double>*> columns{&true_response.recording.t, &true_theta,
                                                    &true_psi};
    std::vector<std::vector<double>> deviations;
    deviations.reserve(2 * pipelines.size());
    std::vector<std::size_t> plotted;
    for (std::size_t p = 0; p < pipelines.size(); ++p) {
      const Validation& v = validations[s * pipelines.size() + p];
      if (!v.simulated) continue;
      plotted.push_back(p);
      names.push_back("theta_" + pipelines[p].key + "_deg");
      names.push_back("psi_" + pipelines[p].key + "_deg");
      names.push_back("dtheta_" + pipelines[p].key + "_deg");
      names.push_back("dpsi_" + pipelines[p].key + "_deg");
      columns.push_back(&v.theta_deg);
      columns.push_back(&v.psi_deg);
      std::vector<double> dt(n), dp(n);
      for (std::size_t k = 0; k < n; ++k) {
        dt[k] = std::abs(v.theta_deg[k] - true_theta[k]);
        dp[k] = std::abs(v.psi_deg[k] - true_psi[k]);
      }
      deviations.push_back(std::move(dt));
      columns.push_back(&deviations.back());
      deviations.push_back(std::move(dp));
      columns.push_back(&deviations.back());
    }
    const std::string file = "trajectories_" + tag(s) + ".csv";
    WriteColumns(common.out / file, names, columns);
    std::string missing;
    for (std::size_t p = 0; p < pipelines.size(); ++p) {
      const Validation& v = validations[s * pipelines.size() + p];
      if (v.simulated) continue;
      missing += fmt::format("{}{} ({})", missing.empty() ? "" : ", ", pipelines[p].key,
                             runs[s][p].usable ? "diverged" : "no usable estimate");
    }
    const std::string stem = "validation_" + tag(s);
    std::string script = GnuplotPreamble(stem, 1400, 900);
    script += fmt::format(
        "file = '{}'\n"
        "set multiplot layout 2,2 title \"Identified nonlinear models at large deflection, "
        "identification {} (paper Figs. {}){}\"\n"
        "set xlabel 't (s)'\nset key font ',9'\n",
        file, s == 0 ? std::string("noiseless") : fmt::format("with {:g} rad noise", sigmas[s]),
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
                              pipelines[plotted[i]].key);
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
        script += fmt::format("{}file using 1:(${} > 0 ? ${} : 1/0) every 3 with lines lw 1.5 lc rgb '{}' title '{}'",
                              i ? ", " : "", 6 + 4 * static_cast<int>(i) + channel,
                              6 + 4 * static_cast<int>(i) + channel, colors[plotted[i]],
                              pipelines[plotted[i]].key);
      }
      script += "\n";
    }
    script += "unset multiplot\n";
    if (!plotted.empty()) RunGnuplot(common.out, stem, script);
  }

  Table table;
  table.header = {"identification", "pipeline", "max |Δθ| (deg)", "max |Δψ| (deg)", "max deviation (deg)",
                  "k1 err", "k2 err", "k3 err", "k4 err", "note"};
  Table csv;
  csv.header = {"sigma_rad", "pipeline", "status", "max_theta_deviation_deg", "max_psi_deviation_deg",
                "max_deviation_deg", "h", "Jy", "Jz", "k1", "k2", "k3", "k4"};
  nlohmann::json results = nlohmann::json::array();
  for (std::size_t job = 0; job < jobs; ++job) {
    const std::size_t s = job / pipelines.size();
    const std::size_t p = job % pipelines.size();
    const PipelineRun& r = runs[s][p];
    const Validation& v = validations[job];
    const ParameterVector est = ToVector(r.summary.estimate.parameters);
    table.rows.push_back({s == 0 ? "noiseless" : fmt::format("{:g} rad", sigmas[s]), pipelines[p].key,
                          FormatNumber(v.max_theta_deviation_deg), FormatNumber(v.max_psi_deviation_deg),
                          FormatNumber(v.max_deviation_deg()), FormatPercent(r.relative_error[3]),
                          FormatPercent(r.relative_error[4]), FormatPercent(r.relative_error[5]),
                          FormatPercent(r.relative_error[6]), v.message});
    std::vector<std::string> row{CsvNumber(sigmas[s]), pipelines[p].key,
                                 std::string(ToString(r.summary.status)),
                                 CsvNumber(v.max_theta_deviation_deg), CsvNumber(v.max_psi_deviation_deg),
                                 CsvNumber(v.max_deviation_deg())};
    for (int k = 0; k < 7; ++k) row.push_back(CsvNumber(est[k]));
    csv.rows.push_back(std::move(row));
    nlohmann::json parameters;
    for (int k = 0; k < 7; ++k) parameters[std::string(kParameterNames[k])] = est[k];
    results.push_back({{"sigma_rad", sigmas[s]}, {"pipeline", pipelines[p].key},
                       {"status", std::string(ToString(r.summary.status))},
                       {"parameters", parameters},
                       {"max_theta_deviation_deg", v.max_theta_deviation_deg},
                       {"max_psi_deviation_deg", v.max_psi_deviation_deg},
                       {"max_deviation_deg", v.max_deviation_deg()}, {"note", v.message}});
  }
  WriteText(common.out / "deviations.csv", csv.ToCsv());

  Verdict verdict;
  const std::size_t oe = pipelines.size() - 1;
  for (std::size_t s = 0; s < sigmas.size(); ++s) {
    const Validation& ours = validations[s * pipelines.size() + oe];
    const Validation& paper = validations[s * pipelines.size()];
    const std::string what = s == 0 ? "noiseless" : fmt::format("{:g} rad noise", sigmas[s]);
    verdict.Check(fmt::format("{}: output-error model within 0.01° of the truth", what),
                  ours.simulated && ours.max_deviation_deg() < 0.01,
                  FormatNumber(ours.max_deviation_deg()) + "°");
    // A paper model that cannot even be simulated counts as infinitely far off.
    const double paper_deviation = paper.simulated ? paper.max_deviation_deg() : std::numeric_limits<double>::infinity();
    const double ratio = paper_deviation / ours.max_deviation_deg();
    verdict.Check(fmt::format("{}: paper pipeline's deviation ≥ 10× output-error's", what),
                  ours.simulated && ratio >= 10.0, fmt::format("{:.3g}×", ratio));
  }

  std::string markdown = fmt::format(
      "# Identified models at large deflection ({})\n\n"
      "Identified from the docs/conventions.md §4 multisine ({:g} s at {:g} Hz, < 1°), validated on the "
      "large-deflection manoeuvre ({:g} s; true peaks |θ| {:.2f}°, |ψ| {:.2f}°). Deviation = "
      "max over the manoeuvre of the angle error of the identified nonlinear model.\n\n",
      common.name, duration_s, rate_hz, validation_s, peak_theta, peak_psi);
  markdown += table.ToMarkdown() + "\n## Pass criterion\n\n" + verdict.ToMarkdown();
  WriteText(common.out / "deviations.md", markdown);

  nlohmann::json json;
  json["config"] = CommonConfigJson(common);
  json["config"]["duration_s"] = duration_s;
  json["config"]["rate_hz"] = rate_hz;
  json["config"]["noise_sigma_rad"] = sigma;
  json["config"]["validation_duration_s"] = validation_s;
  json["config"]["validation_peak_deg"] = {peak_theta, peak_psi};
  json["results"] = results;
  return FinishExperiment(common, std::move(json), verdict, markdown);
}

}  // namespace
}  // namespace hosmid::experiments

int main(int argc, char** argv) {
  return hosmid::experiments::RunMain("exp_model_validation",
                                      [&] { return hosmid::experiments::Run(argc, argv); });
}
