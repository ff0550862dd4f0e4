// exp_excitation_design: which torques should the experimenter apply? Six excitations of
// the paper's gyroscope at EQUAL limits — the default multisine's own peak torque and peak
// angle on the nonlinear (CVODE) response, as `hosmid design-excitation` uses by default
// (docs/excitation_design.md) — compared by their predicted Cramér–Rao bound and by the
// Monte Carlo accuracy of the output-error fit, and the paper's own pipeline run on them.
//
// Excitations (--duration s, default 10 s, at --rate Hz, default 3 kHz; all from rest):
//   default       the docs/conventions.md §4 multisine (core/excitation.h) as is;
//   scaled        the same scaled to the limits (ScaledDefaultMultisine);
//   random-phase  the same frequencies and amplitudes, phases uniform in [0, 2π) from a
//                 fixed-seed std::mt19937_64 (--phase-seed), faded in over 0.5 s, scaled
//                 to the limits;
//   one-channel   the paper's "torque to each channel independently": τ1's multisine on
//                 the first half of the record only, τ2's on the second half only, each
//                 faded in and out over 0.5 s (raised cosine), scaled to the limits;
//   minimax       DesignExcitation, minimax criterion (worst relative CRLB);
//   d-optimal     DesignExcitation, D-optimal criterion (log det of the relative covariance);
// "scaled to the limits" = one factor on both channels so that the larger channel peak is
// the torque limit, then reduced (0.999 × the linear estimate, repeated) until the peak
// angle on the CVODE response is within the angle limit — as ScaledDefaultMultisine. The
// designs use the options of `hosmid design-excitation` with its defaults (burst band
// 0.5–1.5 × the nutation frequency, design grid max(1000 Hz, 4 × its top) or the rate,
// --evaluations budget), the truth as prior.
//
// Part 2, per excitation: the relative CRLB std per parameter per unit noise
// (AssessExcitation: x(t_0) a nuisance, as in the fit); the output-error fit (the
// Identify library call of `hosmid identify`, estimator output-error started from
// separated, nominal model, 3 RK4 substeps as the other experiments use) on --seeds noisy
// records per σ ∈ --sigmas (default 1e-6, 1e-5 rad; trial i of a σ uses seed --seed + i):
// relative RMSE over the converged fits (status success: the fit's residual reached the
// noise level; a not-converged fit is a local minimum the estimator itself flags, counted
// apart), RMSE / CRLB; and the record length needed for a 1e-3 relative std of the
// worst parameter at each σ. The bound's std c falls as T^(−α): it is computed for the
// record and for the record played 2 and 4 times back to back (each copy starting where
// the previous one ended), T_needed interpolates c(T), c(2T), c(4T) log-log (beyond, the
// nearest pair's power law); the table also gives the 1/√T figure T (σ c_T / 1e-3)² of a
// long stationary record.
//
// Part 3: the paper's pipeline (Euler HOSM, Eq. 28, Eq. 31, Eq. 11) and paper-taylor
// (its estimator on Taylor HOSM) on every excitation, noiseless and at σ = 1e-6 rad
// (median over --paper-seeds seeds, as exp_paper_tables), against the paper's Tables 1–2:
// does the one-channel excitation the paper describes (or a design) bring our
// reproduction to the paper's published errors?
//
// Pass criterion: (1) for both designs and at every σ, the Monte Carlo gain of the worst
// relative RMSE over the scaled default multisine confirms the predicted gain of the worst
// relative CRLB within 30 % (ratio in [0.7, 1.3]); (2) every excitation stays within the
// limits on the nonlinear response (peak torque ≤ limit, peak angle ≤ 1.001 × limit);
// (3) the minimax design's worst relative CRLB is below the scaled default's; (4) at least
// 90 % of the fits of every excitation converge.
//
// Outputs in --out: results.json, excitation_design.md, summary.csv (per excitation,
// σ, parameter), trials.csv (every fit), record_length.csv, paper_pipeline.csv,
// series.csv + torques_responses.{gp,png} (the first seconds of every excitation),
// crlb_bars.{csv,gp,png} (relative CRLB per parameter per excitation at σ = 1e-6),
// rmse_bars.{csv,gp,png} (Monte Carlo relative RMSE at the largest σ).

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

// CLI11's header-only string splitting, inlined into this file's integer options, trips
// GCC 12's -Wnull-dereference (a false positive inside std::string's move).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <CLI/CLI.hpp>
#pragma GCC diagnostic pop
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/dynamics.h"
#include "core/excitation.h"
#include "core/parameters.h"
#include "estimators/identify.h"
#include "experiments/support/experiment.h"
#include "experiments/support/pipelines.h"
#include "experiments/support/plots.h"
#include "experiments/support/trials.h"
#include "solvers/excitation_design.h"
#include "solvers/simulator.h"

