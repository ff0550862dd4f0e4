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
#include "experiments/support/study.h"
#include "experiments/support/trials.h"

namespace hosmid::experiments {
namespace {

constexpr int kMinOrder = 1;
constexpr int kMaxOrder = 7;
const std::vector<Discretization> kDiscretizations{Discretization::kEuler, Discretization::kTaylor};

// --- what it studies ------------------------------------------------------------------

struct Spec {
  double duration_s = 8.0;  // record length, s
  double rate_hz = 3000.0;  // sample rate, Hz
  double sigma = 1e-6;      // noise 1σ of the noisy records, rad
  void AddOptions(CLI::App* app) {
    app->add_option("--duration", duration_s, "record length, s")->capture_default_str();
    app->add_option("--rate", rate_hz, "sample rate, Hz")->capture_default_str();
    app->add_option("--noise", sigma, "noise 1σ of the noisy records, rad")->capture_default_str();
  }
  void Quick(CommonOptions* common) {
    duration_s = 4.0;
    common->seeds = 1;
  }
  void Validate() const {}
};

// What one differentiation gives: the derivative errors and both estimators' parameter errors.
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

// One trial: order n, discretization d, on the record with noise σ from the seed.
Outcome RunCombination(int order, Discretization discretization, const Recording& record,
                      const SimulationResult& clean, const SmoothDerivatives& smooth) {
  const Parameters truth = Parameters::Paper();
  const double step = clean.recording.sample_time_s();
  const std::size_t skip = FirstIndexAfter(clean.recording.t, kSkipSeconds);
  Outcome out;
  if (order == 1) {
    std::size_t ct = 0, cp = 0;
    const std::vector<double> theta_d = SuperTwistingRate(record.theta, step, discretization, &ct);
    const std::vector<double> psi_d = SuperTwistingRate(record.psi, step, discretization, &cp);
    ScoreDerivatives(smooth, theta_d, psi_d, nullptr, nullptr, std::max({skip, ct, cp}),
                     record.size(), &out);
    return out;
  }
  Pipeline paper = PaperPipeline();
  paper.differentiator.order = FixedOrder{order};
  paper.differentiator.hosm.discretization = discretization;
  // Each discretization's consistent torque pairing (support/pipelines.h).
  paper.torque_alignment =
      discretization == Discretization::kTaylor ? TorqueAlignment::kMidpoint : TorqueAlignment::kHeld;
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
  const std::vector<PipelineRun> runs =
      RunPipelines({paper, separated}, record, truth, ExperimentOutputErrorOptions(false));
  out.paper_relative = runs[0].relative_error;
  out.separated_relative = runs[1].relative_error;
  return out;
}

// order × discretization × {0, σ} × --seeds (σ = 0 once).
GridStudy<Outcome> Study(const CommonOptions& common, const Spec& spec, const SimulationResult& clean,
                         const SmoothDerivatives& smooth) {
  Grid grid;
  grid.outer = {{"order", kMaxOrder - kMinOrder + 1}, {"discretization", kDiscretizations.size()}};
  grid.noise = {{0.0, spec.sigma}, common.seeds, true};
  return {"combinations", "differentiations", grid,
          [&clean, &smooth](const GridPoint& p) {
            const Recording record = AddNoise(clean.recording, p.sigma_rad, p.seed);
            return RunCombination(kMinOrder + static_cast<int>(p.outer[0]),
                                  kDiscretizations[p.outer[1]], record, clean, smooth);
          },
          OutcomeToJson, OutcomeFromJson};
}

// --- rows: per (order, discretization, σ), the median over the seeds ----------------------

struct Row {
  int order;
  Discretization discretization;
  std::size_t sigma_index;
  double sigma;
  double rate, acceleration;
  ParameterVector paper, separated;
  double paper_worst, separated_worst;
};

std::vector<Row> Rows(const StudyResults<Outcome>& results) {
  std::vector<Row> rows;
  for (const std::vector<std::size_t>& cell : results.Cells()) {
    const GridPoint& point = results.points[cell.front()];
    Row row{kMinOrder + static_cast<int>(point.outer[0]), kDiscretizations[point.outer[1]],
            point.noise, point.sigma_rad, 0, 0, {}, {}, 0, 0};
    std::vector<double> rate, acc;
    std::vector<ParameterVector> paper, separated;
    for (std::size_t i : cell) {
      rate.push_back(results.results[i].rate_relative_rms);
      acc.push_back(results.results[i].acceleration_relative_rms);
      paper.push_back(results.results[i].paper_relative);
      separated.push_back(results.results[i].separated_relative);
    }
    row.rate = Median(rate);
    row.acceleration = Median(acc);
    row.paper = ParameterMedian(paper);
    row.separated = ParameterMedian(separated);
    row.paper_worst = row.paper.hasNaN() ? std::nan("") : row.paper.maxCoeff();
    row.separated_worst = row.separated.hasNaN() ? std::nan("") : row.separated.maxCoeff();
    rows.push_back(row);
  }
  return rows;
}

const Row& Find(const std::vector<Row>& rows, int n, Discretization d, std::size_t s) {
  for (const Row& r : rows) {
    if (r.order == n && r.discretization == d && r.sigma_index == s) return r;
  }
  throw std::logic_error("order sweep row missing");
}

// The order of the smallest noiseless Taylor acceleration error (n ≥ 2).
int BestOrder(const std::vector<Row>& rows) {
  int best = 2;
  for (int n = 2; n <= kMaxOrder; ++n) {
    if (Find(rows, n, Discretization::kTaylor, 0).acceleration <
        Find(rows, best, Discretization::kTaylor, 0).acceleration) {
      best = n;
    }
  }
  return best;
}

// --- criteria -------------------------------------------------------------------------

std::vector<Criterion<std::vector<Row>>> Criteria(int best) {
  const Discretization taylor = Discretization::kTaylor;
  return {
      {"noiseless Taylor: best-order acceleration error ≥ 100× below n = 2's",
       [=](const std::vector<Row>& rows) {
         const double improvement =
             Find(rows, 2, taylor, 0).acceleration / Find(rows, best, taylor, 0).acceleration;
         return Measured{improvement >= 100.0, fmt::format("{:.3g}× (best n = {})", improvement, best)};
       }},
      {"noiseless: Taylor acceleration error below Euler's at every n ≥ 3",
       [=](const std::vector<Row>& rows) {
         int wins = 0;
         for (int n = 3; n <= kMaxOrder; ++n) {
           wins += Find(rows, n, taylor, 0).acceleration <
                   Find(rows, n, Discretization::kEuler, 0).acceleration;
         }
         return Measured{wins == kMaxOrder - 2, fmt::format("{}/{} orders", wins, kMaxOrder - 2)};
       }},
      {fmt::format("noiseless Taylor n = {}: separated worst parameter error < 1 %", best),
       [=](const std::vector<Row>& rows) {
         const double worst = Find(rows, best, taylor, 0).separated_worst;
         return Measured{worst < 0.01, FormatPercent(worst)};
       }},
  };
}

// --- report ---------------------------------------------------------------------------

std::string Disc(const Row& r) { return std::string(ToString(r.discretization)); }
// derivatives.csv, parameters.csv; the Markdown table returned.
std::string WriteTables(const CommonOptions& common, const std::vector<Row>& rows) {
  const Columns<Row> derivatives{
      {"order", [](const Row& r) { return std::to_string(r.order); }},
      {"discretization", Disc},
      {"sigma_rad", [](const Row& r) { return CsvNumber(r.sigma); }},
      {"rate_relative_rms", [](const Row& r) { return CsvNumber(r.rate); }},
      {"acceleration_relative_rms", [](const Row& r) { return CsvNumber(r.acceleration); }}};
  WriteText(common.out / "derivatives.csv", MakeTable(derivatives, rows).ToCsv());

  struct Estimate {
    const Row* row;
    bool paper;
  };
  std::vector<Estimate> estimates;
  for (const Row& r : rows) {
    estimates.push_back({&r, true});
    estimates.push_back({&r, false});
  }
  Columns<Estimate> parameters{
      {"order", [](const Estimate& e) { return std::to_string(e.row->order); }},
      {"discretization", [](const Estimate& e) { return Disc(*e.row); }},
      {"sigma_rad", [](const Estimate& e) { return CsvNumber(e.row->sigma); }},
      {"estimator", [](const Estimate& e) { return std::string(e.paper ? "paper" : "separated"); }}};
  AddParameterColumns<Estimate>(
      &parameters, "", [](const Estimate& e) { return e.paper ? e.row->paper : e.row->separated; },
      CsvNumber);
  parameters.push_back({"worst", [](const Estimate& e) {
                          return CsvNumber(e.paper ? e.row->paper_worst : e.row->separated_worst);
                        }});
  WriteText(common.out / "parameters.csv", MakeTable(parameters, estimates).ToCsv());

  const Columns<Row> md{
      {"n", [](const Row& r) { return std::to_string(r.order); }},
      {"discretization", Disc},
      {"σ (rad)", [](const Row& r) { return ShortNumber(r.sigma); }},
      {"θ̇/ψ̇ rel. RMS", [](const Row& r) { return ShortNumber(r.rate); }},
      {"θ̈/ψ̈ rel. RMS", [](const Row& r) { return ShortNumber(r.acceleration); }},
      {"paper worst param err", [](const Row& r) { return FormatPercent(r.paper_worst); }},
      {"separated worst param err", [](const Row& r) { return FormatPercent(r.separated_worst); }},
      {"separated k1…k4", [](const Row& r) {
         return fmt::format("{} / {} / {} / {}", FormatPercent(r.separated[3]), FormatPercent(r.separated[4]),
                            FormatPercent(r.separated[5]), FormatPercent(r.separated[6]));
       }}};
  return MakeTable(md, rows).ToMarkdown();
}

// order_sweep.csv (one row per order; per (discretization, σ): rate, acceleration, paper
// worst, separated worst) and its 2×2 figure.
void WritePlot(const CommonOptions& common, const Spec& spec, const std::vector<Row>& rows) {
  const std::vector<double> sigmas{0.0, spec.sigma};
  Table wide;
  wide.header = {"order"};
  for (Discretization d : kDiscretizations) {
    for (double sigma : sigmas) {
      for (const char* what : {"rate", "acceleration", "paper_worst", "separated_worst"}) {
        wide.header.push_back(fmt::format("{}_{}_{:g}", what, ToString(d), sigma));
      }
    }
  }
  for (int n = kMinOrder; n <= kMaxOrder; ++n) {
    std::vector<std::string> line{std::to_string(n)};
    for (Discretization d : kDiscretizations) {
      for (std::size_t s = 0; s < sigmas.size(); ++s) {
        const Row& r = Find(rows, n, d, s);
        for (double v : {r.rate, r.acceleration, r.paper_worst, r.separated_worst}) line.push_back(CsvNumber(v));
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
      spec.duration_s, spec.rate_hz, spec.sigma, common.seeds);
  const char* titles[] = {"rate error (θ̇, ψ̇ pooled)", "acceleration error (θ̈, ψ̈ pooled)",
                          "paper's estimator (Eqs. 28, 31, 11): worst parameter",
                          "separated (Eqs. 33–34): worst parameter"};
  const char* ylabels[] = {"relative RMS error", "relative RMS error", "relative error", "relative error"};
  for (int panel = 0; panel < 4; ++panel) {
    script += fmt::format("set title \"{}\"\nset ylabel '{}'\nplot ", titles[panel], ylabels[panel]);
    int series = 0;
    for (std::size_t di = 0; di < kDiscretizations.size(); ++di) {
      for (std::size_t s = 0; s < sigmas.size(); ++s) {
        const int col = 2 + 4 * static_cast<int>(di * sigmas.size() + s) + panel;
        script += fmt::format("{}file using 1:(${} > 0 ? ${} : 1/0) with linespoints lw 2 pt {} dt {} lc rgb '{}' title '{}, {}'",
                              series ? ", " : "", col, col, s == 0 ? 7 : 5, s == 0 ? 1 : 2,
                              di == 0 ? "#d62728" : "#1f77b4", di == 0 ? "explicit Euler (paper)" : "Taylor",
                              s == 0 ? std::string("noiseless") : fmt::format("{:g} rad", sigmas[s]));
        ++series;
      }
    }
    script += "\n";
  }
  script += "unset multiplot\n";
  RunGnuplot(common.out, "order_sweep", script);
}

nlohmann::json Json(const CommonOptions& common, const Spec& spec, const std::vector<Row>& rows) {
  nlohmann::json json;
  json["config"] = CommonConfigJson(common);
  json["config"]["duration_s"] = spec.duration_s;
  json["config"]["rate_hz"] = spec.rate_hz;
  json["config"]["noise_sigma_rad"] = spec.sigma;
  json["config"]["orders"] = {kMinOrder, kMaxOrder};
  for (const Row& r : rows) {
    json["results"].push_back({{"order", r.order}, {"discretization", Disc(r)},
                               {"sigma_rad", r.sigma}, {"rate_relative_rms", r.rate},
                               {"acceleration_relative_rms", r.acceleration},
                               {"paper_relative_error", ParameterObjectJson(r.paper)},
                               {"separated_relative_error", ParameterObjectJson(r.separated)}});
  }
  return json;
}

Report Run(const CommonOptions& common, const Spec& spec) {
  const Parameters truth = Parameters::Paper();
  const TorqueProfile u = MultisineExcitation(UniformTimeGrid(spec.duration_s, spec.rate_hz));
  const SimulationResult clean = SimulateTruth(truth, u);
  // Derivatives are scored against the smooth equivalent of the samples (pipelines.h).
  const SmoothDerivatives smooth = SmoothDerivativeTruth(clean, truth);
  const std::vector<Row> rows = Rows(RunStudy(common, Study(common, spec, clean, smooth)));
  Report report{Json(common, spec, rows), Evaluate(Criteria(BestOrder(rows)), rows), ""};

  WritePlot(common, spec, rows);
  report.markdown = fmt::format(
      "# HOSM order sweep ({})\n\n"
      "Paper gyroscope, docs/conventions.md §4 multisine, {:g} s at {:g} Hz, causal HOSM with automatic L; "
      "derivative errors pooled over θ and ψ on t ≥ {:g} s; noisy rows: {:g} rad, median of {} "
      "seeds. Worst param err = the largest relative error of the seven parameters.\n\n",
      common.name, spec.duration_s, spec.rate_hz, kSkipSeconds, spec.sigma, common.seeds);
  report.markdown += WriteTables(common, rows) + "\n## Pass criterion\n\n" + report.verdict.ToMarkdown();
  WriteText(common.out / "order_sweep.md", report.markdown);
  return report;
}

}  // namespace
}  // namespace hosmid::experiments

int main(int argc, char** argv) {
  using namespace hosmid::experiments;
  return RunExperiment<Spec>(
      argc, argv,
      {"exp_order_sweep", "HOSM order 1-7 x discretization x noise: derivative and parameter errors", 5},
      Run);
}
