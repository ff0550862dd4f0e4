#include "experiments/exp_excitation_design_support.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "experiments/support/multisine.h"
#include "experiments/support/plots.h"
#include "experiments/support/trials.h"

namespace hosmid::experiments::excitation_design {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kDegree = std::numbers::pi / 180.0;

// Raised-cosine ramp from 0 at s = 0 to 1 at s = width.
double Ramp(double s, double width) {
  if (s <= 0.0) return 0.0;
  if (s >= width) return 1.0;
  return 0.5 * (1.0 - std::cos(std::numbers::pi * s / width));
}

// Σ_i a_i sin(2π f_ci s + φ_ci) on channel c.
double Multisine(int channel, double s, const double (&phase)[2][3]) {
  double v = 0.0;
  for (int i = 0; i < 3; ++i) {
    v += kMultisineAmplitude[i] * std::sin(kTwoPi * kMultisineFrequency[channel][i] * s + phase[channel][i]);
  }
  return v;
}

void Scale(double s, TorqueProfile* u) {
  for (double& v : u->tau1) v *= s;
  for (double& v : u->tau2) v *= s;
}

void WriteSummaryFiles(const CommonOptions& common, const Spec& spec, const Results& r) {
  Table summary_csv;
  summary_csv.header = {"excitation", "sigma_rad", "parameter", "converged", "usable", "trials", "relative_crlb",
                        "relative_rmse", "rmse_over_crlb", "rmse"};
  for (std::size_t e = 0; e < r.excitations.size(); ++e) {
    for (std::size_t s = 0; s < spec.sigmas.size(); ++s) {
      const Cell& c = r.cells[e][s];
      for (int k = 0; k < 7; ++k) {
        summary_csv.rows.push_back({r.excitations[e].key, CsvNumber(spec.sigmas[s]), std::string(kParameterNames[k]),
                                    std::to_string(c.converged), std::to_string(c.usable), std::to_string(c.trials), CsvNumber(c.relative_crlb[k]),
                                    CsvNumber(c.relative_rmse[k]), CsvNumber(c.efficiency[k]), CsvNumber(c.rmse[k])});
      }
    }
  }
  WriteText(common.out / "summary.csv", summary_csv.ToCsv());

  Table trials_csv;
  trials_csv.header = {"excitation", "sigma_rad", "seed", "status", "usable", "converged", "seconds"};
  for (std::string_view n : kParameterNames) trials_csv.header.emplace_back(n);
  for (std::size_t i = 0; i < r.fits.points.size(); ++i) {
    const GridPoint& trial = r.fits.points[i];
    const Fit& fit = r.fits.results[i];
    std::vector<std::string> row{r.excitations[trial.outer[0]].key, CsvNumber(trial.sigma_rad),
                                 std::to_string(trial.seed), fit.status, fit.usable ? "1" : "0",
                                 fit.converged ? "1" : "0",
                                 CsvNumber(fit.seconds)};
    for (int k = 0; k < 7; ++k) row.push_back(CsvNumber(fit.estimate[k]));
    trials_csv.rows.push_back(std::move(row));
  }
  WriteText(common.out / "trials.csv", trials_csv.ToCsv());

  Table length_csv;
  length_csv.header = {"excitation", "worst_relative_crlb_T", "worst_relative_crlb_2T", "worst_relative_crlb_4T",
                        "alpha_T_2T", "alpha_2T_4T"};
  for (double sigma : spec.sigmas) {
    length_csv.header.push_back(fmt::format("needed_s_sigma_{:g}", sigma));
    length_csv.header.push_back(fmt::format("needed_sqrt_s_sigma_{:g}", sigma));
  }
  for (std::size_t e = 0; e < r.excitations.size(); ++e) {
    std::vector<std::string> row{r.excitations[e].key, CsvNumber(r.lengths[e].worst[0]), CsvNumber(r.lengths[e].worst[1]),
                                 CsvNumber(r.lengths[e].worst[2]), CsvNumber(r.lengths[e].alpha_1_2),
                                 CsvNumber(r.lengths[e].alpha_2_4)};
    for (std::size_t s = 0; s < spec.sigmas.size(); ++s) {
      row.push_back(CsvNumber(r.lengths[e].needed_s[s]));
      row.push_back(CsvNumber(r.lengths[e].needed_sqrt_s[s]));
    }
    length_csv.rows.push_back(std::move(row));
  }
  WriteText(common.out / "record_length.csv", length_csv.ToCsv());

  Table paper_csv;
  paper_csv.header = {"excitation", "pipeline", "noise", "usable"};
  for (std::string_view n : kParameterNames) paper_csv.header.emplace_back(n);
  for (std::size_t e = 0; e < r.excitations.size(); ++e) {
    for (std::size_t p = 0; p < r.paper_pipelines.size(); ++p) {
      const PaperCell& c = r.paper_cells[e][p];
      std::vector<std::string> a{r.excitations[e].key, r.paper_pipelines[p].key, "0", ""};
      std::vector<std::string> b{r.excitations[e].key, r.paper_pipelines[p].key, CsvNumber(kPaperSigma),
                                 fmt::format("{}/{}", c.usable, c.trials)};
      for (int k = 0; k < 7; ++k) {
        a.push_back(CsvNumber(c.noiseless[k]));
        b.push_back(CsvNumber(c.noisy_median[k]));
      }
      paper_csv.rows.push_back(std::move(a));
      paper_csv.rows.push_back(std::move(b));
    }
  }
  WriteText(common.out / "paper_pipeline.csv", paper_csv.ToCsv());
}

// series.csv and torques_responses.png: the first seconds of every excitation, torques
// (mN·m) and angles (deg).
void WriteSeries(const CommonOptions& common, const Spec& spec, const Results& r) {
  const std::vector<double>& grid = r.excitations.front().u.t;
  std::vector<std::vector<double>> columns;
  std::vector<std::string> names{"t"};
  std::vector<double> t;
  const std::size_t stride = std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(spec.rate_hz / 1500.0)));
  std::vector<std::size_t> rows;
  for (std::size_t k = 0; k < grid.size() && grid[k] - grid.front() <= spec.plot_seconds; k += stride) rows.push_back(k);
  for (std::size_t k : rows) t.push_back(grid[k]);
  columns.push_back(t);
  for (std::size_t e = 0; e < r.excitations.size(); ++e) {
    std::vector<double> tau1, tau2, theta, psi;
    for (std::size_t k : rows) {
      tau1.push_back(1e3 * r.excitations[e].u.tau1[k]);
      tau2.push_back(1e3 * r.excitations[e].u.tau2[k]);
      theta.push_back(r.clean[e].states[k][0] / kDegree);
      psi.push_back(r.clean[e].states[k][2] / kDegree);
    }
    for (auto* v : {&tau1, &tau2, &theta, &psi}) columns.push_back(std::move(*v));
    for (const char* n : {"tau1_mNm", "tau2_mNm", "theta_deg", "psi_deg"}) {
      names.push_back(fmt::format("{}_{}", r.excitations[e].key, n));
    }
  }
  std::vector<const std::vector<double>*> pointers;
  for (const auto& c : columns) pointers.push_back(&c);
  WriteColumns(common.out / "series.csv", names, pointers);
  std::string script = GnuplotPreamble("torques_responses", 1500, 2000);
  script += fmt::format(
      "set datafile separator ','\nset key autotitle columnhead\n"
      "set multiplot layout {},2 title \"First {:g} s of each excitation (limits {:.3g} mN·m, {:.3g} deg)\"\n"
      "set key top left horizontal font ',9'\nset xlabel 't (s)'\n",
      r.excitations.size(), spec.plot_seconds, 1e3 * r.max_torque, r.max_angle / kDegree);
  for (std::size_t e = 0; e < r.excitations.size(); ++e) {
    const std::size_t col = 2 + 4 * e;
    script += fmt::format(
        "set title \"{}: torques\" noenhanced\nset ylabel 'mN·m'\nset yrange [{}:{}]\n"
        "plot 'series.csv' using 1:{} with lines lw 1.2 lc rgb '#b2182b' title 'tau1', "
        "'' using 1:{} with lines lw 1.2 lc rgb '#2166ac' title 'tau2'\n"
        "set title \"{}: angles (CVODE)\" noenhanced\nset ylabel 'deg'\nset yrange [{}:{}]\n"
        "plot 'series.csv' using 1:{} with lines lw 1.2 lc rgb '#b2182b' title 'theta', "
        "'' using 1:{} with lines lw 1.2 lc rgb '#2166ac' title 'psi'\n",
        r.excitations[e].label, -1.15e3 * r.max_torque, 1.15e3 * r.max_torque, col, col + 1, r.excitations[e].label,
        -1.15 * r.max_angle / kDegree, 1.15 * r.max_angle / kDegree, col + 2, col + 3);
  }
  script += "unset multiplot\n";
  RunGnuplot(common.out, "torques_responses", script);
}