namespace hosmid::experiments {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kDegree = std::numbers::pi / 180.0;
// Fade-in and fade-out of the multisine variants, s (the default multisine's).
constexpr double kFadeS = 0.5;
// The target of the record-length column: worst-parameter relative std.
constexpr double kTargetRelativeStd = 1e-3;
// The noise level of the CRLB bar chart and part 3's noisy table, rad.
constexpr double kPaperSigma = 1e-6;

// Raised-cosine ramp from 0 at s = 0 to 1 at s = width.
double Ramp(double s, double width) {
  if (s <= 0.0) return 0.0;
  if (s >= width) return 1.0;
  return 0.5 * (1.0 - std::cos(std::numbers::pi * s / width));
}

// The docs/conventions.md §4 multisine's amplitudes and frequencies per channel.
constexpr double kAmplitude[3] = {5e-3, 3e-3, 2e-3};
constexpr double kFrequency[2][3] = {{0.31, 1.13, 2.71}, {0.23, 1.57, 2.93}};

// Σ_i a_i sin(2π f_ci s + φ_ci) on channel c.
double Multisine(int channel, double s, const double (&phase)[2][3]) {
  double v = 0.0;
  for (int i = 0; i < 3; ++i) v += kAmplitude[i] * std::sin(kTwoPi * kFrequency[channel][i] * s + phase[channel][i]);
  return v;
}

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

void Scale(double s, TorqueProfile* u) {
  for (double& v : u->tau1) v *= s;
  for (double& v : u->tau2) v *= s;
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

struct Excitation {
  std::string key;
  std::string label;
  TorqueProfile u;
};

// --- trial results -------------------------------------------------------------------

struct DesignOutcome {
  std::vector<double> tau1, tau2;
  int status = 0;
  std::string message;
  int evaluations = 0;
  double seconds = 0.0;
  double angle_scale = 1.0;
};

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

struct Assessment {  // AssessExcitation at T and at 2T
  ParameterVector crlb = ParameterVector::Constant(std::nan(""));
  ParameterVector crlb_twice = ParameterVector::Constant(std::nan(""));  // 2T
  ParameterVector crlb_four = ParameterVector::Constant(std::nan(""));   // 4T
  double log_det = std::nan("");
  double peak_torque[2] = {0.0, 0.0};
  double peak_angle[2] = {0.0, 0.0};
  bool regular = false;
};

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

struct Fit {  // one output-error fit
  ParameterVector estimate = ParameterVector::Constant(std::nan(""));
  bool usable = false;     // Summary::IsUsable (kSuccess or kNotConverged)
  bool converged = false;  // kSuccess: the fit reached the noise level (the RMSE's fits)
  std::string status;
  double seconds = 0.0;
};

nlohmann::json FitToJson(const Fit& f) {
  return {{"estimate", ParameterVectorJson(f.estimate)}, {"usable", f.usable},
          {"converged", f.converged}, {"status", f.status},
          {"seconds", f.seconds}};
}
Fit FitFromJson(const nlohmann::json& j) {
  Fit f;
  f.estimate = ParameterVectorFromJson(j.at("estimate"));
  f.usable = j.at("usable").get<bool>();
  f.converged = j.at("converged").get<bool>();
  f.status = j.at("status").get<std::string>();
  f.seconds = TrialDouble(j.at("seconds"));
  return f;
}

struct FitTrial {
  std::size_t excitation = 0;
  std::size_t sigma = 0;
  std::uint64_t seed = 0;
};

struct Cell {  // one (excitation, σ) over its seeds
  ParameterVector rmse = ParameterVector::Constant(std::nan(""));
  ParameterVector relative_rmse = ParameterVector::Constant(std::nan(""));
  ParameterVector relative_crlb = ParameterVector::Constant(std::nan(""));  // at this σ
  ParameterVector efficiency = ParameterVector::Constant(std::nan(""));     // RMSE / CRLB
  double worst_relative_rmse = std::nan("");
  int converged = 0;  // the fits the RMSE is over
  int usable = 0;
  int trials = 0;
  double mean_seconds = 0.0;
};

std::string Percent(double relative) { return FormatPercent(relative); }

int Run(int argc, char** argv) {
  CommonOptions common;
  common.name = "exp_excitation_design";
  double duration_s = 10.0;
  double rate_hz = 3000.0;
  std::vector<double> sigmas{1e-6, 1e-5};
  int evaluations = 450;  // the command's default
  int paper_seeds = 10;
  std::uint64_t phase_seed = 7;
  double plot_seconds = 3.0;
  CLI::App app{"Excitations at equal limits: predicted CRLB, Monte Carlo output-error RMSE, and "
               "the paper's pipeline under them"};
  AddCommonOptions(&app, &common, 20);
  app.add_option("--duration", duration_s, "record length, s")->capture_default_str();
  app.add_option("--rate", rate_hz, "sample rate, Hz")->capture_default_str();
  app.add_option("--sigmas", sigmas, "noise levels 1σ of the Monte Carlo fits, rad")->capture_default_str();
  app.add_option("--evaluations", evaluations, "design budget (criterion evaluations) per design")
      ->capture_default_str();
  app.add_option("--paper-seeds", paper_seeds, "noise seeds of part 3 at σ = 1e-6 (median)")
      ->capture_default_str();
  app.add_option("--phase-seed", phase_seed, "seed of the random-phase multisine's phases")
      ->capture_default_str();
  app.add_option("--plot-seconds", plot_seconds, "length of the time-series plots, s")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  if (common.quick) {
    duration_s = 3.0;
    common.seeds = 2;
    evaluations = 60;
    paper_seeds = 1;
    plot_seconds = 2.0;
  }
  FinishCommonOptions(&common);
  if (!(duration_s > 2.0 * kFadeS) || !std::isfinite(duration_s)) {
    throw std::invalid_argument(fmt::format("--duration must exceed {} s (the fades), got {}", 2.0 * kFadeS, duration_s));
  }
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz)) {
    throw std::invalid_argument(fmt::format("--rate must be positive, got {}", rate_hz));
  }
  if (sigmas.empty()) throw std::invalid_argument("--sigmas needs at least one noise level");
  for (double s : sigmas) {
    if (!(s > 0.0) || !std::isfinite(s)) throw std::invalid_argument(fmt::format("--sigmas must be > 0, got {}", s));
  }
  if (evaluations < 1) throw std::invalid_argument("--evaluations must be ≥ 1");
  if (paper_seeds < 1) throw std::invalid_argument("--paper-seeds must be ≥ 1");

