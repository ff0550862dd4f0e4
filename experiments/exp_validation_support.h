#ifndef HOSMID_EXPERIMENTS_EXP_VALIDATION_SUPPORT_H_
#define HOSMID_EXPERIMENTS_EXP_VALIDATION_SUPPORT_H_

// exp_validation's types and its report (exp_validation.cc has the study: what it
// studies, the trial, the rows and the criteria; the header comment there has the maths
// and the pass criterion).

#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "core/parameters.h"
#include "experiments/support/experiment.h"
#include "experiments/support/pipelines.h"
#include "experiments/support/study.h"

namespace hosmid::experiments::validation {

// Fraction of the fitting record the last-30% variant identifies on.
inline constexpr double kFitFraction = 0.7;
inline constexpr const char* kVariants[2] = {"independent", "last-30%"};

struct Spec {
  double duration_s = 10.0;                // fitting record length, s
  double held_out_s = 5.0;                 // independent held-out record length, s
  double rate_hz = 3000.0;                 // sample rate, Hz
  std::vector<double> sigmas{1e-6, 1e-5};  // noise levels 1σ, rad
  void AddOptions(CLI::App* app);
  void Quick(CommonOptions* common);
  void Validate() const;
};

// One model validated on one held-out record.
struct Outcome {
  bool validated = false;  // a usable estimate with valid parameters, simulated
  std::string status;      // the estimator's status, or why not validated
  double fit_theta = std::nan(""), fit_psi = std::nan("");
  double rms_to_noise = std::nan("");  // max over channels of residual RMS / σ̂
  bool white = false, uncorrelated = false, consistent = false;
  ParameterVector relative_error = ParameterVector::Constant(std::nan(""));
  ParameterVector error = ParameterVector::Constant(std::nan(""));  // p̂ − p
  double misfit() const { return 100.0 - 0.5 * (fit_theta + fit_psi); }
  double worst_relative_error() const {
    return relative_error.allFinite() ? relative_error.maxCoeff() : std::numeric_limits<double>::infinity();
  }
};

// A seed's outcomes, [variant][model]: model 0 … P−1 the pipelines, P the truth.
using SeedOutcomes = std::array<std::vector<Outcome>, 2>;
nlohmann::json SeedOutcomesToJson(const SeedOutcomes& s);
SeedOutcomes SeedOutcomesFromJson(const nlohmann::json& j);

// One (σ, variant, model) over the seeds.
struct Cell {
  int trials = 0, validated = 0;
  double fit_theta = std::nan(""), fit_psi = std::nan(""), rms_to_noise = std::nan("");
  double white = std::nan(""), uncorrelated = std::nan(""), consistent = std::nan("");
  double misfit = std::nan("");
  ParameterVector relative_rmse = ParameterVector::Constant(std::nan(""));
  ParameterVector efficiency = ParameterVector::Constant(std::nan(""));  // RMSE / CRLB
  double worst_relative_rmse() const {
    return relative_rmse.allFinite() ? relative_rmse.maxCoeff() : std::numeric_limits<double>::infinity();
  }
};

// One (σ, variant): every model's cell and the ranking.
struct Row {
  std::size_t sigma_index = 0;
  double sigma = 0.0;
  int variant = 0;
  std::vector<Cell> cells;  // per model
  double rho = std::nan(""), concordance = std::nan("");
  // The misfit the ranking uses: a model not validated in every seed ranks last.
  double RankedMisfit(std::size_t m) const {
    const Cell& c = cells[m];
    return std::isfinite(c.misfit) && c.validated == c.trials ? c.misfit
                                                              : std::numeric_limits<double>::infinity();
  }
};

// The fixed data of the study.
struct Context {
  Parameters truth;
  SimulationResult clean;           // the fitting record, noiseless
  std::size_t split = 0;            // the last-30% variant's first held-out sample
  std::vector<Pipeline> pipelines;  // output-error last
  std::vector<std::string> keys;    // the pipelines', then "truth"
  std::vector<double> sigmas;
  ParameterVector crlb_unit[2];     // per variant, at σ = 1 rad
};

std::string Fraction(double f);  // "93 %"
std::string Fit(double f);       // "99.1234"

nlohmann::json Json(const CommonOptions& common, const Spec& spec, const Context& context,
                    const std::vector<Row>& rows);
/// Writes summary.csv, trials.csv, ranking.{csv,gp,png}, validation.md; returns the Markdown.
std::string WriteReport(const CommonOptions& common, const Spec& spec, const Context& context,
                        const StudyResults<SeedOutcomes>& results, const std::vector<Row>& rows,
                        const Verdict& verdict);

}  // namespace hosmid::experiments::validation

#endif  // HOSMID_EXPERIMENTS_EXP_VALIDATION_SUPPORT_H_