// crlb_bars.png (relative CRLB at kPaperSigma) and rmse_bars.png (Monte Carlo relative
// RMSE at the largest σ).
void WriteBarCharts(const CommonOptions& common, const Spec& spec, const Results& r) {
  std::vector<BarSeries> crlb_series, rmse_series;
  for (std::size_t e = 0; e < r.excitations.size(); ++e) {
    crlb_series.push_back({r.excitations[e].key, kPaperSigma * r.assessments[e].crlb});
    rmse_series.push_back({r.excitations[e].key, r.cells[e].back().relative_rmse});
  }
  WriteRelativeErrorBarChart(common.out, "crlb_bars",
                             fmt::format("Relative CRLB std per parameter at sigma = {:g} rad ({:g} s at {:g} Hz, equal limits)",
                                         kPaperSigma, spec.duration_s, spec.rate_hz),
                             crlb_series);
  WriteRelativeErrorBarChart(common.out, "rmse_bars",
                             fmt::format("Output-error relative RMSE at sigma = {:g} rad ({} seeds)", spec.sigmas.back(),
                                         common.seeds),
                             rmse_series);
}

}  // namespace

// The multisine with phases uniform in [0, 2π) from `seed`, faded in over kFadeS.
TorqueProfile RandomPhaseMultisine(const std::vector<double>& t, std::uint64_t seed) {
  std::mt19937_64 generator(seed);
  std::uniform_real_distribution<double> uniform(0.0, kTwoPi);
  double phase[2][3];
  for (auto& channel : phase) {
    for (double& p : channel) p = uniform(generator);
  }
  TorqueProfile u{t, std::vector<double>(t.size()), std::vector<double>(t.size())};
  for (std::size_t k = 0; k < t.size(); ++k) {
    const double s = t[k] - t.front();
    const double w = Ramp(s, kFadeS);
    u.tau1[k] = w * Multisine(0, s, phase);
    u.tau2[k] = w * Multisine(1, s, phase);
  }
  return u;
}