  const Parameters truth = Parameters::Paper();
  const ParameterVector truth_vector = ToVector(truth);
  const std::vector<double> grid = UniformTimeGrid(duration_s, rate_hz);

  // The limits: the default multisine's own peak torque and CVODE peak angle (as
  // design_excitation_command.cc takes them when --max-torque / --max-angle-deg are not given).
  const TorqueProfile default_multisine = MultisineExcitation(grid);
  const double max_torque = PeakTorque(default_multisine);
  const double max_angle = PeakAngle(SimulateTruth(truth, default_multisine));

  // The designs (the command's defaults).
  ExcitationDesignOptions design_options;
  design_options.duration_s = duration_s;
  design_options.rate_hz = rate_hz;
  design_options.max_torque_nm = max_torque;
  design_options.max_angle_rad = max_angle;
  design_options.max_frequency_hz = 1.5 * NutationFrequency(truth) / kTwoPi;
  design_options.min_frequency_hz =
      std::min(0.5 * NutationFrequency(truth) / kTwoPi, 0.5 * design_options.max_frequency_hz);
  design_options.design_rate_hz = std::min(rate_hz, std::max(1000.0, 4.0 * design_options.max_frequency_hz));
  design_options.max_evaluations = evaluations;
  const DesignCriterion criteria[2] = {DesignCriterion::kMinimax, DesignCriterion::kDOptimal};
  const std::vector<DesignOutcome> designs = RunTrials<DesignOutcome>(
      common, "designs", "designs", 2,
      [&](std::size_t i) {
        ExcitationDesignOptions o = design_options;
        o.criterion = criteria[i];
        const ExcitationDesignResult r = DesignExcitation(truth, o);
        if (r.status.code == StatusCode::kFailure) {
          throw std::runtime_error(fmt::format("{} design failed: {}", DesignCriterionName(o.criterion), r.status.message));
        }
        DesignOutcome d;
        d.tau1 = r.torques.tau1;
        d.tau2 = r.torques.tau2;
        d.status = static_cast<int>(r.status.code);
        d.message = r.status.message;
        d.evaluations = r.evaluations;
        d.seconds = r.seconds;
        d.angle_scale = r.angle_scale;
        return d;
      },
      DesignToJson, DesignFromJson);

  std::vector<Excitation> excitations;
  excitations.push_back({"default", "default multisine", default_multisine});
  excitations.push_back({"scaled", "default multisine scaled to the limits",
                         ScaledDefaultMultisine(truth, grid, max_torque, max_angle)});
  excitations.push_back({"random-phase", "random-phase multisine",
                         ScaleToLimits(truth, RandomPhaseMultisine(grid, phase_seed), max_torque, max_angle)});
  excitations.push_back({"one-channel", "one channel at a time (paper-like)",
                         ScaleToLimits(truth, OneChannelAtATime(grid), max_torque, max_angle)});
  for (std::size_t i = 0; i < 2; ++i) {
    if (designs[i].tau1.size() != grid.size() || designs[i].tau2.size() != grid.size()) {
      throw std::runtime_error("a design's torques do not match the record's grid");
    }
    excitations.push_back({DesignCriterionName(criteria[i]), DesignCriterionName(criteria[i]) + " design",
                           TorqueProfile{grid, designs[i].tau1, designs[i].tau2}});
  }
  const std::size_t ne = excitations.size();
  const std::size_t scaled_index = 1, minimax_index = 4, doptimal_index = 5;

  // The bound at T and at 2T, the peaks.
  const std::vector<Assessment> assessments = RunTrials<Assessment>(
      common, "assessments", "bounds", ne,
      [&](std::size_t e) {
        const ExcitationAssessment a = AssessExcitation(truth, excitations[e].u);
        const ExcitationAssessment twice =
            AssessExcitation(truth, PlayedRepeatedly(excitations[e].u, 2, duration_s, rate_hz));
        const ExcitationAssessment four =
            AssessExcitation(truth, PlayedRepeatedly(excitations[e].u, 4, duration_s, rate_hz));
        Assessment r;
        r.crlb = a.relative_crlb;
        r.crlb_twice = twice.relative_crlb;
        r.crlb_four = four.relative_crlb;
        r.log_det = a.log_det_relative_covariance;
        for (int c = 0; c < 2; ++c) {
          r.peak_torque[c] = a.peak_torque_nm[c];
          r.peak_angle[c] = a.peak_angle_rad[c];
        }
        r.regular = a.regular && twice.regular && four.regular;
        return r;
      },
      AssessmentToJson, AssessmentFromJson);

  // The clean records (CVODE), once per excitation on every rank.
  std::vector<SimulationResult> clean(ne);
  ParallelFor(ne, common.threads, [&](std::size_t e) { clean[e] = SimulateTruth(truth, excitations[e].u); });

