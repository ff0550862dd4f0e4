#ifndef HOSMID_EXPERIMENTS_EXP_EXCITATION_DESIGN_SUPPORT_H_
#define HOSMID_EXPERIMENTS_EXP_EXCITATION_DESIGN_SUPPORT_H_

// exp_excitation_design's excitations, trial results and report (exp_excitation_design.cc
// has the study: what it studies, the trials, the rows and the criteria; its header
// comment has the maths and the pass criterion).

#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/excitation.h"
#include "core/parameters.h"
#include "experiments/support/experiment.h"
#include "experiments/support/pipelines.h"
#include "solvers/excitation_design.h"
#include "experiments/support/study.h"
#include "solvers/excitation_design.h"
#include "solvers/simulator.h"

namespace hosmid::experiments::excitation_design {

// Fade-in and fade-out of the multisine variants, s (the default multisine's).
inline constexpr double kFadeS = 0.5;
// The target of the record-length column: worst-parameter relative std.
inline constexpr double kTargetRelativeStd = 1e-3;
// The noise level of the CRLB bar chart and part 3's noisy table, rad.
inline constexpr double kPaperSigma = 1e-6;

struct Spec {
  double duration_s = 10.0;                // record length, s
  double rate_hz = 3000.0;                 // sample rate, Hz
  std::vector<double> sigmas{1e-6, 1e-5};  // noise levels 1σ of the Monte Carlo fits, rad
  int evaluations = ExcitationDesignOptions{}.max_evaluations;  // design budget per design (the command's default)
  int paper_seeds = 10;                    // noise seeds of part 3 at σ = 1e-6 (median)
  std::uint64_t phase_seed = 7;            // seed of the random-phase multisine's phases
  double plot_seconds = 3.0;               // length of the time-series plots, s
  void AddOptions(CLI::App* app);
  void Quick(CommonOptions* common);
  void Validate() const;
};

// --- the excitations -------------------------------------------------------------------

struct Excitation {
  std::string key;
  std::string label;
  TorqueProfile u;
};

/// The multisine with phases uniform in [0, 2π) from `seed`, faded in over kFadeS.
TorqueProfile RandomPhaseMultisine(const std::vector<double>& t, std::uint64_t seed);
/// One channel at a time: τ1's default multisine on [0, T/2], τ2's on [T/2, T], each
/// faded in and out over kFadeS (the default multisine's phases).
TorqueProfile OneChannelAtATime(const std::vector<double>& t);
double PeakTorque(const TorqueProfile& u);
double PeakAngle(const SimulationResult& sim);
/// Scaled to the limits as ScaledDefaultMultisine scales the default multisine: the larger
/// channel peak to max_torque, then down until the CVODE peak angle is within max_angle.
TorqueProfile ScaleToLimits(const Parameters& p, TorqueProfile u, double max_torque, double max_angle);
/// The record played `copies` times back to back: copies·T on the same grid step, each
/// copy starting where the previous one ended (for the T^(−α) fit of the bound).
TorqueProfile PlayedRepeatedly(const TorqueProfile& u, int copies, double duration_s, double rate_hz);
/// The record length at which the worst relative std c(T) reaches `target`, from c at
/// T, 2T, 4T: log-log interpolation between them, extrapolation with the slope of the
/// nearest pair outside (c ∝ T^(−α)).
double NeededLength(double duration_s, const std::array<double, 3>& worst, double target);

// --- trial results ---------------------------------------------------------------------

struct DesignOutcome {
  std::vector<double> tau1, tau2;
  int status = 0;
  std::string message;
  int evaluations = 0;
  double seconds = 0.0;  // wall time of the design: differs from run to run
  double angle_scale = 1.0;
};
nlohmann::json DesignToJson(const DesignOutcome& d);
DesignOutcome DesignFromJson(const nlohmann::json& j);

struct Assessment {  // AssessExcitation at T, 2T and 4T
  ParameterVector crlb = ParameterVector::Constant(std::nan(""));
  ParameterVector crlb_twice = ParameterVector::Constant(std::nan(""));  // 2T
  ParameterVector crlb_four = ParameterVector::Constant(std::nan(""));   // 4T
  double log_det = std::nan("");
  double peak_torque[2] = {0.0, 0.0};
  double peak_angle[2] = {0.0, 0.0};
  bool regular = false;
};
nlohmann::json AssessmentToJson(const Assessment& a);
Assessment AssessmentFromJson(const nlohmann::json& j);

struct Fit {  // one output-error fit
  ParameterVector estimate = ParameterVector::Constant(std::nan(""));
  bool usable = false;     // Summary::IsUsable (kSuccess or kNotConverged)
  bool converged = false;  // kSuccess: the fit reached the noise level (the RMSE's fits)
  std::string status;
  std::string message;   // the Summary's message (why a fit did not converge)
  double seconds = 0.0;  // wall time: differs from run to run
};
nlohmann::json FitToJson(const Fit& f);
Fit FitFromJson(const nlohmann::json& j);

// --- rows ------------------------------------------------------------------------------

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

// Record length for kTargetRelativeStd of the worst parameter.
struct Length {
  std::array<double, 3> worst{};  // worst relative CRLB per rad at T, 2T, 4T
  double alpha_1_2 = std::nan(""), alpha_2_4 = std::nan("");  // c ∝ T^(−α)
  std::vector<double> needed_s, needed_sqrt_s;  // per σ
};

// Part 3: noiseless error, median over the seeds at 1e-6.
struct PaperCell {
  ParameterVector noiseless = ParameterVector::Constant(std::nan(""));
  ParameterVector noisy_median = ParameterVector::Constant(std::nan(""));
  std::string noiseless_status;  // "" when usable, else status: message
  int usable = 0, trials = 0;
};

// Everything the report is made of.
struct Results {
  double max_torque = 0.0, max_angle = 0.0;  // the limits, N·m and rad
  ExcitationDesignOptions design_options;
  std::vector<DesignCriterion> criteria;  // of the designs
  std::vector<DesignOutcome> designs;
  std::vector<Excitation> excitations;
  std::size_t scaled_index = 1, minimax_index = 4, doptimal_index = 5;
  std::vector<SimulationResult> clean;  // per excitation
  std::vector<Assessment> assessments;  // per excitation
  StudyResults<Fit> fits;               // excitation × σ × seed
  std::vector<Pipeline> paper_pipelines;
  std::vector<std::vector<Cell>> cells;            // [excitation][σ]
  std::vector<Length> lengths;                     // per excitation
  std::vector<std::vector<PaperCell>> paper_cells;  // [excitation][pipeline]
  // Per design (minimax, D-optimal) and σ: the predicted and the Monte Carlo gain of the
  // worst relative figure over the scaled default multisine.
  std::vector<std::vector<double>> predicted_gain, measured_gain;
};

/// Writes summary.csv, trials.csv, record_length.csv, paper_pipeline.csv, series.csv and
/// the plots.
void WriteFiles(const CommonOptions& common, const Spec& spec, const Results& r);
/// The report (written to excitation_design.md) and results.json.
std::string WriteMarkdown(const CommonOptions& common, const Spec& spec, const Results& r,
                          const Verdict& verdict);
nlohmann::json Json(const CommonOptions& common, const Spec& spec, const Results& r);

}  // namespace hosmid::experiments::excitation_design

#endif  // HOSMID_EXPERIMENTS_EXP_EXCITATION_DESIGN_SUPPORT_H_