// One channel at a time: τ1's default multisine on [0, T/2], τ2's on [T/2, T], each
// faded in and out over kFadeS (the default multisine's phases).
TorqueProfile OneChannelAtATime(const std::vector<double>& t) {
  static constexpr double kPhase[2][3] = {{0.3, 1.0, 2.0}, {0.5, 1.5, 2.5}};
  const double half = 0.5 * (t.back() - t.front());
  TorqueProfile u{t, std::vector<double>(t.size()), std::vector<double>(t.size())};
  for (std::size_t k = 0; k < t.size(); ++k) {
    const double s = t[k] - t.front();
    const double w1 = s < half ? Ramp(s, kFadeS) * Ramp(half - s, kFadeS) : 0.0;
    const double w2 = s >= half ? Ramp(s - half, kFadeS) * Ramp(2.0 * half - s, kFadeS) : 0.0;
    u.tau1[k] = w1 * Multisine(0, s, kPhase);
    u.tau2[k] = w2 * Multisine(1, s, kPhase);
  }
  return u;
}


double PeakTorque(const TorqueProfile& u) {
  double peak = 0.0;
  for (std::size_t k = 0; k < u.size(); ++k) peak = std::max({peak, std::abs(u.tau1[k]), std::abs(u.tau2[k])});
  return peak;
}

double PeakAngle(const SimulationResult& sim) {
  double peak = 0.0;
  for (const State4d& x : sim.states) peak = std::max({peak, std::abs(x[0]), std::abs(x[2])});
  return peak;
}

