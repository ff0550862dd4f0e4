#ifndef HOSMID_EXPERIMENTS_SUPPORT_PLOTS_H_
#define HOSMID_EXPERIMENTS_SUPPORT_PLOTS_H_

// Plot helpers shared by the experiments: the log-scale clustered bar chart of relative
// errors per parameter (Tables 1–2), written as CSV + gnuplot script + PNG.

#include <filesystem>
#include <string>
#include <vector>

#include "core/parameters.h"

namespace hosmid::experiments {

struct BarSeries {
  std::string title;          // legend
  ParameterVector relative;   // relative errors [h, Jy, Jz, k1..k4] (fractions)
};

/// Writes dir/<stem>.csv (parameter, one column of percent per series; NaN as "nan") and
/// draws dir/<stem>.png: clustered bars on a log y axis (relative error, %), values below
/// `floor_percent` drawn at the floor (and noted in the title).
void WriteRelativeErrorBarChart(const std::filesystem::path& dir, const std::string& stem,
                                const std::string& title, const std::vector<BarSeries>& series,
                                double floor_percent = 1e-5);

/// Full-precision number for CSV cells ("nan" for NaN).
std::string CsvNumber(double value);

}  // namespace hosmid::experiments

#endif  // HOSMID_EXPERIMENTS_SUPPORT_PLOTS_H_
