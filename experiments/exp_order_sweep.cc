// exp_order_sweep: the HOSM differentiator's order n = 1 … 7 × discretization (the
// paper's explicit Euler, Livne–Levant Taylor) × noise level (0 and 1e-6 rad): the
// derivative errors of Eq. 22 and the parameter errors they cause downstream.
//
// Record: paper gyroscope, docs/conventions.md §4 multisine, --duration s (default 8 s) at 3 kHz. Each
// channel (θ and ψ) is differentiated causally with automatic L; derivative errors are
// relative RMS errors pooled over both channels on t ≥ 2.5 s in the converged window,
// against the smooth equivalent of the samples (SmoothDerivativeTruth).
// Parameters (n ≥ 2 only: n = 1 gives no acceleration) from two estimators on those
// derivatives: the paper's (Eqs. 28, 31, 11) and separated (Eqs. 33–34, exact regressors);
// with noise, the median over --seeds seeds (default 5) of each parameter's relative error.
// Both estimators pair Taylor derivatives with the midpoint torques ½(τ_{k−1} + τ_k) and
// Euler ones with the held τ_k (each discretization's consistent pairing, pipelines.h).
// n = 1 runs the super-twisting differentiator directly (its Euler and Taylor forms coincide).
//
// Pass criterion (docs/conventions.md §3–4): noiseless, the Taylor acceleration error at the best order
// is at least 100× below that of n = 2 (n = 2 accelerations chatter), and at every order
// n ≥ 3 the Taylor acceleration error is below the explicit-Euler one; with Taylor
// derivatives at the best noiseless order, the separated estimator's worst parameter
// error is below 1 %.
//
// Outputs in --out: results.json, derivatives.csv, parameters.csv, order_sweep.md,
// order_sweep.{csv,gp,png}.

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/differentiate_recording.h"
#include "core/differentiator.h"
#include "core/excitation.h"
#include "core/levant_differentiator.h"
#include "core/parameters.h"
#include "experiments/support/experiment.h"
#include "experiments/support/pipelines.h"
#include "experiments/support/plots.h"
#include "experiments/support/trials.h"