  // Part 2: the Monte Carlo output-error fits.
  std::vector<FitTrial> fit_trials;
  for (std::size_t e = 0; e < ne; ++e) {
    for (std::size_t s = 0; s < sigmas.size(); ++s) {
      for (int i = 0; i < common.seeds; ++i) {
        fit_trials.push_back({e, s, common.base_seed + static_cast<std::uint64_t>(i)});
      }
    }
  }
  const std::vector<Fit> fits = RunTrials<Fit>(
      common, "fits", "output-error fits", fit_trials.size(),
      [&](std::size_t i) {
        const FitTrial& trial = fit_trials[i];
        const Recording record = AddNoise(clean[trial.excitation].recording, sigmas[trial.sigma], trial.seed);
        IdentifyOptions options;
        options.estimator = "output-error";
        options.estimator_options.output_error = ExperimentOutputErrorOptions(false);
        const auto begin = std::chrono::steady_clock::now();
        const Identification id = Identify(std::span<const Recording>(&record, 1), {}, options);
        Fit f;
        f.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
        f.usable = id.usable();
        f.converged = f.usable && id.summary.status == StatusCode::kSuccess;
        f.status = std::string(ToString(id.summary.status));
        if (f.usable) f.estimate = ToVector(id.summary.estimate.parameters);
        return f;
      },
      FitToJson, FitFromJson);

  // Part 3: the paper's pipeline (and paper-taylor) noiseless and at σ = 1e-6.
  const std::vector<Pipeline> paper_pipelines{PaperPipeline(), PaperTaylorPipeline()};
  struct PaperTrial {
    std::size_t excitation;
    double sigma;
    std::uint64_t seed;
  };
  std::vector<PaperTrial> paper_trials;
  for (std::size_t e = 0; e < ne; ++e) {
    paper_trials.push_back({e, 0.0, 0});
    for (int i = 0; i < paper_seeds; ++i) {
      paper_trials.push_back({e, kPaperSigma, common.base_seed + static_cast<std::uint64_t>(i)});
    }
  }
  const std::vector<std::vector<PipelineRun>> paper_runs = RunTrials<std::vector<PipelineRun>>(
      common, "paper", "paper pipelines", paper_trials.size(),
      [&](std::size_t i) {
        const PaperTrial& trial = paper_trials[i];
        const Recording record = trial.sigma > 0.0
                                     ? AddNoise(clean[trial.excitation].recording, trial.sigma, trial.seed)
                                     : clean[trial.excitation].recording;
        return RunPipelines(paper_pipelines, record, truth, ExperimentOutputErrorOptions(false));
      },
      PipelineRunsToJson, PipelineRunsFromJson);

  // --- statistics ----------------------------------------------------------------------
  std::vector<std::vector<Cell>> cells(ne, std::vector<Cell>(sigmas.size()));
  for (std::size_t e = 0; e < ne; ++e) {
    for (std::size_t s = 0; s < sigmas.size(); ++s) {
      Cell& c = cells[e][s];
      c.relative_crlb = sigmas[s] * assessments[e].crlb;
      ParameterVector sum_sq = ParameterVector::Zero();
      double seconds = 0.0;
      for (std::size_t i = 0; i < fit_trials.size(); ++i) {
        if (fit_trials[i].excitation != e || fit_trials[i].sigma != s) continue;
        ++c.trials;
        seconds += fits[i].seconds;
        if (fits[i].usable) ++c.usable;
        if (!fits[i].converged) continue;
        const ParameterVector error = fits[i].estimate - truth_vector;
        sum_sq += error.cwiseProduct(error);
        ++c.converged;
      }
      if (c.trials > 0) c.mean_seconds = seconds / c.trials;
      if (c.converged == 0) continue;
      c.rmse = (sum_sq / static_cast<double>(c.converged)).cwiseSqrt();
      c.relative_rmse = c.rmse.cwiseQuotient(truth_vector.cwiseAbs());
      c.efficiency = c.relative_rmse.cwiseQuotient(c.relative_crlb);
      c.worst_relative_rmse = c.relative_rmse.maxCoeff();
    }
  }

  // Record length for kTargetRelativeStd of the worst parameter.
  struct Length {
    std::array<double, 3> worst{};  // worst relative CRLB per rad at T, 2T, 4T
    double alpha_1_2 = std::nan(""), alpha_2_4 = std::nan("");  // c ∝ T^(−α)
    std::vector<double> needed_s, needed_sqrt_s;  // per σ
  };
  std::vector<Length> lengths(ne);
  for (std::size_t e = 0; e < ne; ++e) {
    const Assessment& a = assessments[e];
    Length& l = lengths[e];
    l.worst = {a.crlb.maxCoeff(), a.crlb_twice.maxCoeff(), a.crlb_four.maxCoeff()};
    l.alpha_1_2 = std::log(l.worst[0] / l.worst[1]) / std::log(2.0);
    l.alpha_2_4 = std::log(l.worst[1] / l.worst[2]) / std::log(2.0);
    for (double sigma : sigmas) {
      const double ratio = sigma * l.worst[0] / kTargetRelativeStd;
      l.needed_s.push_back(NeededLength(duration_s, l.worst, kTargetRelativeStd / sigma));
      l.needed_sqrt_s.push_back(duration_s * ratio * ratio);
    }
  }

