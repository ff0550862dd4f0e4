// exp_differentiator: the paper's Figs. 2–3 (noiseless) and 7–10 (1e-6 rad noise) — the
// pitch rate θ̇ and acceleration θ̈ from the HOSM differentiator against the truth, full
// record and zoomed — with the paper's explicit-Euler discretization beside the
// Livne–Levant Taylor one (docs/conventions.md §3), and the offline forward–backward Taylor mode.
//
// Record: paper gyroscope, docs/conventions.md §4 multisine, 10 s at 3 kHz (CVODE truth). Differentiator:
// Levant order 5, automatic L, causal (as in the paper) unless stated. Errors are scored
// on t ≥ 2.5 s inside the converged window: relative RMS error = RMS(ẑ − f⁽ⁱ⁾) / RMS(f⁽ⁱ⁾).
//
// Pass criterion (docs/conventions.md §3): on the noiseless record, the Taylor discretization's relative
// RMS acceleration error is below 1e-4, and the explicit-Euler one is at least 10× larger
// (the half-sample shift per order); with 1e-6 rad noise the error is noise-limited
// (Eq. 22), so the Euler and Taylor acceleration errors agree within a factor 2.
// The truth is the smooth equivalent of the sampled angles (SmoothDerivativeTruth: the
// accelerations averaged across the zero-order-hold torque jumps).
//
// Noise sweep (σ = 0, 1e-7, 1e-6, 1e-5, 1e-4 rad, both channels): the default of
// `hosmid differentiate` (differentiator auto: levant at the automatic order at the
// sampling floor, the tuned Kalman filter under noise), `--order auto` (levant at
// ChooseHosmOrder's order) and `--order best` (ChooseHosmByReference) beside the fixed
// causal settings levant 2–5, filtering 2+1, 3+1, 4+1, 2+2, 3+2 and the Kalman filter at
// model order 3, 4 and q = 10^-4 … 10^3 B²τ; criteria: at every σ the default's and order
// best's geometric-mean errors of θ̇, ψ̇, θ̈, ψ̈ are within 1.1× of the best fixed setting's,
// and the automatic order's within 1.25× of the best levant order's (all chosen with the
// truth).
//
// Outputs in --out: results.json, errors.csv, errors.md, series_<noise>.csv,
// derivatives_<noise>.{gp,png} (2×2: rate/acceleration, full/zoomed), error_history.{csv,gp,png},
// noise_sweep.csv, noise_sweep_predictions.csv (ChooseHosmOrder's predictions by order
// beside the measured errors: the data μ_i(n) of core/order_selection.cc come from).
//
// The noise sweep is in exp_differentiator_support.{h,cc}.

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/check.h"
#include "core/differentiate_recording.h"
#include "core/differentiator.h"
#include "core/order_selection.h"
#include "core/excitation.h"
#include "core/parameters.h"
#include "experiments/exp_differentiator_support.h"
#include "experiments/support/experiment.h"
#include "experiments/support/pipelines.h"
#include "experiments/support/plots.h"
#include "experiments/support/study.h"
#include "experiments/support/trials.h"