// Scaled to the limits as ScaledDefaultMultisine scales the default multisine: the larger
// channel peak to max_torque, then down until the CVODE peak angle is within max_angle.
TorqueProfile ScaleToLimits(const Parameters& p, TorqueProfile u, double max_torque, double max_angle) {
  const double peak = PeakTorque(u);
  if (!(peak > 0.0)) throw std::invalid_argument("an excitation without torque cannot be scaled");
  Scale(max_torque / peak, &u);
  for (int iteration = 0; iteration < 20; ++iteration) {
    const double angle = PeakAngle(SimulateTruth(p, u));
    if (angle <= max_angle) break;
    Scale(0.999 * max_angle / angle, &u);
  }
  return u;
}

// The record played `copies` times back to back: copies·T on the same grid step, each copy
// starting where the previous one ended (for the T^(−α) fit of the bound).
TorqueProfile PlayedRepeatedly(const TorqueProfile& u, int copies, double duration_s, double rate_hz) {
  TorqueProfile repeated;
  repeated.t = UniformTimeGrid(copies * duration_s, rate_hz, u.t.front());
  const std::size_t period = u.size() - 1;
  for (std::size_t k = 0; k < repeated.t.size(); ++k) {
    repeated.tau1.push_back(u.tau1[k % period]);
    repeated.tau2.push_back(u.tau2[k % period]);
  }
  return repeated;
}

// The record length at which the worst relative std c(T) reaches `target`, from c at
// T, 2T, 4T: log-log interpolation between them, extrapolation with the slope of the
// nearest pair outside (c ∝ T^(−α)).
double NeededLength(double duration_s, const std::array<double, 3>& worst, double target) {
  const std::array<double, 3> length{duration_s, 2.0 * duration_s, 4.0 * duration_s};
  std::size_t pair = 0;  // segment [pair, pair + 1]
  if (target < worst[1]) pair = 1;
  const double alpha = std::log(worst[pair] / worst[pair + 1]) / std::log(2.0);
  return length[pair] * std::pow(worst[pair] / target, 1.0 / alpha);
}


// --- trial results -------------------------------------------------------------------


nlohmann::json DesignToJson(const DesignOutcome& d) {
  return {{"tau1", d.tau1}, {"tau2", d.tau2}, {"status", d.status}, {"message", d.message},
          {"evaluations", d.evaluations}, {"seconds", d.seconds}, {"angle_scale", d.angle_scale}};
}
DesignOutcome DesignFromJson(const nlohmann::json& j) {
  DesignOutcome d;
  d.tau1 = TrialDoubles(j.at("tau1"));
  d.tau2 = TrialDoubles(j.at("tau2"));
  d.status = j.at("status").get<int>();
  d.message = j.at("message").get<std::string>();
  d.evaluations = j.at("evaluations").get<int>();
  d.seconds = TrialDouble(j.at("seconds"));
  d.angle_scale = TrialDouble(j.at("angle_scale"));
  return d;
}

nlohmann::json AssessmentToJson(const Assessment& a) {
  return {{"crlb", ParameterVectorJson(a.crlb)}, {"crlb_twice", ParameterVectorJson(a.crlb_twice)},
          {"crlb_four", ParameterVectorJson(a.crlb_four)},
          {"log_det", a.log_det}, {"peak_torque", {a.peak_torque[0], a.peak_torque[1]}},
          {"peak_angle", {a.peak_angle[0], a.peak_angle[1]}}, {"regular", a.regular}};
}
Assessment AssessmentFromJson(const nlohmann::json& j) {
  Assessment a;
  a.crlb = ParameterVectorFromJson(j.at("crlb"));
  a.crlb_twice = ParameterVectorFromJson(j.at("crlb_twice"));
  a.crlb_four = ParameterVectorFromJson(j.at("crlb_four"));
  a.log_det = TrialDouble(j.at("log_det"));
  const std::vector<double> torque = TrialDoubles(j.at("peak_torque"));
  const std::vector<double> angle = TrialDoubles(j.at("peak_angle"));
  a.peak_torque[0] = torque.at(0);
  a.peak_torque[1] = torque.at(1);
  a.peak_angle[0] = angle.at(0);
  a.peak_angle[1] = angle.at(1);
  a.regular = j.at("regular").get<bool>();
  return a;
}