  // Part 3 statistics: noiseless error, median over the seeds at 1e-6.
  struct PaperCell {
    ParameterVector noiseless = ParameterVector::Constant(std::nan(""));
    ParameterVector noisy_median = ParameterVector::Constant(std::nan(""));
    std::string noiseless_status;  // "" when usable, else status: message
    int usable = 0, trials = 0;
  };
  std::vector<std::vector<PaperCell>> paper_cells(ne, std::vector<PaperCell>(paper_pipelines.size()));
  for (std::size_t e = 0; e < ne; ++e) {
    for (std::size_t p = 0; p < paper_pipelines.size(); ++p) {
      PaperCell& c = paper_cells[e][p];
      std::array<std::vector<double>, 7> noisy;
      for (std::size_t i = 0; i < paper_trials.size(); ++i) {
        if (paper_trials[i].excitation != e) continue;
        const PipelineRun& r = paper_runs[i][p];
        if (paper_trials[i].sigma == 0.0) {
          c.noiseless = r.relative_error;
          if (!r.usable) {
            c.noiseless_status = fmt::format("{}: {}", ToString(r.summary.status), r.summary.message);
          }
          continue;
        }
        ++c.trials;
        if (r.usable) ++c.usable;
        for (int k = 0; k < 7; ++k) noisy[static_cast<std::size_t>(k)].push_back(r.relative_error[k]);
      }
      for (int k = 0; k < 7; ++k) c.noisy_median[k] = Median(noisy[static_cast<std::size_t>(k)]);
    }
  }

  // --- files ---------------------------------------------------------------------------
  Table summary_csv;
  summary_csv.header = {"excitation", "sigma_rad", "parameter", "converged", "usable", "trials", "relative_crlb",
                        "relative_rmse", "rmse_over_crlb", "rmse"};
  for (std::size_t e = 0; e < ne; ++e) {
    for (std::size_t s = 0; s < sigmas.size(); ++s) {
      const Cell& c = cells[e][s];
      for (int k = 0; k < 7; ++k) {
        summary_csv.rows.push_back({excitations[e].key, CsvNumber(sigmas[s]), std::string(kParameterNames[k]),
                                    std::to_string(c.converged), std::to_string(c.usable), std::to_string(c.trials), CsvNumber(c.relative_crlb[k]),
                                    CsvNumber(c.relative_rmse[k]), CsvNumber(c.efficiency[k]), CsvNumber(c.rmse[k])});
      }
    }
  }
  WriteText(common.out / "summary.csv", summary_csv.ToCsv());

  Table trials_csv;
  trials_csv.header = {"excitation", "sigma_rad", "seed", "status", "usable", "converged", "seconds"};
  for (std::string_view n : kParameterNames) trials_csv.header.emplace_back(n);
  for (std::size_t i = 0; i < fit_trials.size(); ++i) {
    std::vector<std::string> row{excitations[fit_trials[i].excitation].key, CsvNumber(sigmas[fit_trials[i].sigma]),
                                 std::to_string(fit_trials[i].seed), fits[i].status, fits[i].usable ? "1" : "0",
                                 fits[i].converged ? "1" : "0",
                                 CsvNumber(fits[i].seconds)};
    for (int k = 0; k < 7; ++k) row.push_back(CsvNumber(fits[i].estimate[k]));
    trials_csv.rows.push_back(std::move(row));
  }
  WriteText(common.out / "trials.csv", trials_csv.ToCsv());

  Table length_csv;
  length_csv.header = {"excitation", "worst_relative_crlb_T", "worst_relative_crlb_2T", "worst_relative_crlb_4T",
                        "alpha_T_2T", "alpha_2T_4T"};
  for (double sigma : sigmas) {
    length_csv.header.push_back(fmt::format("needed_s_sigma_{:g}", sigma));
    length_csv.header.push_back(fmt::format("needed_sqrt_s_sigma_{:g}", sigma));
  }
  for (std::size_t e = 0; e < ne; ++e) {
    std::vector<std::string> row{excitations[e].key, CsvNumber(lengths[e].worst[0]), CsvNumber(lengths[e].worst[1]),
                                 CsvNumber(lengths[e].worst[2]), CsvNumber(lengths[e].alpha_1_2),
                                 CsvNumber(lengths[e].alpha_2_4)};
    for (std::size_t s = 0; s < sigmas.size(); ++s) {
      row.push_back(CsvNumber(lengths[e].needed_s[s]));
      row.push_back(CsvNumber(lengths[e].needed_sqrt_s[s]));
    }
    length_csv.rows.push_back(std::move(row));
  }
  WriteText(common.out / "record_length.csv", length_csv.ToCsv());