namespace hosmid::experiments {
namespace {

constexpr int kMinOrder = 1;
constexpr int kMaxOrder = 7;

struct Combination {
  int order = 0;
  Discretization discretization = Discretization::kTaylor;
  std::size_t sigma_index = 0;
  std::uint64_t seed = 0;
};

struct Outcome {
  double rate_relative_rms = std::nan("");
  double acceleration_relative_rms = std::nan("");  // NaN for n = 1
  ParameterVector paper_relative = ParameterVector::Constant(std::nan(""));
  ParameterVector separated_relative = ParameterVector::Constant(std::nan(""));
};

nlohmann::json OutcomeToJson(const Outcome& o) {
  return {{"rate", o.rate_relative_rms},
          {"acceleration", o.acceleration_relative_rms},
          {"paper", ParameterVectorJson(o.paper_relative)},
          {"separated", ParameterVectorJson(o.separated_relative)}};
}

Outcome OutcomeFromJson(const nlohmann::json& j) {
  Outcome o;
  o.rate_relative_rms = TrialDouble(j.at("rate"));
  o.acceleration_relative_rms = TrialDouble(j.at("acceleration"));
  o.paper_relative = ParameterVectorFromJson(j.at("paper"));
  o.separated_relative = ParameterVectorFromJson(j.at("separated"));
  return o;
}

// Relative RMS errors pooled over θ and ψ of `x̂`, `acc` against the truth on [begin, end).
void ScoreDerivatives(const SmoothDerivatives& truth, const std::vector<double>& theta_d,
                      const std::vector<double>& psi_d, const std::vector<double>* theta_dd,
                      const std::vector<double>* psi_dd, std::size_t begin, std::size_t end,
                      Outcome* out) {
  double e1 = 0, f1 = 0, e2 = 0, f2 = 0;
  for (std::size_t k = begin; k < end; ++k) {
    e1 += std::pow(theta_d[k] - truth.theta_d[k], 2) + std::pow(psi_d[k] - truth.psi_d[k], 2);
    f1 += truth.theta_d[k] * truth.theta_d[k] + truth.psi_d[k] * truth.psi_d[k];
    if (theta_dd != nullptr) {
      e2 += std::pow((*theta_dd)[k] - truth.theta_dd[k], 2) +
            std::pow((*psi_dd)[k] - truth.psi_dd[k], 2);
      f2 += truth.theta_dd[k] * truth.theta_dd[k] + truth.psi_dd[k] * truth.psi_dd[k];
    }
  }
  if (end <= begin) return;
  out->rate_relative_rms = std::sqrt(e1 / f1);
  if (theta_dd != nullptr) out->acceleration_relative_rms = std::sqrt(e2 / f2);
}

// n = 1: the super-twisting differentiator, causal, automatic L = 3 × bound (no refinement).
std::vector<double> SuperTwistingRate(const std::vector<double>& f, double step, Discretization d,
                                      std::size_t* converged) {
  SuperTwistingDifferentiator::Options o;
  o.lipschitz = AutomaticLipschitz(f, step, 1, 3.0);
  o.discretization = d;
  SuperTwistingDifferentiator differentiator(o);
  differentiator.Reset(f[0]);
  std::vector<double> rate(f.size()), error(f.size());
  for (std::size_t k = 0; k < f.size(); ++k) {
    rate[k] = differentiator.derivative(1);
    error[k] = differentiator.derivative(0) - f[k];
    differentiator.Update(f[k], step);
  }
  *converged = ConvergenceIndex(error, 1);
  return rate;
}

int Run(int argc, char** argv) {
  CommonOptions common;
  common.name = "exp_order_sweep";
  double duration_s = 8.0;
  double rate_hz = 3000.0;
  double sigma = 1e-6;
  CLI::App app{"HOSM order 1-7 x discretization x noise: derivative and parameter errors"};
  AddCommonOptions(&app, &common, 5);
  app.add_option("--duration", duration_s, "record length, s")->capture_default_str();
  app.add_option("--rate", rate_hz, "sample rate, Hz")->capture_default_str();
  app.add_option("--noise", sigma, "noise 1σ of the noisy records, rad")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  if (common.quick) {
    duration_s = 4.0;
    common.seeds = 1;
  }
  FinishCommonOptions(&common);

  const Parameters truth = Parameters::Paper();
  const TorqueProfile u = MultisineExcitation(UniformTimeGrid(duration_s, rate_hz));
  const SimulationResult clean = SimulateTruth(truth, u);
  // Derivatives are scored against the smooth equivalent of the samples (pipelines.h).
  const SmoothDerivatives smooth = SmoothDerivativeTruth(clean, truth);
  const double step = clean.recording.sample_time_s();
  const std::size_t skip = FirstIndexAfter(clean.recording.t, kSkipSeconds);
  const std::vector<double> sigmas{0.0, sigma};
  const std::vector<Discretization> discretizations{Discretization::kEuler, Discretization::kTaylor};

  std::vector<Combination> combos;
  for (int n = kMinOrder; n <= kMaxOrder; ++n) {
    for (Discretization d : discretizations) {
      for (std::size_t s = 0; s < sigmas.size(); ++s) {
        const int seeds = sigmas[s] == 0.0 ? 1 : common.seeds;
        for (int i = 0; i < seeds; ++i) combos.push_back({n, d, s, common.base_seed + static_cast<std::uint64_t>(i)});
      }
    }
  }
  const std::vector<Outcome> outcomes = RunTrials<Outcome>(
      common, "combinations", "differentiations", combos.size(),
      [&](std::size_t i) {
        const Combination& c = combos[i];
        const Recording record = AddNoise(clean.recording, sigmas[c.sigma_index], c.seed);
        Outcome out;
        if (c.order == 1) {
          std::size_t ct = 0, cp = 0;
          const std::vector<double> theta_d = SuperTwistingRate(record.theta, step, c.discretization, &ct);
          const std::vector<double> psi_d = SuperTwistingRate(record.psi, step, c.discretization, &cp);
          ScoreDerivatives(smooth, theta_d, psi_d, nullptr, nullptr, std::max({skip, ct, cp}),
                           record.size(), &out);
          return out;
        }
        Pipeline paper = PaperPipeline();
        paper.differentiator.order = c.order;
        paper.differentiator.discretization = c.discretization;
        // Each discretization's consistent torque pairing (support/pipelines.h).
        paper.torque_alignment = c.discretization == Discretization::kTaylor
                                     ? TorqueAlignment::kMidpoint
                                     : TorqueAlignment::kHeld;
        Pipeline separated = SeparatedPipeline();
        separated.differentiator = paper.differentiator;
        separated.torque_alignment = paper.torque_alignment;
        const DifferentiatedDataset data = Differentiate(paper, record);
        std::vector<double> theta_d(data.size()), psi_d(data.size()), theta_dd(data.size()),
            psi_dd(data.size());
        for (std::size_t k = 0; k < data.size(); ++k) {
          theta_d[k] = data.x[k][1];
          psi_d[k] = data.x[k][3];
          theta_dd[k] = data.acceleration[k][0];
          psi_dd[k] = data.acceleration[k][1];
        }
        ScoreDerivatives(smooth, theta_d, psi_d, &theta_dd, &psi_dd, std::max(skip, data.valid_begin),
                         data.valid_end, &out);
        // Both estimators share the same differentiator, hence one differentiation.
        const std::vector<PipelineRun> runs = RunPipelines({paper, separated}, record, truth,
                                                           ExperimentOutputErrorOptions(false));
        out.paper_relative = runs[0].relative_error;
        out.separated_relative = runs[1].relative_error;
        return out;
      },
      OutcomeToJson, OutcomeFromJson);

  // Aggregate per (order, discretization, σ): median over seeds.
  struct Row {
    int order;
    Discretization discretization;
    std::size_t sigma_index;
    double rate, acceleration;
    ParameterVector paper, separated;
    double paper_worst, separated_worst;
  };
  std::vector<Row> rows;
  for (int n = kMinOrder; n <= kMaxOrder; ++n) {
    for (Discretization d : discretizations) {
      for (std::size_t s = 0; s < sigmas.size(); ++s) {
        Row row{n, d, s, 0, 0, {}, {}, 0, 0};
        std::vector<double> rate, acc;
        std::vector<std::vector<double>> paper(7), separated(7);
        for (std::size_t i = 0; i < combos.size(); ++i) {
          const Combination& c = combos[i];
          if (c.order != n || c.discretization != d || c.sigma_index != s) continue;
          rate.push_back(outcomes[i].rate_relative_rms);
          acc.push_back(outcomes[i].acceleration_relative_rms);
          for (int k = 0; k < 7; ++k) {
            paper[k].push_back(outcomes[i].paper_relative[k]);
            separated[k].push_back(outcomes[i].separated_relative[k]);
          }
        }
        row.rate = Median(rate);
        row.acceleration = Median(acc);
        for (int k = 0; k < 7; ++k) {
          row.paper[k] = Median(paper[k]);
          row.separated[k] = Median(separated[k]);
        }
        row.paper_worst = row.paper.hasNaN() ? std::nan("") : row.paper.maxCoeff();
        row.separated_worst = row.separated.hasNaN() ? std::nan("") : row.separated.maxCoeff();
        rows.push_back(row);
      }
    }
  }

  Table derivatives_csv;
  derivatives_csv.header = {"order", "discretization", "sigma_rad", "rate_relative_rms",
                            "acceleration_relative_rms"};
  Table parameters_csv;
  parameters_csv.header = {"order", "discretization", "sigma_rad", "estimator"};
  for (std::string_view n : kParameterNames) parameters_csv.header.emplace_back(n);
  parameters_csv.header.push_back("worst");
  Table md;
  md.header = {"n", "discretization", "σ (rad)", "θ̇/ψ̇ rel. RMS", "θ̈/ψ̈ rel. RMS",
               "paper worst param err", "separated worst param err", "separated k1…k4"};
  for (const Row& r : rows) {
    const std::string disc(ToString(r.discretization));
    derivatives_csv.rows.push_back({std::to_string(r.order), disc, CsvNumber(sigmas[r.sigma_index]),
                                    CsvNumber(r.rate), CsvNumber(r.acceleration)});
    for (int e = 0; e < 2; ++e) {
      const ParameterVector& v = e == 0 ? r.paper : r.separated;
      std::vector<std::string> row{std::to_string(r.order), disc, CsvNumber(sigmas[r.sigma_index]),
                                   e == 0 ? "paper" : "separated"};
      for (int k = 0; k < 7; ++k) row.push_back(CsvNumber(v[k]));
      row.push_back(CsvNumber(e == 0 ? r.paper_worst : r.separated_worst));
      parameters_csv.rows.push_back(std::move(row));
    }
    md.rows.push_back({std::to_string(r.order), disc, FormatNumber(sigmas[r.sigma_index]),
                       FormatNumber(r.rate), FormatNumber(r.acceleration), FormatPercent(r.paper_worst),
                       FormatPercent(r.separated_worst),
                       fmt::format("{} / {} / {} / {}", FormatPercent(r.separated[3]),
                                   FormatPercent(r.separated[4]), FormatPercent(r.separated[5]),
                                   FormatPercent(r.separated[6]))});
  }
  WriteText(common.out / "derivatives.csv", derivatives_csv.ToCsv());
  WriteText(common.out / "parameters.csv", parameters_csv.ToCsv());

  // Plot table: one row per order; columns per (discretization, σ): rate, acceleration,
  // paper worst, separated worst.
  {
    Table wide;
    wide.header = {"order"};
    for (Discretization d : discretizations) {
      for (std::size_t s = 0; s < sigmas.size(); ++s) {
        const std::string tag = fmt::format("{}_{:g}", ToString(d), sigmas[s]);
        for (const char* what : {"rate", "acceleration", "paper_worst", "separated_worst"}) {
          wide.header.push_back(fmt::format("{}_{}", what, tag));
        }
      }
    }
    for (int n = kMinOrder; n <= kMaxOrder; ++n) {
      std::vector<std::string> line{std::to_string(n)};
      for (Discretization d : discretizations) {
        for (std::size_t s = 0; s < sigmas.size(); ++s) {
          for (const Row& r : rows) {
            if (r.order != n || r.discretization != d || r.sigma_index != s) continue;
            line.push_back(CsvNumber(r.rate));
            line.push_back(CsvNumber(r.acceleration));
            line.push_back(CsvNumber(r.paper_worst));
            line.push_back(CsvNumber(r.separated_worst));
          }
        }
      }
      wide.rows.push_back(std::move(line));
    }
    WriteText(common.out / "order_sweep.csv", wide.ToCsv());
    std::string script = GnuplotPreamble("order_sweep", 1400, 950);
    script += fmt::format(
        "file = 'order_sweep.csv'\n"
        "set multiplot layout 2,2 title \"HOSM order sweep ({:g} s at {:g} Hz; noisy: {:g} rad, median of {} seeds)\"\n"
        "set logscale y\nset format y '10^{{%L}}'\nset xlabel 'differentiator order n'\nset xrange [0.7:7.3]\n"
        "set xtics 1\nset key below horizontal font ',9'\n",
        duration_s, rate_hz, sigma, common.seeds);
    const char* titles[] = {"rate error (θ̇, ψ̇ pooled)", "acceleration error (θ̈, ψ̈ pooled)",
                            "paper's estimator (Eqs. 28, 31, 11): worst parameter",
                            "separated (Eqs. 33–34): worst parameter"};
    const char* ylabels[] = {"relative RMS error", "relative RMS error", "relative error",
                             "relative error"};
    for (int panel = 0; panel < 4; ++panel) {
      script += fmt::format("set title \"{}\"\nset ylabel '{}'\nplot ", titles[panel], ylabels[panel]);
      int series = 0;
      for (std::size_t di = 0; di < discretizations.size(); ++di) {
        for (std::size_t s = 0; s < sigmas.size(); ++s) {
          const int col = 2 + 4 * static_cast<int>(di * sigmas.size() + s) + panel;
          script += fmt::format("{}file using 1:(${} > 0 ? ${} : 1/0) with linespoints lw 2 pt {} dt {} lc rgb '{}' title '{}, {}'",
                                series ? ", " : "", col, col, s == 0 ? 7 : 5, s == 0 ? 1 : 2,
                                di == 0 ? "#d62728" : "#1f77b4",
                                di == 0 ? "explicit Euler (paper)" : "Taylor",
                                s == 0 ? std::string("noiseless") : fmt::format("{:g} rad", sigmas[s]));
          ++series;
        }
      }
      script += "\n";
    }
    script += "unset multiplot\n";
    RunGnuplot(common.out, "order_sweep", script);
  }

  // Pass criterion.
  Verdict verdict;
  auto find = [&](int n, Discretization d, std::size_t s) -> const Row& {
    for (const Row& r : rows) {
      if (r.order == n && r.discretization == d && r.sigma_index == s) return r;
    }
    throw std::logic_error("order sweep row missing");
  };
  int best = 2;
  for (int n = 2; n <= kMaxOrder; ++n) {
    if (find(n, Discretization::kTaylor, 0).acceleration < find(best, Discretization::kTaylor, 0).acceleration) best = n;
  }
  const double improvement = find(2, Discretization::kTaylor, 0).acceleration /
                             find(best, Discretization::kTaylor, 0).acceleration;
  verdict.Check("noiseless Taylor: best-order acceleration error ≥ 100× below n = 2's", improvement >= 100.0,
                fmt::format("{:.3g}× (best n = {})", improvement, best));
  int wins = 0;
  for (int n = 3; n <= kMaxOrder; ++n) {
    wins += find(n, Discretization::kTaylor, 0).acceleration < find(n, Discretization::kEuler, 0).acceleration;
  }
  verdict.Check("noiseless: Taylor acceleration error below Euler's at every n ≥ 3", wins == kMaxOrder - 2,
                fmt::format("{}/{} orders", wins, kMaxOrder - 2));
  const double worst = find(best, Discretization::kTaylor, 0).separated_worst;
  verdict.Check(fmt::format("noiseless Taylor n = {}: separated worst parameter error < 1 %", best), worst < 0.01,
                FormatPercent(worst));

  std::string markdown = fmt::format(
      "# HOSM order sweep ({})\n\n"
      "Paper gyroscope, docs/conventions.md §4 multisine, {:g} s at {:g} Hz, causal HOSM with automatic L; "
      "derivative errors pooled over θ and ψ on t ≥ {:g} s; noisy rows: {:g} rad, median of {} "
      "seeds. Worst param err = the largest relative error of the seven parameters.\n\n",
      common.name, duration_s, rate_hz, kSkipSeconds, sigma, common.seeds);
  markdown += md.ToMarkdown() + "\n## Pass criterion\n\n" + verdict.ToMarkdown();
  WriteText(common.out / "order_sweep.md", markdown);

  nlohmann::json json;
  json["config"] = CommonConfigJson(common);
  json["config"]["duration_s"] = duration_s;
  json["config"]["rate_hz"] = rate_hz;
  json["config"]["noise_sigma_rad"] = sigma;
  json["config"]["orders"] = {kMinOrder, kMaxOrder};
  for (const Row& r : rows) {
    nlohmann::json j{{"order", r.order}, {"discretization", std::string(ToString(r.discretization))},
                     {"sigma_rad", sigmas[r.sigma_index]}, {"rate_relative_rms", r.rate},
                     {"acceleration_relative_rms", r.acceleration}};
    for (int k = 0; k < 7; ++k) {
      j["paper_relative_error"][std::string(kParameterNames[k])] = r.paper[k];
      j["separated_relative_error"][std::string(kParameterNames[k])] = r.separated[k];
    }
    json["results"].push_back(j);
  }
  return FinishExperiment(common, std::move(json), verdict, markdown);
}

}  // namespace
}  // namespace hosmid::experiments

int main(int argc, char** argv) {
  return hosmid::experiments::RunMain("exp_order_sweep",
                                      [&] { return hosmid::experiments::Run(argc, argv); });
}
