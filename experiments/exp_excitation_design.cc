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
//
// The study (spec, trials, rows, criteria) is here; the excitation signals, the trial
// results and the report in exp_excitation_design_support.{h,cc}.

// CLI11's header-only string splitting, inlined into this file's integer options, trips
// GCC 12's -Wnull-dereference (a false positive inside std::string's move): included
// first, before the headers that include it too.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <CLI/CLI.hpp>
#pragma GCC diagnostic pop

#include "experiments/exp_excitation_design_support.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "core/dynamics.h"
#include "estimators/identify.h"
#include "estimators/output_error.h"

namespace hosmid::experiments::excitation_design {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// --- the excitations -------------------------------------------------------------------

// The designs with the command's defaults, at the limits.
ExcitationDesignOptions DesignOptions(const Spec& spec, const Parameters& truth, double max_torque,
                                      double max_angle) {
  ExcitationDesignOptions o;
  o.duration_s = spec.duration_s;
  o.rate_hz = spec.rate_hz;
  o.max_torque_nm = max_torque;
  o.max_angle_rad = max_angle;
  o.max_frequency_hz = 1.5 * NutationFrequency(truth) / kTwoPi;
  o.min_frequency_hz = std::min(0.5 * NutationFrequency(truth) / kTwoPi, 0.5 * o.max_frequency_hz);
  o.design_rate_hz = std::min(spec.rate_hz, std::max(1000.0, 4.0 * o.max_frequency_hz));
  o.max_evaluations = spec.evaluations;
  return o;
}

// One design per criterion (trials: a design is the costliest part of the set-up).
std::vector<DesignOutcome> RunDesigns(const CommonOptions& common, const Parameters& truth,
                                      const ExcitationDesignOptions& options,
                                      const std::vector<DesignCriterion>& criteria) {
  Grid grid;
  grid.inner = {{"criterion", criteria.size()}};
  return RunStudy<DesignOutcome>(
             common, {"designs", "designs", grid,
                      [&](const GridPoint& p) {
                        ExcitationDesignOptions o = options;
                        o.criterion = criteria[p.inner[0]];
                        const ExcitationDesignResult r = DesignExcitation(truth, o);
                        if (r.status.code == StatusCode::kFailure) {
                          throw std::runtime_error(fmt::format("{} design failed: {}",
                                                               DesignCriterionName(o.criterion),
                                                               r.status.message));
                        }
                        return DesignOutcome{r.torques.tau1, r.torques.tau2,
                                             static_cast<int>(r.status.code), r.status.message,
                                             r.evaluations, r.seconds, r.angle_scale};
                      },
                      DesignToJson, DesignFromJson})
      .results;
}

// The six excitations at the limits (default, scaled, random-phase, one-channel, designs).
std::vector<Excitation> Excitations(const Spec& spec, const Results& r, const Parameters& truth,
                                    const std::vector<double>& grid) {
  std::vector<Excitation> excitations;
  excitations.push_back({"default", "default multisine", MultisineExcitation(grid)});
  excitations.push_back({"scaled", "default multisine scaled to the limits",
                         ScaledDefaultMultisine(truth, grid, r.max_torque, r.max_angle)});
  excitations.push_back({"random-phase", "random-phase multisine",
                         ScaleToLimits(truth, RandomPhaseMultisine(grid, spec.phase_seed), r.max_torque,
                                       r.max_angle)});
  excitations.push_back({"one-channel", "one channel at a time (paper-like)",
                         ScaleToLimits(truth, OneChannelAtATime(grid), r.max_torque, r.max_angle)});
  for (std::size_t i = 0; i < r.criteria.size(); ++i) {
    const DesignOutcome& d = r.designs[i];
    if (d.tau1.size() != grid.size() || d.tau2.size() != grid.size()) {
      throw std::runtime_error("a design's torques do not match the record's grid");
    }
    excitations.push_back({DesignCriterionName(r.criteria[i]), DesignCriterionName(r.criteria[i]) + " design",
                           TorqueProfile{grid, d.tau1, d.tau2}});
  }
  return excitations;
}

// --- the studies -----------------------------------------------------------------------

// Per excitation: the bound at T, 2T and 4T, and the peaks.
std::vector<Assessment> Assess(const CommonOptions& common, const Spec& spec, const Parameters& truth,
                               const std::vector<Excitation>& excitations) {
  Grid grid;
  grid.outer = {{"excitation", excitations.size()}};
  return RunStudy<Assessment>(
             common, {"assessments", "bounds", grid,
                      [&](const GridPoint& p) {
                        const TorqueProfile& u = excitations[p.outer[0]].u;
                        const ExcitationAssessment a = AssessExcitation(truth, u);
                        const ExcitationAssessment twice =
                            AssessExcitation(truth, PlayedRepeatedly(u, 2, spec.duration_s, spec.rate_hz));
                        const ExcitationAssessment four =
                            AssessExcitation(truth, PlayedRepeatedly(u, 4, spec.duration_s, spec.rate_hz));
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
                      AssessmentToJson, AssessmentFromJson})
      .results;
}

// Part 2: excitation × σ × --seeds output-error fits (Identify).
StudyResults<Fit> RunFits(const CommonOptions& common, const Spec& spec, const Results& r) {
  Grid grid;
  grid.outer = {{"excitation", r.excitations.size()}};
  grid.noise = {spec.sigmas, common.seeds, true};
  return RunStudy<Fit>(
      common, {"fits", "output-error fits", grid,
               [&](const GridPoint& p) {
                 const Recording record = AddNoise(r.clean[p.outer[0]].recording, p.sigma_rad, p.seed);
                 IdentifyRequest options;
                 options.estimator = std::string(OutputErrorEstimator::kName);
                 options.estimator_options.output_error = ExperimentOutputErrorOptions(false);
                 const auto begin = std::chrono::steady_clock::now();
                 const Identification id = Identify(std::span<const Recording>(&record, 1), {}, options);
                 Fit f;
                 f.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
                 f.usable = id.usable();
                 f.converged = f.usable && id.summary.status == StatusCode::kSuccess;
                 f.status = std::string(ToString(id.summary.status));
                 f.message = id.summary.message;
                 if (f.usable) f.estimate = ToVector(id.summary.estimate.parameters);
                 return f;
               },
               FitToJson, FitFromJson});
}

// Part 3: the paper's pipeline and paper-taylor × excitation × {0, 1e-6} × --paper-seeds.
PipelineResults RunPaperPipelines(const CommonOptions& common, const Spec& spec, const Results& r,
                                  const Parameters& truth) {
  PipelineStudy study;
  study.stage = "paper";
  study.label = "paper pipelines";
  study.pipelines = r.paper_pipelines;
  study.grid.outer = {{"excitation", r.excitations.size()}};
  study.grid.noise = {{0.0, kPaperSigma}, spec.paper_seeds, true};
  std::vector<Recording> records;
  for (const SimulationResult& c : r.clean) records.push_back(c.recording);
  return RunPipelineStudy(common, study, records, truth);
}

// --- rows ------------------------------------------------------------------------------

void MakeCells(const Spec& spec, Results* r) {
  const ParameterVector truth = ToVector(Parameters::Paper());
  r->cells.assign(r->excitations.size(), std::vector<Cell>(spec.sigmas.size()));
  for (std::size_t e = 0; e < r->excitations.size(); ++e) {
    for (std::size_t s = 0; s < spec.sigmas.size(); ++s) {
      Cell& c = r->cells[e][s];
      c.relative_crlb = spec.sigmas[s] * r->assessments[e].crlb;
      ErrorMoments moments;
      double seconds = 0.0;
      for (std::size_t i : r->fits.Cell({e}, s)) {
        const Fit& fit = r->fits.results[i];
        ++c.trials;
        seconds += fit.seconds;
        if (fit.usable) ++c.usable;
        if (fit.converged) moments.Add(fit.estimate - truth);
      }
      c.converged = moments.count;
      if (c.trials > 0) c.mean_seconds = seconds / c.trials;
      if (c.converged == 0) continue;
      c.rmse = moments.Rms();
      c.relative_rmse = c.rmse.cwiseQuotient(truth.cwiseAbs());
      c.efficiency = c.relative_rmse.cwiseQuotient(c.relative_crlb);
      c.worst_relative_rmse = c.relative_rmse.maxCoeff();
    }
  }
}

void MakeLengths(const Spec& spec, Results* r) {
  for (const Assessment& a : r->assessments) {
    Length l;
    l.worst = {a.crlb.maxCoeff(), a.crlb_twice.maxCoeff(), a.crlb_four.maxCoeff()};
    l.alpha_1_2 = std::log(l.worst[0] / l.worst[1]) / std::log(2.0);
    l.alpha_2_4 = std::log(l.worst[1] / l.worst[2]) / std::log(2.0);
    for (double sigma : spec.sigmas) {
      const double ratio = sigma * l.worst[0] / kTargetRelativeStd;
      l.needed_s.push_back(NeededLength(spec.duration_s, l.worst, kTargetRelativeStd / sigma));
      l.needed_sqrt_s.push_back(spec.duration_s * ratio * ratio);
    }
    r->lengths.push_back(std::move(l));
  }
}

void MakePaperCells(const PipelineResults& runs, Results* r) {
  r->paper_cells.assign(r->excitations.size(), std::vector<PaperCell>(r->paper_pipelines.size()));
  for (std::size_t e = 0; e < r->excitations.size(); ++e) {
    for (std::size_t p = 0; p < r->paper_pipelines.size(); ++p) {
      PaperCell& c = r->paper_cells[e][p];
      const PipelineRun& noiseless = runs.results[runs.Cell({e}, 0).front()][p];
      c.noiseless = noiseless.relative_error;
      if (!noiseless.usable) {
        c.noiseless_status = fmt::format("{}: {}", ToString(noiseless.summary.status), noiseless.summary.message);
      }
      std::vector<ParameterVector> noisy;
      for (std::size_t i : runs.Cell({e}, 1)) {
        ++c.trials;
        if (runs.results[i][p].usable) ++c.usable;
        noisy.push_back(runs.results[i][p].relative_error);
      }
      c.noisy_median = ParameterMedian(noisy);
    }
  }
}

// The gains of the designs over the scaled default multisine, per σ.
void MakeGains(const Spec& spec, Results* r) {
  const double reference_worst = r->assessments[r->scaled_index].crlb.maxCoeff();
  r->predicted_gain.assign(2, {});
  r->measured_gain.assign(2, {});
  for (std::size_t d = 0; d < 2; ++d) {
    const std::size_t e = d == 0 ? r->minimax_index : r->doptimal_index;
    for (std::size_t s = 0; s < spec.sigmas.size(); ++s) {
      r->predicted_gain[d].push_back(reference_worst / r->assessments[e].crlb.maxCoeff());
      r->measured_gain[d].push_back(r->cells[r->scaled_index][s].worst_relative_rmse /
                                    r->cells[e][s].worst_relative_rmse);
    }
  }
}

// --- criteria --------------------------------------------------------------------------

std::vector<Criterion<Results>> Criteria(const Spec& spec, const Results& r) {
  std::vector<Criterion<Results>> criteria;
  for (std::size_t d = 0; d < 2; ++d) {
    const std::size_t e = d == 0 ? r.minimax_index : r.doptimal_index;
    for (std::size_t s = 0; s < spec.sigmas.size(); ++s) {
      criteria.push_back(
          {fmt::format("{} at σ = {:g}: Monte Carlo gain of the worst relative RMSE within 30 % of the "
                       "predicted gain of the worst relative CRLB",
                       r.excitations[e].key, spec.sigmas[s]),
           [d, s](const Results& x) {
             const double predicted = x.predicted_gain[d][s], measured = x.measured_gain[d][s];
             const double ratio = measured / predicted;
             return Measured{ratio >= 0.7 && ratio <= 1.3,
                             fmt::format("predicted {:.3g}×, Monte Carlo {:.3g}× (ratio {:.3g})", predicted,
                                         measured, ratio)};
           }});
    }
  }
  criteria.push_back(
      {"every excitation within the limits on the CVODE response (torque ≤ limit, angle ≤ 1.001 × limit)",
       [](const Results& x) {
         double worst_torque = 0.0, worst_angle = 0.0;
         for (const Assessment& a : x.assessments) {
           worst_torque = std::max({worst_torque, a.peak_torque[0] / x.max_torque, a.peak_torque[1] / x.max_torque});
           worst_angle = std::max({worst_angle, a.peak_angle[0] / x.max_angle, a.peak_angle[1] / x.max_angle});
         }
         return Measured{worst_torque <= 1.0 + 1e-12 && worst_angle <= 1.001,
                         fmt::format("largest peak torque {:.4g} × limit, peak angle {:.4g} × limit",
                                     worst_torque, worst_angle)};
       }});
  criteria.push_back({"minimax design's worst relative CRLB below the scaled default multisine's",
                      [](const Results& x) {
                        const double minimax = x.assessments[x.minimax_index].crlb.maxCoeff();
                        const double reference = x.assessments[x.scaled_index].crlb.maxCoeff();
                        return Measured{minimax < reference,
                                        fmt::format("{:.4g} vs {:.4g} per rad", minimax, reference)};
                      }});
  criteria.push_back({"≥ 90 % of the output-error fits of every excitation converged",
                      [&spec](const Results& x) {
                        double worst_fraction = 1.0;
                        std::string where = "-";
                        for (std::size_t e = 0; e < x.excitations.size(); ++e) {
                          for (std::size_t s = 0; s < spec.sigmas.size(); ++s) {
                            const Cell& c = x.cells[e][s];
                            const double f = static_cast<double>(c.converged) / std::max(1, c.trials);
                            if (f < worst_fraction) {
                              worst_fraction = f;
                              where = fmt::format("{} at σ = {:g}", x.excitations[e].key, spec.sigmas[s]);
                            }
                          }
                        }
                        return Measured{worst_fraction >= 0.9,
                                        fmt::format("lowest {:.3g} ({})", worst_fraction, where)};
                      }});
  return criteria;
}

Report Run(const CommonOptions& common, const Spec& spec) {
  const Parameters truth = Parameters::Paper();
  const std::vector<double> grid = UniformTimeGrid(spec.duration_s, spec.rate_hz);
  Results r;
  // The limits: the default multisine's own peak torque and CVODE peak angle (as
  // design_excitation_command.cc takes them when --max-torque / --max-angle-deg are not given).
  const TorqueProfile default_multisine = MultisineExcitation(grid);
  r.max_torque = PeakTorque(default_multisine);
  r.max_angle = PeakAngle(SimulateTruth(truth, default_multisine));
  r.design_options = DesignOptions(spec, truth, r.max_torque, r.max_angle);
  r.criteria = {DesignCriterion::kMinimax, DesignCriterion::kDOptimal};
  r.designs = RunDesigns(common, truth, r.design_options, r.criteria);
  r.excitations = Excitations(spec, r, truth, grid);
  r.assessments = Assess(common, spec, truth, r.excitations);
  // The clean records (CVODE), once per excitation on every rank.
  r.clean.resize(r.excitations.size());
  ParallelFor(r.excitations.size(), common.threads,
              [&](std::size_t e) { r.clean[e] = SimulateTruth(truth, r.excitations[e].u); });
  r.fits = RunFits(common, spec, r);
  r.paper_pipelines = {PaperPipeline(), PaperTaylorPipeline()};
  const PipelineResults paper_runs = RunPaperPipelines(common, spec, r, truth);

  MakeCells(spec, &r);
  MakeLengths(spec, &r);
  MakePaperCells(paper_runs, &r);
  MakeGains(spec, &r);
  Report report;
  report.verdict = Evaluate(Criteria(spec, r), r);
  WriteFiles(common, spec, r);
  report.markdown = WriteMarkdown(common, spec, r, report.verdict);
  report.json = Json(common, spec, r);
  return report;
}

}  // namespace

void Spec::AddOptions(CLI::App* app) {
  app->add_option("--duration", duration_s, "record length, s")->capture_default_str();
  app->add_option("--rate", rate_hz, "sample rate, Hz")->capture_default_str();
  app->add_option("--sigmas", sigmas, "noise levels 1σ of the Monte Carlo fits, rad")->capture_default_str();
  app->add_option("--evaluations", evaluations, "design budget (criterion evaluations) per design")
      ->capture_default_str();
  app->add_option("--paper-seeds", paper_seeds, "noise seeds of part 3 at σ = 1e-6 (median)")
      ->capture_default_str();
  app->add_option("--phase-seed", phase_seed, "seed of the random-phase multisine's phases")
      ->capture_default_str();
  app->add_option("--plot-seconds", plot_seconds, "length of the time-series plots, s")->capture_default_str();
}

void Spec::Quick(CommonOptions* common) {
  duration_s = 3.0;
  common->seeds = 2;
  evaluations = 60;
  paper_seeds = 1;
  plot_seconds = 2.0;
}

void Spec::Validate() const {
  if (!(duration_s > 2.0 * kFadeS) || !std::isfinite(duration_s)) {
    throw std::invalid_argument(
        fmt::format("--duration must exceed {} s (the fades), got {}", 2.0 * kFadeS, duration_s));
  }
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz)) {
    throw std::invalid_argument(fmt::format("--rate must be positive, got {}", rate_hz));
  }
  if (sigmas.empty()) throw std::invalid_argument("--sigmas needs at least one noise level");
  ValidateSigmas("--sigmas", sigmas, true);
  if (evaluations < 1) throw std::invalid_argument("--evaluations must be ≥ 1");
  if (paper_seeds < 1) throw std::invalid_argument("--paper-seeds must be ≥ 1");
}

}  // namespace hosmid::experiments::excitation_design

int main(int argc, char** argv) {
  using namespace hosmid::experiments;
  return RunExperiment<excitation_design::Spec>(
      argc, argv,
      {"exp_excitation_design",
       "Excitations at equal limits: predicted CRLB, Monte Carlo output-error RMSE, and the paper's "
       "pipeline under them",
       20},
      excitation_design::Run);
}
