#ifndef HOSMID_EXPERIMENTS_HOSMID_VALIDATION_PLOT_H_
#define HOSMID_EXPERIMENTS_HOSMID_VALIDATION_PLOT_H_

// The validation figure of `hosmid validate --plot` and `hosmid identify --plot`
// (docs/validation.md): measured and simulated angles, the residuals with ±3σ̂ of the
// record's noise, the residual autocorrelation and the cross-correlation with the
// torques with their test bands. gnuplot (pngcairo); its data and script are kept beside
// the PNG (<stem>_traces.csv, <stem>_correlation.csv, <stem>.gp).

#include <filesystem>
#include <string>
#include <vector>

#include "estimators/validation.h"

namespace hosmid::cli {

/// The files PlotValidation(…, png) writes: the PNG, <stem>_traces.csv,
/// <stem>_correlation.csv and <stem>.gp in the PNG's folder.
std::vector<std::filesystem::path> ValidationPlotFiles(const std::filesystem::path& png);

/// Throws std::invalid_argument when the folder of `png` does not exist or one of the
/// figure's files would overwrite one of `keep` (the record read, the result written).
void CheckValidationPlotPath(const std::filesystem::path& png, const std::vector<std::filesystem::path>& keep);

/// Draws `png`; false (with a warning on stderr) when gnuplot is missing or fails.
/// Throws std::invalid_argument when the folder of `png` does not exist.
bool PlotValidation(const Validation& v, const std::string& title, const std::filesystem::path& png);

}  // namespace hosmid::cli

#endif  // HOSMID_EXPERIMENTS_HOSMID_VALIDATION_PLOT_H_