nlohmann::json FitToJson(const Fit& f) {
  return {{"estimate", ParameterVectorJson(f.estimate)}, {"usable", f.usable},
          {"converged", f.converged}, {"status", f.status}, {"message", f.message},
          {"seconds", f.seconds}};
}
Fit FitFromJson(const nlohmann::json& j) {
  Fit f;
  f.estimate = ParameterVectorFromJson(j.at("estimate"));
  f.usable = j.at("usable").get<bool>();
  f.converged = j.at("converged").get<bool>();
  f.status = j.at("status").get<std::string>();
  f.message = j.value("message", std::string());  // absent in trial files before 2026-12-24
  f.seconds = TrialDouble(j.at("seconds"));
  return f;
}


void WriteFiles(const CommonOptions& common, const Spec& spec, const Results& r) {
  WriteSummaryFiles(common, spec, r);
  WriteSeries(common, spec, r);
  WriteBarCharts(common, spec, r);
}

std::string WriteMarkdown(const CommonOptions& common, const Spec& spec, const Results& r,
                          const Verdict& verdict) {
  const double reference_worst = r.assessments[r.scaled_index].crlb.maxCoeff();
  std::string md = fmt::format(
      "# Excitation design at equal limits ({})\n\n"
      "Paper gyroscope (Eq. 35), {:g} s at {:g} Hz from rest. Limits: the default multisine's own "
      "peak torque {:.4g} mN·m and peak angle {:.4g} deg (CVODE). Designs: `DesignExcitation` with "
      "the `hosmid design-excitation` defaults, {} criterion evaluations each (minimax {:.1f} s, "
      "D-optimal {:.1f} s; {}, {}). Output-error fits: `Identify` (estimator output-error from "
      "separated, nominal model), {} seeds per σ.\n\n",
      common.name, spec.duration_s, spec.rate_hz, 1e3 * r.max_torque, r.max_angle / kDegree, spec.evaluations, r.designs[0].seconds,
      r.designs[1].seconds, r.designs[0].message, r.designs[1].message, common.seeds);

  md += "## Predicted bound: relative CRLB std per unit noise (σ = 1 rad; multiply by σ)\n\n";
  Table crlb_md;
  crlb_md.header = {"excitation"};
  for (std::string_view n : kParameterNames) crlb_md.header.emplace_back(n);
  for (const char* h : {"worst", "gain vs scaled", "peak τ1, τ2 (mN·m)", "peak θ, ψ (deg)"}) crlb_md.header.emplace_back(h);
  for (std::size_t e = 0; e < r.excitations.size(); ++e) {
    const Assessment& a = r.assessments[e];
    std::vector<std::string> row{r.excitations[e].key};
    for (int k = 0; k < 7; ++k) row.push_back(FormatNumber(a.crlb[k]));
    Eigen::Index worst = 0;
    const double w = a.crlb.maxCoeff(&worst);
    row.push_back(fmt::format("{} ({})", FormatNumber(w), kParameterNames[static_cast<std::size_t>(worst)]));
    row.push_back(fmt::format("{:.2f}×", reference_worst / w));
    row.push_back(fmt::format("{:.3g}, {:.3g}", 1e3 * a.peak_torque[0], 1e3 * a.peak_torque[1]));
    row.push_back(fmt::format("{:.3g}, {:.3g}", a.peak_angle[0] / kDegree, a.peak_angle[1] / kDegree));
    crlb_md.rows.push_back(std::move(row));
  }
  md += crlb_md.ToMarkdown();

  for (std::size_t s = 0; s < spec.sigmas.size(); ++s) {
    md += fmt::format("\n## Monte Carlo at σ = {:g} rad: output-error relative RMSE (RMSE / CRLB)\n\n", spec.sigmas[s]);
    Table t;
    t.header = {"excitation", "converged"};
    for (std::string_view n : kParameterNames) t.header.emplace_back(n);
    t.header.emplace_back("worst RMSE");
    t.header.emplace_back("MC gain vs scaled");
    t.header.emplace_back("s / fit");
    for (std::size_t e = 0; e < r.excitations.size(); ++e) {
      const Cell& c = r.cells[e][s];
      std::vector<std::string> row{r.excitations[e].key, fmt::format("{}/{}", c.converged, c.trials)};
      for (int k = 0; k < 7; ++k) {
        row.push_back(fmt::format("{} ({})", FormatPercent(c.relative_rmse[k]), FormatNumber(c.efficiency[k], 2)));
      }
      row.push_back(FormatPercent(c.worst_relative_rmse));
      row.push_back(fmt::format("{:.2f}×", r.cells[r.scaled_index][s].worst_relative_rmse / c.worst_relative_rmse));
      row.push_back(FormatNumber(c.mean_seconds, 2));
      t.rows.push_back(std::move(row));
    }
    md += t.ToMarkdown();
  }

  md += fmt::format(
      "\n## Record length for a {:g} relative std of the worst parameter\n\n"
      "Worst relative CRLB std per rad of the record (T = {:g} s) and of the record played 2 and 4 "
      "times back to back; it falls as T^(−α). T_meas interpolates these three bounds log-log "
      "(extrapolating with the nearest pair's α); T_½ assumes the 1/√T of a long stationary record "
      "from T.\n\n",
      kTargetRelativeStd, spec.duration_s);
  Table length_md;
  length_md.header = {"excitation", "worst at T", "at 2T", "at 4T", "α (T→2T)", "α (2T→4T)"};
  for (double sigma : spec.sigmas) {
    length_md.header.push_back(fmt::format("T_meas at σ = {:g} (s)", sigma));
    length_md.header.push_back(fmt::format("T_½ at σ = {:g} (s)", sigma));
  }
  for (std::size_t e = 0; e < r.excitations.size(); ++e) {
    std::vector<std::string> row{r.excitations[e].key, FormatNumber(r.lengths[e].worst[0]),
                                 FormatNumber(r.lengths[e].worst[1]), FormatNumber(r.lengths[e].worst[2]),
                                 FormatNumber(r.lengths[e].alpha_1_2), FormatNumber(r.lengths[e].alpha_2_4)};
    for (std::size_t s = 0; s < spec.sigmas.size(); ++s) {
      row.push_back(FormatNumber(r.lengths[e].needed_s[s]));
      row.push_back(FormatNumber(r.lengths[e].needed_sqrt_s[s]));
    }
    length_md.rows.push_back(std::move(row));
  }
  md += length_md.ToMarkdown();

  md += fmt::format(
      "\n## Part 3: the paper's pipeline under these excitations\n\n"
      "Relative error |p̂ − p| / |p| of the paper's pipeline (Euler HOSM, Eq. 28, Eq. 31, Eq. 11) and "
      "of paper-taylor (its estimator on Taylor HOSM), equation-error window from {:g} s; σ = {:g} is the "
      "median over {} seeds.\n\n",
      kSkipSeconds, kPaperSigma, spec.paper_seeds);
  Table paper_md;
  paper_md.header = {"excitation", "pipeline", "noise"};
  for (std::string_view n : kParameterNames) paper_md.header.emplace_back(n);
  {
    std::vector<std::string> t1{"paper, published", "Table 1", "0"}, t2{"paper, published", "Table 2", FormatNumber(kPaperSigma)};
    for (int k = 0; k < 7; ++k) {
      t1.push_back(FormatPercent(PaperTable1RelativeErrors()[k]));
      t2.push_back(FormatPercent(PaperTable2RelativeErrors()[k]));
    }
    paper_md.rows.push_back(std::move(t1));
    paper_md.rows.push_back(std::move(t2));
  }
  for (std::size_t e = 0; e < r.excitations.size(); ++e) {
    for (std::size_t p = 0; p < r.paper_pipelines.size(); ++p) {
      const PaperCell& c = r.paper_cells[e][p];
      std::vector<std::string> a{r.excitations[e].key, r.paper_pipelines[p].key, "0"};
      std::vector<std::string> b{r.excitations[e].key, r.paper_pipelines[p].key,
                                 fmt::format("{} ({}/{} usable)", FormatNumber(kPaperSigma), c.usable, c.trials)};
      for (int k = 0; k < 7; ++k) {
        a.push_back(FormatPercent(c.noiseless[k]));
        b.push_back(FormatPercent(c.noisy_median[k]));
      }
      paper_md.rows.push_back(std::move(a));
      paper_md.rows.push_back(std::move(b));
    }
  }
  md += paper_md.ToMarkdown();
  for (std::size_t e = 0; e < r.excitations.size(); ++e) {
    for (std::size_t p = 0; p < r.paper_pipelines.size(); ++p) {
      if (r.paper_cells[e][p].noiseless_status.empty()) continue;
      md += fmt::format("{}- {} / {}, noiseless: {}\n", md.ends_with("|\n") ? "\n" : "", r.excitations[e].key,
                        r.paper_pipelines[p].key, r.paper_cells[e][p].noiseless_status);
    }
  }
  md += "\n## Pass criterion\n\n" + verdict.ToMarkdown();
  WriteText(common.out / "excitation_design.md", md);
  return md;
}