namespace hosmid::experiments::differentiator {
namespace {

struct Variant {
  std::string key;    // euler | taylor | taylor-fb
  std::string label;  // legend
  DifferentiatorOptions options;
};

std::vector<Variant> Variants() {
  return {{"euler", "explicit Euler (paper)", PaperDifferentiator()},
          {"taylor", "Taylor (Livne-Levant)", TaylorDifferentiator()},
          {"taylor-fb", "Taylor forward-backward (offline)",
           TaylorDifferentiator(DifferentiationMode::kForwardBackward)}};
}

struct Scores {
  double rate_relative_rms = std::nan("");
  double acceleration_relative_rms = std::nan("");
  double rate_max_abs = std::nan("");          // rad/s
  double acceleration_max_abs = std::nan("");  // rad/s²
  double lipschitz = std::nan("");
  std::size_t scored_samples = 0;
};

// Moving RMS of e over a centred window of `half` samples each side (NaN outside [b, e)).
std::vector<double> MovingRms(const std::vector<double>& error, std::size_t begin, std::size_t end,
                              std::size_t half) {
  std::vector<double> out(error.size(), std::nan(""));
  if (end <= begin + 2 * half) return out;
  double sum = 0.0;
  for (std::size_t k = begin; k < begin + 2 * half + 1; ++k) sum += error[k] * error[k];
  for (std::size_t k = begin + half; k + half < end; ++k) {
    out[k] = std::sqrt(std::max(0.0, sum) / static_cast<double>(2 * half + 1));
    if (k + half + 1 < end) {
      sum += error[k + half + 1] * error[k + half + 1] - error[k - half] * error[k - half];
    }
  }
  return out;
}

// The relative RMS and largest errors of d against the truth on t ≥ kSkipSeconds inside
// its converged window (samples from `skip`).
Scores Score(const DerivativeEstimates& d, const std::vector<double>& true_rate,
             const std::vector<double>& true_acceleration, std::size_t skip) {
  Scores sc;
  sc.lipschitz = d.lipschitz;
  double e1 = 0, e2 = 0, f1 = 0, f2 = 0, m1 = 0, m2 = 0;
  std::size_t count = 0;
  for (std::size_t k = std::max(skip, d.valid_begin); k < d.valid_end; ++k) {
    const double r = d.first[k] - true_rate[k];
    const double a = d.second[k] - true_acceleration[k];
    e1 += r * r;
    e2 += a * a;
    f1 += true_rate[k] * true_rate[k];
    f2 += true_acceleration[k] * true_acceleration[k];
    m1 = std::max(m1, std::abs(r));
    m2 = std::max(m2, std::abs(a));
    ++count;
  }
  if (count > 0) {
    sc.rate_relative_rms = std::sqrt(e1 / f1);
    sc.acceleration_relative_rms = std::sqrt(e2 / f2);
    sc.rate_max_abs = m1;
    sc.acceleration_max_abs = m2;
  }
  sc.scored_samples = count;
  return sc;
}

// A differentiation as a trial result: what the outputs read of the estimates (the
// rates, accelerations, valid window and L; not ẑ0 nor the L profile) and the scores.
nlohmann::json JobToJson(const std::pair<DerivativeEstimates, Scores>& job) {
  const DerivativeEstimates& d = job.first;
  const Scores& sc = job.second;
  return {{"first", d.first},
          {"second", d.second},
          {"valid_begin", d.valid_begin},
          {"valid_end", d.valid_end},
          {"lipschitz", d.lipschitz},
          {"scores",
           {{"rate_relative_rms", sc.rate_relative_rms},
            {"acceleration_relative_rms", sc.acceleration_relative_rms},
            {"rate_max_abs", sc.rate_max_abs},
            {"acceleration_max_abs", sc.acceleration_max_abs},
            {"lipschitz", sc.lipschitz},
            {"scored_samples", sc.scored_samples}}}};
}

std::pair<DerivativeEstimates, Scores> JobFromJson(const nlohmann::json& j) {
  std::pair<DerivativeEstimates, Scores> job;
  DerivativeEstimates& d = job.first;
  d.first = TrialDoubles(j.at("first"));
  d.second = TrialDoubles(j.at("second"));
  d.valid_begin = j.at("valid_begin").get<std::size_t>();
  d.valid_end = j.at("valid_end").get<std::size_t>();
  d.lipschitz = TrialDouble(j.at("lipschitz"));
  const nlohmann::json& sj = j.at("scores");
  Scores& sc = job.second;
  sc.rate_relative_rms = TrialDouble(sj.at("rate_relative_rms"));
  sc.acceleration_relative_rms = TrialDouble(sj.at("acceleration_relative_rms"));
  sc.rate_max_abs = TrialDouble(sj.at("rate_max_abs"));
  sc.acceleration_max_abs = TrialDouble(sj.at("acceleration_max_abs"));
  sc.lipschitz = TrialDouble(sj.at("lipschitz"));
  sc.scored_samples = sj.at("scored_samples").get<std::size_t>();
  return job;
}

// Everything the outputs are made of: the record, the truth, the noise levels and
// variants, and per job (noise level s, variant v: job s · variants + v) the estimates
// and their scores.
struct Study {
  SimulationResult clean;
  std::vector<double> true_rate, true_acceleration;
  std::vector<double> sigmas;
  std::vector<Variant> variants;
  std::vector<DerivativeEstimates> estimates;
  std::vector<Scores> scores;
  std::string noise_tag(std::size_t s) const {
    return s == 0 ? std::string("noiseless") : std::string("noisy");
  }
};

// noise levels {0, σ} × variants, every record noised from --seed.
void Differentiate(const CommonOptions& common, Study* study) {
  const double step = study->clean.recording.sample_time_s();
  const std::size_t skip = FirstIndexAfter(study->clean.recording.t, kSkipSeconds);
  using Job = std::pair<DerivativeEstimates, Scores>;
  Grid grid;
  grid.noise = {study->sigmas, 1, true};
  grid.inner = {{"variant", study->variants.size()}};
  const StudyResults<Job> results = RunStudy<Job>(
      common, {"differentiations", "differentiations", grid,
               [&](const GridPoint& p) {
                 const Variant& v = study->variants[p.inner[0]];
                 const Recording record = AddNoise(study->clean.recording, p.sigma_rad, common.base_seed);
                 Job result;
                 result.first = MakeDifferentiator(v.options)->Differentiate(record.theta, step);
                 result.second = Score(result.first, study->true_rate, study->true_acceleration, skip);
                 return result;
               },
               JobToJson, JobFromJson});
  for (const Job& job : results.results) {
    study->estimates.push_back(job.first);
    study->scores.push_back(job.second);
  }
}

// Series CSV per noise level and the 2×2 figure (Figs. 2–3 / 7–10).
void WriteDerivativeFigures(const CommonOptions& common, const Study& study, double zoom_start_s,
                            double zoom_end_s) {
  const std::vector<Variant>& variants = study.variants;
  for (std::size_t s = 0; s < study.sigmas.size(); ++s) {
    std::vector<std::string> names{"t", "theta_d_true", "theta_dd_true"};
    for (const Variant& v : variants) {
      names.push_back("theta_d_" + v.key);
      names.push_back("theta_dd_" + v.key);
    }
    std::vector<const std::vector<double>*> pointers{&study.clean.recording.t, &study.true_rate,
                                                     &study.true_acceleration};
    for (std::size_t v = 0; v < variants.size(); ++v) {
      pointers.push_back(&study.estimates[s * variants.size() + v].first);
      pointers.push_back(&study.estimates[s * variants.size() + v].second);
    }
    const std::string stem = "derivatives_" + study.noise_tag(s);
    WriteColumns(common.out / ("series_" + study.noise_tag(s) + ".csv"), names, pointers);
    const std::string title =
        s == 0 ? std::string("noiseless") : fmt::format("{:g} rad 1σ noise", study.sigmas[s]);
    std::string script = GnuplotPreamble(stem, 1400, 900);
    script += fmt::format(
        "file = 'series_{}.csv'\n"
        "set multiplot layout 2,2 title \"Pitch derivatives, HOSM order 5, {} (paper Figs. {})\"\n"
        "set key top right font ',9'\n"
        "set xlabel 't (s)'\n",
        study.noise_tag(s), title, s == 0 ? "2-3" : "7-10");
    for (int order = 1; order <= 2; ++order) {
      const std::string unit = order == 1 ? "rad/s" : "rad/s^2";
      const std::string sym = order == 1 ? "d{/Symbol q}/dt" : "d^2{/Symbol q}/dt^2";
      const int truth_col = order == 1 ? 2 : 3;
      for (int zoom = 0; zoom <= 1; ++zoom) {
        script += fmt::format("set ylabel '{} ({})'\n", sym, unit);
        if (zoom) {
          script += fmt::format("set xrange [{}:{}]\nset title 'zoom {}–{} s'\n", zoom_start_s,
                                zoom_end_s, zoom_start_s, zoom_end_s);
        } else {
          script += "set xrange [*:*]\nset title 'full record'\n";
        }
        script += fmt::format("plot file using 1:{} every {} with lines lw 2.5 lc rgb 'black' title 'truth'",
                              truth_col, zoom ? 1 : 5);
        const char* colors[] = {"#d62728", "#1f77b4", "#2ca02c"};
        for (std::size_t v = 0; v < variants.size(); ++v) {
          const int col = 4 + 2 * static_cast<int>(v) + (order - 1);
          script += fmt::format(", file using 1:{} every {} with lines lw 1.3 dt {} lc rgb '{}' title '{}'",
                                col, zoom ? 1 : 5, v + 1, colors[v], variants[v].label);
        }
        script += "\n";
      }
    }
    script += "unset multiplot\n";
    RunGnuplot(common.out, stem, script);
  }
}

// Error history: moving RMS (0.1 s) of the errors, log scale.
void WriteErrorHistory(const CommonOptions& common, const Study& study) {
  const std::size_t n = study.clean.recording.size();
  const double step = study.clean.recording.sample_time_s();
  const std::size_t jobs = study.estimates.size();
  const std::vector<Variant>& variants = study.variants;
  const std::size_t half = static_cast<std::size_t>(std::max(1.0, 0.05 / step));
  std::vector<std::string> names{"t"};
  std::vector<std::vector<double>> histories;
  histories.reserve(2 * jobs);
  for (std::size_t job = 0; job < jobs; ++job) {
    const DerivativeEstimates& d = study.estimates[job];
    std::vector<double> rate_error(n), acceleration_error(n);
    for (std::size_t k = 0; k < n; ++k) {
      rate_error[k] = d.first[k] - study.true_rate[k];
      acceleration_error[k] = d.second[k] - study.true_acceleration[k];
    }
    const std::size_t begin = d.valid_begin;
    histories.push_back(MovingRms(rate_error, begin, d.valid_end, half));
    histories.push_back(MovingRms(acceleration_error, begin, d.valid_end, half));
    const std::string tag = study.noise_tag(job / variants.size()) + "_" + variants[job % variants.size()].key;
    names.push_back("rate_rms_" + tag);
    names.push_back("acceleration_rms_" + tag);
  }
  std::vector<const std::vector<double>*> pointers{&study.clean.recording.t};
  for (const auto& h : histories) pointers.push_back(&h);
  WriteColumns(common.out / "error_history.csv", names, pointers);
  std::string script = GnuplotPreamble("error_history", 1300, 900);
  script += "file = 'error_history.csv'\n"
            "set multiplot layout 2,1 title 'HOSM derivative error (moving RMS over 0.1 s), order 5'\n"
            "set logscale y\nset format y '10^{%L}'\nset xlabel 't (s)'\n"
            "set key outside right top font ',9'\n";
  const char* colors[] = {"#d62728", "#1f77b4", "#2ca02c"};
  for (int order = 1; order <= 2; ++order) {
    script += fmt::format("set ylabel 'RMS error of {} ({})'\n",
                          order == 1 ? "d{/Symbol q}/dt" : "d^2{/Symbol q}/dt^2",
                          order == 1 ? "rad/s" : "rad/s^2");
    script += "plot ";
    for (std::size_t job = 0; job < jobs; ++job) {
      const std::size_t s = job / variants.size();
      const std::size_t v = job % variants.size();
      const int col = 2 + 2 * static_cast<int>(job) + (order - 1);
      script += fmt::format("{}file using 1:{} every 10 with lines lw 1.5 dt {} lc rgb '{}' title '{}, {}'",
                            job ? ", " : "", col, s == 0 ? 1 : 2, colors[v], variants[v].label,
                            s == 0 ? "noiseless" : fmt::format("{:g} rad", study.sigmas[s]));
    }
    script += "\n";
  }
  script += "unset multiplot\n";
  RunGnuplot(common.out, "error_history", script);
}

// The table of errors: errors.csv, and the Markdown table and JSON results returned.
std::string WriteErrorTable(const CommonOptions& common, const Study& study,
                            nlohmann::json* results) {
  Table table;
  table.header = {"noise (rad)", "discretization", "θ̇ rel. RMS", "θ̈ rel. RMS", "max |θ̇ err| (rad/s)",
                  "max |θ̈ err| (rad/s²)", "L (rad/s⁶)"};
  Table csv;
  csv.header = {"sigma_rad", "variant", "rate_relative_rms", "acceleration_relative_rms",
                "rate_max_abs", "acceleration_max_abs", "lipschitz", "scored_samples"};
  *results = nlohmann::json::array();
  for (std::size_t job = 0; job < study.scores.size(); ++job) {
    const double sigma = study.sigmas[job / study.variants.size()];
    const Variant& v = study.variants[job % study.variants.size()];
    const Scores& sc = study.scores[job];
    table.rows.push_back({FormatNumber(sigma), v.label, FormatNumber(sc.rate_relative_rms),
                          FormatNumber(sc.acceleration_relative_rms), FormatNumber(sc.rate_max_abs),
                          FormatNumber(sc.acceleration_max_abs), FormatNumber(sc.lipschitz)});
    csv.rows.push_back({CsvNumber(sigma), v.key, CsvNumber(sc.rate_relative_rms),
                        CsvNumber(sc.acceleration_relative_rms), CsvNumber(sc.rate_max_abs),
                        CsvNumber(sc.acceleration_max_abs), CsvNumber(sc.lipschitz),
                        std::to_string(sc.scored_samples)});
    results->push_back({{"sigma_rad", sigma}, {"variant", v.key},
                        {"rate_relative_rms", sc.rate_relative_rms},
                        {"acceleration_relative_rms", sc.acceleration_relative_rms},
                        {"rate_max_abs", sc.rate_max_abs},
                        {"acceleration_max_abs", sc.acceleration_max_abs},
                        {"lipschitz", sc.lipschitz}, {"scored_samples", sc.scored_samples}});
  }
  WriteText(common.out / "errors.csv", csv.ToCsv());
  return table.ToMarkdown();
}

// The pass criterion of the header comment.
Verdict CheckCriterion(const Study& study, double sigma) {
  Verdict verdict;
  const Scores& euler0 = study.scores[0];
  const Scores& taylor0 = study.scores[1];
  verdict.Check("noiseless Taylor θ̈ relative RMS error < 1e-4",
                taylor0.acceleration_relative_rms < 1e-4,
                FormatNumber(taylor0.acceleration_relative_rms));
  const double ratio = euler0.acceleration_relative_rms / taylor0.acceleration_relative_rms;
  verdict.Check("noiseless explicit-Euler θ̈ error ≥ 10× Taylor's", ratio >= 10.0,
                fmt::format("{:.3g}×", ratio));
  // Under noise the error is set by ε (Eq. 22, ρ = (ε/L)^{1/(n+1)}), not by the
  // discretization: the two causal discretizations agree within a factor 2.
  const double euler = study.scores[study.variants.size()].acceleration_relative_rms;
  const double taylor = study.scores[study.variants.size() + 1].acceleration_relative_rms;
  const double spread = std::max(euler, taylor) / std::min(euler, taylor);
  verdict.Check(fmt::format("{:g} rad noise: Euler and Taylor θ̈ errors within 2× (noise-limited)",
                            sigma),
                spread <= 2.0, fmt::format("{:.3g}× (Euler {}, Taylor {})", spread,
                                           FormatNumber(euler), FormatNumber(taylor)));
  return verdict;
}

struct Spec {
  double duration_s = 10.0;     // record length, s
  double rate_hz = 3000.0;      // sample rate, Hz
  double sigma = 1e-6;          // noise 1σ of the noisy record, rad
  double zoom_start_s = 6.0;    // start of the zoomed window, s
  double zoom_length_s = 0.05;  // length of the zoomed window, s
  void AddOptions(CLI::App* app) {
    app->add_option("--duration", duration_s, "record length, s")->capture_default_str();
    app->add_option("--rate", rate_hz, "sample rate, Hz")->capture_default_str();
    app->add_option("--noise", sigma, "noise 1σ of the noisy record, rad")->capture_default_str();
    app->add_option("--zoom-start", zoom_start_s, "start of the zoomed window, s")->capture_default_str();
    app->add_option("--zoom-length", zoom_length_s, "length of the zoomed window, s")
        ->capture_default_str();
  }
  void Quick(CommonOptions*) {
    duration_s = 4.0;
    zoom_start_s = 3.0;
  }
  void Validate() const {
    if (zoom_start_s + zoom_length_s > duration_s) {
      throw std::invalid_argument("--zoom-start + --zoom-length must lie inside the record");
    }
  }
};

nlohmann::json Json(const CommonOptions& common, const Spec& spec, nlohmann::json results,
                    nlohmann::json sweep_results) {
  nlohmann::json json;
  json["config"] = CommonConfigJson(common);
  json["config"]["duration_s"] = spec.duration_s;
  json["config"]["rate_hz"] = spec.rate_hz;
  json["config"]["noise_sigma_rad"] = spec.sigma;
  json["config"]["noise_seed"] = common.base_seed;
  json["config"]["order"] = 5;
  json["config"]["score_from_s"] = kSkipSeconds;
  json["config"]["zoom_s"] = {spec.zoom_start_s, spec.zoom_start_s + spec.zoom_length_s};
  json["results"] = std::move(results);
  json["noise_sweep"] = std::move(sweep_results);
  return json;
}

Report Run(const CommonOptions& common, const Spec& spec) {
  const Parameters truth = Parameters::Paper();
  Study study;
  study.clean = SimulateTruth(truth, MultisineExcitation(UniformTimeGrid(spec.duration_s, spec.rate_hz)));
  // The truth a differentiator of the samples can see (ZOH jumps averaged, pipelines.h).
  SmoothDerivatives smooth = SmoothDerivativeTruth(study.clean, truth);
  study.true_rate = std::move(smooth.theta_d);
  study.true_acceleration = std::move(smooth.theta_dd);
  study.sigmas = {0.0, spec.sigma};
  study.variants = Variants();
  Differentiate(common, &study);
  WriteDerivativeFigures(common, study, spec.zoom_start_s, spec.zoom_start_s + spec.zoom_length_s);
  WriteErrorHistory(common, study);
  nlohmann::json results;
  const std::string table = WriteErrorTable(common, study, &results);
  Report report;
  report.verdict = CheckCriterion(study, spec.sigma);
  nlohmann::json sweep_results;
  const std::string sweep_table = RunNoiseSweep(common, study.clean, truth, &report.verdict, &sweep_results);

  std::string& markdown = report.markdown;
  markdown = fmt::format(
      "# HOSM differentiator on the pitch channel ({})\n\n"
      "Paper gyroscope, docs/conventions.md §4 multisine, {:g} s at {:g} Hz; Levant order 5, automatic L; "
      "scored on t ≥ {:g} s in the converged window. Relative RMS = RMS(error) / RMS(truth).\n\n",
      common.name, spec.duration_s, spec.rate_hz, kSkipSeconds);
  markdown += table;
  markdown += fmt::format(
      "\n## Noise sweep: the default of `hosmid differentiate` (auto), `--order auto` and "
      "`--order best` against the best fixed causal setting\n\nBoth channels, relative RMS "
      "from {:g} s; best fixed setting = smallest geometric mean of the four errors, chosen "
      "with the truth, among levant 2-5, filtering 2+1, 3+1, 4+1, 2+2, 3+2 (automatic L) and "
      "the Kalman filter at model order 3, 4 and q = 10^-4 ... 10^3 B²τ (kalman-m-q1eE), all "
      "causal; best levant order = the same among levant 2-5. The default (differentiator "
      "auto: per channel levant at the automatic order at the sampling floor, else the Kalman "
      "filter tuned to the channel) and `--order best` (levant 2-5, the five filtering "
      "settings and the tuned Kalman filter, by the distance to the tuned RTS smoother) choose "
      "without the truth.\n\n",
      kSkipSeconds);
  markdown += sweep_table + "\n## Pass criterion\n\n" + report.verdict.ToMarkdown();
  WriteText(common.out / "errors.md", markdown);
  report.json = Json(common, spec, std::move(results), std::move(sweep_results));
  return report;
}

}  // namespace
}  // namespace hosmid::experiments::differentiator

int main(int argc, char** argv) {
  using namespace hosmid::experiments;
  return RunExperiment<differentiator::Spec>(
      argc, argv,
      {"exp_differentiator", "Figs. 2-3 and 7-10: HOSM rate and acceleration vs truth, Euler vs Taylor", 1},
      differentiator::Run);
}
