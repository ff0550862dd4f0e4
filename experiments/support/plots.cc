#include "experiments/support/plots.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "experiments/support/experiment.h"

namespace hosmid::experiments {

std::string CsvNumber(double value) {
  if (std::isnan(value)) return "nan";
  return fmt::format("{:.10g}", value);
}

void WriteRelativeErrorBarChart(const std::filesystem::path& dir, const std::string& stem,
                                const std::string& title, const std::vector<BarSeries>& series,
                                double floor_percent) {
  Table csv;
  csv.header.push_back("parameter");
  for (const BarSeries& s : series) csv.header.push_back(s.title);
  for (int i = 0; i < 7; ++i) {
    std::vector<std::string> row{std::string(kParameterNames[i])};
    for (const BarSeries& s : series) row.push_back(CsvNumber(100.0 * s.relative[i]));
    csv.rows.push_back(std::move(row));
  }
  WriteText(dir / (stem + ".csv"), csv.ToCsv());

  // Gnuplot reads the CSV; values at or below the floor are drawn at the floor, which is
  // half a decade below the smallest positive value (never above floor_percent).
  for (const BarSeries& s : series) {
    for (int i = 0; i < 7; ++i) {
      const double v = 100.0 * s.relative[i];
      if (std::isfinite(v) && v > 0.0) floor_percent = std::min(floor_percent, v / 3.0);
    }
  }
  floor_percent = std::pow(10.0, std::floor(std::log10(floor_percent)));
  std::string script = GnuplotPreamble(stem, 1100, 620);
  script += fmt::format(
      "set title \"{}\" noenhanced\n"
      "set ylabel 'relative error (%), log scale'\n"
      "set xlabel 'parameter'\n"
      "set logscale y\n"
      "set format y '10^{{%L}}'\n"
      "set yrange [{}:*]\n"
      "set key autotitle columnhead\n"  // the CSV's header row is not data
      "set style data histograms\n"
      "set style histogram clustered gap 1\n"
      "set style fill solid 0.85 border rgb '#404040'\n"
      "set boxwidth 0.9\n"
      "set key outside right top vertical\n"
      "set grid ytics mytics\n"
      "floor = {}\n"
      "clip(v) = (v != v) ? 1/0 : (v < floor ? floor : v)\n"
      "set linetype 1 lc rgb '#b2182b'\nset linetype 2 lc rgb '#ef8a62'\n"
      "set linetype 3 lc rgb '#fddbc7'\nset linetype 4 lc rgb '#92c5de'\n"
      "set linetype 5 lc rgb '#4393c3'\nset linetype 6 lc rgb '#2166ac'\n"
      "set linetype 7 lc rgb '#053061'\n",
      title, floor_percent, floor_percent);
  // A series without a single finite value (a pipeline that failed) would make gnuplot
  // abort ("no valid points"): it is left out of the chart (its column stays in the CSV).
  script += "plot ";
  bool first = true;
  for (std::size_t s = 0; s < series.size(); ++s) {
    if (!series[s].relative.array().isFinite().any()) continue;
    // Titles from here, not columnhead(): a title with a comma would be split by the
    // CSV separator.
    script += fmt::format("{}'{}.csv' using (clip(${})):xtic(1) title \"{}\" noenhanced lt {}",
                          first ? "" : ", ", stem, s + 2, series[s].title, s + 1);
    first = false;
  }
  script += "\n";
  RunGnuplot(dir, stem, script);
}

}  // namespace hosmid::experiments