nlohmann::json Json(const CommonOptions& common, const Spec& spec, const Results& r) {
  nlohmann::json json;
  json["config"] = CommonConfigJson(common);
  json["config"]["duration_s"] = spec.duration_s;
  json["config"]["rate_hz"] = spec.rate_hz;
  json["config"]["sigmas_rad"] = spec.sigmas;
  json["config"]["evaluations"] = spec.evaluations;
  json["config"]["paper_seeds"] = spec.paper_seeds;
  json["config"]["phase_seed"] = spec.phase_seed;
  json["config"]["max_torque_nm"] = r.max_torque;
  json["config"]["max_angle_rad"] = r.max_angle;
  json["config"]["design"] = {{"max_frequency_hz", r.design_options.max_frequency_hz},
                              {"min_frequency_hz", r.design_options.min_frequency_hz},
                              {"design_rate_hz", r.design_options.design_rate_hz},
                              {"frequencies", r.design_options.frequencies},
                              {"fade_s", r.design_options.fade_s}};
  for (std::size_t d = 0; d < 2; ++d) {
    json["results"]["designs"][DesignCriterionName(r.criteria[d])] = {
        {"status", r.designs[d].message}, {"evaluations", r.designs[d].evaluations},
        {"seconds", r.designs[d].seconds}, {"angle_scale", r.designs[d].angle_scale},
        {"predicted_gain", r.predicted_gain[d]}, {"monte_carlo_gain", r.measured_gain[d]}};
  }
  for (std::size_t e = 0; e < r.excitations.size(); ++e) {
    nlohmann::json j{{"key", r.excitations[e].key}, {"label", r.excitations[e].label}};
    const Assessment& a = r.assessments[e];
    for (int k = 0; k < 7; ++k) {
      const std::string name(kParameterNames[k]);
      j["relative_crlb_per_rad"][name] = a.crlb[k];
      j["relative_crlb_per_rad_2T"][name] = a.crlb_twice[k];
      j["relative_crlb_per_rad_4T"][name] = a.crlb_four[k];
    }
    j["log_det_relative_covariance"] = a.log_det;
    j["peak_torque_nm"] = {a.peak_torque[0], a.peak_torque[1]};
    j["peak_angle_rad"] = {a.peak_angle[0], a.peak_angle[1]};
    j["alpha_T_2T"] = r.lengths[e].alpha_1_2;
    j["alpha_2T_4T"] = r.lengths[e].alpha_2_4;
    for (std::size_t s = 0; s < spec.sigmas.size(); ++s) {
      const Cell& c = r.cells[e][s];
      nlohmann::json m{{"sigma_rad", spec.sigmas[s]}, {"converged", c.converged}, {"usable", c.usable}, {"trials", c.trials},
                       {"worst_relative_rmse", c.worst_relative_rmse},
                       {"record_length_needed_s", r.lengths[e].needed_s[s]},
                       {"record_length_needed_sqrt_s", r.lengths[e].needed_sqrt_s[s]}};
      for (int k = 0; k < 7; ++k) {
        const std::string name(kParameterNames[k]);
        m["relative_rmse"][name] = c.relative_rmse[k];
        m["rmse_over_crlb"][name] = c.efficiency[k];
      }
      j["monte_carlo"].push_back(m);
    }
    for (std::size_t p = 0; p < r.paper_pipelines.size(); ++p) {
      nlohmann::json q{{"pipeline", r.paper_pipelines[p].key}};
      for (int k = 0; k < 7; ++k) {
        const std::string name(kParameterNames[k]);
        q["noiseless"][name] = r.paper_cells[e][p].noiseless[k];
        q["median_at_1e-6"][name] = r.paper_cells[e][p].noisy_median[k];
      }
      q["noiseless_status"] = r.paper_cells[e][p].noiseless_status;
      q["usable_at_1e-6"] = r.paper_cells[e][p].usable;
      j["paper_pipeline"].push_back(q);
    }
    json["results"]["excitations"].push_back(j);
  }
  return json;
}

}  // namespace hosmid::experiments::excitation_design
