#ifndef HOSMID_EXPERIMENTS_EXP_DIFFERENTIATOR_SUPPORT_H_
#define HOSMID_EXPERIMENTS_EXP_DIFFERENTIATOR_SUPPORT_H_

// exp_differentiator's second study, the noise sweep (docs/differentiators.md, "Automatic
// order"; the header comment of exp_differentiator.cc has its criteria): per σ ∈ {0, 1e-7,
// 1e-6, 1e-5, 1e-4} rad, the default of `hosmid differentiate` (differentiator auto),
// `--order auto` and `--order best` beside every fixed causal setting, both channels,
// scored with the truth; and the predictions of ChooseHosmOrder per order, from which its
// μ_i(n) were measured.

#include <string>

#include <nlohmann/json.hpp>

#include "core/parameters.h"
#include "experiments/support/experiment.h"
#include "solvers/simulator.h"

namespace hosmid::experiments::differentiator {

/// Runs the sweep on `clean` (noise from --seed), writes noise_sweep.csv and
/// noise_sweep_predictions.csv, adds its three checks per σ to `verdict`, sets `results`
/// (one entry per (σ, setting)) and returns the Markdown table.
std::string RunNoiseSweep(const CommonOptions& common, const SimulationResult& clean,
                          const Parameters& truth, Verdict* verdict, nlohmann::json* results);

}  // namespace hosmid::experiments::differentiator

#endif  // HOSMID_EXPERIMENTS_EXP_DIFFERENTIATOR_SUPPORT_H_