  Table paper_csv;
  paper_csv.header = {"excitation", "pipeline", "noise", "usable"};
  for (std::string_view n : kParameterNames) paper_csv.header.emplace_back(n);
  for (std::size_t e = 0; e < ne; ++e) {
    for (std::size_t p = 0; p < paper_pipelines.size(); ++p) {
      const PaperCell& c = paper_cells[e][p];
      std::vector<std::string> a{excitations[e].key, paper_pipelines[p].key, "0", ""};
      std::vector<std::string> b{excitations[e].key, paper_pipelines[p].key, CsvNumber(kPaperSigma),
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

  // The first seconds of every excitation: torques (mN·m) and angles (deg).
  {
    std::vector<std::vector<double>> columns;
    std::vector<std::string> names{"t"};
    std::vector<double> t;
    const std::size_t stride = std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(rate_hz / 1500.0)));
    std::vector<std::size_t> rows;
    for (std::size_t k = 0; k < grid.size() && grid[k] - grid.front() <= plot_seconds; k += stride) rows.push_back(k);
    for (std::size_t k : rows) t.push_back(grid[k]);
    columns.push_back(t);
    for (std::size_t e = 0; e < ne; ++e) {
      std::vector<double> tau1, tau2, theta, psi;
      for (std::size_t k : rows) {
        tau1.push_back(1e3 * excitations[e].u.tau1[k]);
        tau2.push_back(1e3 * excitations[e].u.tau2[k]);
        theta.push_back(clean[e].states[k][0] / kDegree);
        psi.push_back(clean[e].states[k][2] / kDegree);
      }
      for (auto* v : {&tau1, &tau2, &theta, &psi}) columns.push_back(std::move(*v));
      for (const char* n : {"tau1_mNm", "tau2_mNm", "theta_deg", "psi_deg"}) {
        names.push_back(fmt::format("{}_{}", excitations[e].key, n));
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
        ne, plot_seconds, 1e3 * max_torque, max_angle / kDegree);
    for (std::size_t e = 0; e < ne; ++e) {
      const std::size_t col = 2 + 4 * e;
      script += fmt::format(
          "set title \"{}: torques\" noenhanced\nset ylabel 'mN·m'\nset yrange [{}:{}]\n"
          "plot 'series.csv' using 1:{} with lines lw 1.2 lc rgb '#b2182b' title 'tau1', "
          "'' using 1:{} with lines lw 1.2 lc rgb '#2166ac' title 'tau2'\n"
          "set title \"{}: angles (CVODE)\" noenhanced\nset ylabel 'deg'\nset yrange [{}:{}]\n"
          "plot 'series.csv' using 1:{} with lines lw 1.2 lc rgb '#b2182b' title 'theta', "
          "'' using 1:{} with lines lw 1.2 lc rgb '#2166ac' title 'psi'\n",
          excitations[e].label, -1.15e3 * max_torque, 1.15e3 * max_torque, col, col + 1, excitations[e].label,
          -1.15 * max_angle / kDegree, 1.15 * max_angle / kDegree, col + 2, col + 3);
    }
    script += "unset multiplot\n";
    RunGnuplot(common.out, "torques_responses", script);
  }
  {
    std::vector<BarSeries> crlb_series, rmse_series;
    for (std::size_t e = 0; e < ne; ++e) {
      crlb_series.push_back({excitations[e].key, kPaperSigma * assessments[e].crlb});
      rmse_series.push_back({excitations[e].key, cells[e].back().relative_rmse});
    }
    WriteRelativeErrorBarChart(common.out, "crlb_bars",
                               fmt::format("Relative CRLB std per parameter at sigma = {:g} rad ({:g} s at {:g} Hz, equal limits)",
                                           kPaperSigma, duration_s, rate_hz),
                               crlb_series);
    WriteRelativeErrorBarChart(common.out, "rmse_bars",
                               fmt::format("Output-error relative RMSE at sigma = {:g} rad ({} seeds)", sigmas.back(),
                                           common.seeds),
                               rmse_series);
  }

  // --- verdict -------------------------------------------------------------------------
  Verdict verdict;
  const double reference_worst = assessments[scaled_index].crlb.maxCoeff();
  std::vector<std::vector<double>> predicted_gain(2), measured_gain(2);
  for (std::size_t d = 0; d < 2; ++d) {
    const std::size_t e = d == 0 ? minimax_index : doptimal_index;
    for (std::size_t s = 0; s < sigmas.size(); ++s) {
      const double predicted = reference_worst / assessments[e].crlb.maxCoeff();
      const double measured = cells[scaled_index][s].worst_relative_rmse / cells[e][s].worst_relative_rmse;
      predicted_gain[d].push_back(predicted);
      measured_gain[d].push_back(measured);
      const double ratio = measured / predicted;
      verdict.Check(fmt::format("{} at σ = {:g}: Monte Carlo gain of the worst relative RMSE within 30 % of the "
                                "predicted gain of the worst relative CRLB",
                                excitations[e].key, sigmas[s]),
                    ratio >= 0.7 && ratio <= 1.3,
                    fmt::format("predicted {:.3g}×, Monte Carlo {:.3g}× (ratio {:.3g})", predicted, measured, ratio));
    }
  }
  {
    double worst_torque = 0.0, worst_angle = 0.0;
    for (const Assessment& a : assessments) {
      worst_torque = std::max({worst_torque, a.peak_torque[0] / max_torque, a.peak_torque[1] / max_torque});
      worst_angle = std::max({worst_angle, a.peak_angle[0] / max_angle, a.peak_angle[1] / max_angle});
    }
    verdict.Check("every excitation within the limits on the CVODE response (torque ≤ limit, angle ≤ 1.001 × limit)",
                  worst_torque <= 1.0 + 1e-12 && worst_angle <= 1.001,
                  fmt::format("largest peak torque {:.4g} × limit, peak angle {:.4g} × limit", worst_torque, worst_angle));
  }
  verdict.Check("minimax design's worst relative CRLB below the scaled default multisine's",
                assessments[minimax_index].crlb.maxCoeff() < reference_worst,
                fmt::format("{:.4g} vs {:.4g} per rad", assessments[minimax_index].crlb.maxCoeff(), reference_worst));
  {
    double worst_fraction = 1.0;
    std::string where = "-";
    for (std::size_t e = 0; e < ne; ++e) {
      for (std::size_t s = 0; s < sigmas.size(); ++s) {
        const double f = static_cast<double>(cells[e][s].converged) / std::max(1, cells[e][s].trials);
        if (f < worst_fraction) {
          worst_fraction = f;
          where = fmt::format("{} at σ = {:g}", excitations[e].key, sigmas[s]);
        }
      }
    }
    verdict.Check("≥ 90 % of the output-error fits of every excitation converged", worst_fraction >= 0.9,
                  fmt::format("lowest {:.3g} ({})", worst_fraction, where));
  }

  // --- Markdown ------------------------------------------------------------------------
  std::string md = fmt::format(
      "# Excitation design at equal limits ({})\n\n"
      "Paper gyroscope (Eq. 35), {:g} s at {:g} Hz from rest. Limits: the default multisine's own "
      "peak torque {:.4g} mN·m and peak angle {:.4g} deg (CVODE). Designs: `DesignExcitation` with "
      "the `hosmid design-excitation` defaults, {} criterion evaluations each (minimax {:.1f} s, "
      "D-optimal {:.1f} s; {}, {}). Output-error fits: `Identify` (estimator output-error from "
      "separated, nominal model), {} seeds per σ.\n\n",
      common.name, duration_s, rate_hz, 1e3 * max_torque, max_angle / kDegree, evaluations, designs[0].seconds,
      designs[1].seconds, designs[0].message, designs[1].message, common.seeds);

  md += "## Predicted bound: relative CRLB std per unit noise (σ = 1 rad; multiply by σ)\n\n";
  Table crlb_md;
  crlb_md.header = {"excitation"};
  for (std::string_view n : kParameterNames) crlb_md.header.emplace_back(n);
  for (const char* h : {"worst", "gain vs scaled", "peak τ1, τ2 (mN·m)", "peak θ, ψ (deg)"}) crlb_md.header.emplace_back(h);
  for (std::size_t e = 0; e < ne; ++e) {
    const Assessment& a = assessments[e];
    std::vector<std::string> row{excitations[e].key};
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

  for (std::size_t s = 0; s < sigmas.size(); ++s) {
    md += fmt::format("\n## Monte Carlo at σ = {:g} rad: output-error relative RMSE (RMSE / CRLB)\n\n", sigmas[s]);
    Table t;
    t.header = {"excitation", "converged"};
    for (std::string_view n : kParameterNames) t.header.emplace_back(n);
    t.header.emplace_back("worst RMSE");
    t.header.emplace_back("MC gain vs scaled");
    t.header.emplace_back("s / fit");
    for (std::size_t e = 0; e < ne; ++e) {
      const Cell& c = cells[e][s];
      std::vector<std::string> row{excitations[e].key, fmt::format("{}/{}", c.converged, c.trials)};
      for (int k = 0; k < 7; ++k) {
        row.push_back(fmt::format("{} ({})", Percent(c.relative_rmse[k]), FormatNumber(c.efficiency[k], 2)));
      }
      row.push_back(Percent(c.worst_relative_rmse));
      row.push_back(fmt::format("{:.2f}×", cells[scaled_index][s].worst_relative_rmse / c.worst_relative_rmse));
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
      kTargetRelativeStd, duration_s);
  Table length_md;
  length_md.header = {"excitation", "worst at T", "at 2T", "at 4T", "α (T→2T)", "α (2T→4T)"};
  for (double sigma : sigmas) {
    length_md.header.push_back(fmt::format("T_meas at σ = {:g} (s)", sigma));
    length_md.header.push_back(fmt::format("T_½ at σ = {:g} (s)", sigma));
  }
  for (std::size_t e = 0; e < ne; ++e) {
    std::vector<std::string> row{excitations[e].key, FormatNumber(lengths[e].worst[0]),
                                 FormatNumber(lengths[e].worst[1]), FormatNumber(lengths[e].worst[2]),
                                 FormatNumber(lengths[e].alpha_1_2), FormatNumber(lengths[e].alpha_2_4)};
    for (std::size_t s = 0; s < sigmas.size(); ++s) {
      row.push_back(FormatNumber(lengths[e].needed_s[s]));
      row.push_back(FormatNumber(lengths[e].needed_sqrt_s[s]));
    }
    length_md.rows.push_back(std::move(row));
  }
  md += length_md.ToMarkdown();

  md += fmt::format(
      "\n## Part 3: the paper's pipeline under these excitations\n\n"
      "Relative error |p̂ − p| / |p| of the paper's pipeline (Euler HOSM, Eq. 28, Eq. 31, Eq. 11) and "
      "of paper-taylor (its estimator on Taylor HOSM), equation-error window from {:g} s; σ = {:g} is the "
      "median over {} seeds.\n\n",
      kSkipSeconds, kPaperSigma, paper_seeds);
  Table paper_md;
  paper_md.header = {"excitation", "pipeline", "noise"};
  for (std::string_view n : kParameterNames) paper_md.header.emplace_back(n);
  {
    std::vector<std::string> t1{"paper, published", "Table 1", "0"}, t2{"paper, published", "Table 2", FormatNumber(kPaperSigma)};
    for (int k = 0; k < 7; ++k) {
      t1.push_back(Percent(PaperTable1RelativeErrors()[k]));
      t2.push_back(Percent(PaperTable2RelativeErrors()[k]));
    }
    paper_md.rows.push_back(std::move(t1));
    paper_md.rows.push_back(std::move(t2));
  }
  for (std::size_t e = 0; e < ne; ++e) {
    for (std::size_t p = 0; p < paper_pipelines.size(); ++p) {
      const PaperCell& c = paper_cells[e][p];
      std::vector<std::string> a{excitations[e].key, paper_pipelines[p].key, "0"};
      std::vector<std::string> b{excitations[e].key, paper_pipelines[p].key,
                                 fmt::format("{} ({}/{} usable)", FormatNumber(kPaperSigma), c.usable, c.trials)};
      for (int k = 0; k < 7; ++k) {
        a.push_back(Percent(c.noiseless[k]));
        b.push_back(Percent(c.noisy_median[k]));
      }
      paper_md.rows.push_back(std::move(a));
      paper_md.rows.push_back(std::move(b));
    }
  }
  md += paper_md.ToMarkdown();
  for (std::size_t e = 0; e < ne; ++e) {
    for (std::size_t p = 0; p < paper_pipelines.size(); ++p) {
      if (paper_cells[e][p].noiseless_status.empty()) continue;
      md += fmt::format("{}- {} / {}, noiseless: {}\n", md.ends_with("|\n") ? "\n" : "", excitations[e].key,
                        paper_pipelines[p].key, paper_cells[e][p].noiseless_status);
    }
  }
  md += "\n## Pass criterion\n\n" + verdict.ToMarkdown();
  WriteText(common.out / "excitation_design.md", md);

  // --- JSON ----------------------------------------------------------------------------
  nlohmann::json json;
  json["config"] = CommonConfigJson(common);
  json["config"]["duration_s"] = duration_s;
  json["config"]["rate_hz"] = rate_hz;
  json["config"]["sigmas_rad"] = sigmas;
  json["config"]["evaluations"] = evaluations;
  json["config"]["paper_seeds"] = paper_seeds;
  json["config"]["phase_seed"] = phase_seed;
  json["config"]["max_torque_nm"] = max_torque;
  json["config"]["max_angle_rad"] = max_angle;
  json["config"]["design"] = {{"max_frequency_hz", design_options.max_frequency_hz},
                              {"min_frequency_hz", design_options.min_frequency_hz},
                              {"design_rate_hz", design_options.design_rate_hz},
                              {"frequencies", design_options.frequencies},
                              {"fade_s", design_options.fade_s}};
  for (std::size_t d = 0; d < 2; ++d) {
    json["results"]["designs"][DesignCriterionName(criteria[d])] = {
        {"status", designs[d].message}, {"evaluations", designs[d].evaluations},
        {"seconds", designs[d].seconds}, {"angle_scale", designs[d].angle_scale},
        {"predicted_gain", predicted_gain[d]}, {"monte_carlo_gain", measured_gain[d]}};
  }
  for (std::size_t e = 0; e < ne; ++e) {
    nlohmann::json j{{"key", excitations[e].key}, {"label", excitations[e].label}};
    const Assessment& a = assessments[e];
    for (int k = 0; k < 7; ++k) {
      const std::string name(kParameterNames[k]);
      j["relative_crlb_per_rad"][name] = a.crlb[k];
      j["relative_crlb_per_rad_2T"][name] = a.crlb_twice[k];
      j["relative_crlb_per_rad_4T"][name] = a.crlb_four[k];
    }
    j["log_det_relative_covariance"] = a.log_det;
    j["peak_torque_nm"] = {a.peak_torque[0], a.peak_torque[1]};
    j["peak_angle_rad"] = {a.peak_angle[0], a.peak_angle[1]};
    j["alpha_T_2T"] = lengths[e].alpha_1_2;
    j["alpha_2T_4T"] = lengths[e].alpha_2_4;
    for (std::size_t s = 0; s < sigmas.size(); ++s) {
      const Cell& c = cells[e][s];
      nlohmann::json m{{"sigma_rad", sigmas[s]}, {"converged", c.converged}, {"usable", c.usable}, {"trials", c.trials},
                       {"worst_relative_rmse", c.worst_relative_rmse},
                       {"record_length_needed_s", lengths[e].needed_s[s]},
                       {"record_length_needed_sqrt_s", lengths[e].needed_sqrt_s[s]}};
      for (int k = 0; k < 7; ++k) {
        const std::string name(kParameterNames[k]);
        m["relative_rmse"][name] = c.relative_rmse[k];
        m["rmse_over_crlb"][name] = c.efficiency[k];
      }
      j["monte_carlo"].push_back(m);
    }
    for (std::size_t p = 0; p < paper_pipelines.size(); ++p) {
      nlohmann::json q{{"pipeline", paper_pipelines[p].key}};
      for (int k = 0; k < 7; ++k) {
        const std::string name(kParameterNames[k]);
        q["noiseless"][name] = paper_cells[e][p].noiseless[k];
        q["median_at_1e-6"][name] = paper_cells[e][p].noisy_median[k];
      }
      q["noiseless_status"] = paper_cells[e][p].noiseless_status;
      q["usable_at_1e-6"] = paper_cells[e][p].usable;
      j["paper_pipeline"].push_back(q);
    }
    json["results"]["excitations"].push_back(j);
  }
  return FinishExperiment(common, std::move(json), verdict, md);
}

}  // namespace
}  // namespace hosmid::experiments

int main(int argc, char** argv) {
  return hosmid::experiments::RunMain("exp_excitation_design",
                                      [&] { return hosmid::experiments::Run(argc, argv); });
}
