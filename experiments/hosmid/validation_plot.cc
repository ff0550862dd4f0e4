#include "experiments/hosmid/validation_plot.h"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <cmath>
#include <iostream>
#include <stdexcept>
#include <vector>

#include <fmt/format.h>

#include "core/recording.h"

namespace hosmid::cli {
namespace {

// Most points of a trace drawn (longer records are drawn every k-th sample; the tests
// use every sample).
constexpr std::size_t kMaxPlottedSamples = 20000;

// Text for a double-quoted gnuplot string under enhanced text mode (pngcairo's default):
// `_`, `^`, `{`, `}`, `@`, `&`, `~` would format the text (a file name's `_` as a
// subscript), `"` and `\` would end or escape the string.
std::string GnuplotLiteral(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '"' || c == '\\') {
      out += '\\';
    } else if (c == '_' || c == '^' || c == '{' || c == '}' || c == '@' || c == '&' || c == '~') {
      out += "\\\\";
    }
    out += c;
  }
  return out;
}

// The figure's title: "<title> — <verdict>: <message>", the message broken at "; " into
// lines of at most kTitleLineCharacters (a mismatch names up to six failed tests).
constexpr std::size_t kTitleLineCharacters = 120;
std::string FigureTitle(const std::string& title, const Validation& v) {
  std::vector<std::string> lines{fmt::format("{} — {}: ", title, v.verdict())};
  std::size_t begin = 0;
  while (begin < v.message.size()) {
    std::size_t end = v.message.find("; ", begin);
    end = end == std::string::npos ? v.message.size() : end + 2;
    const std::string piece = v.message.substr(begin, end - begin);
    if (lines.back().size() + piece.size() > kTitleLineCharacters && !lines.back().empty()) lines.emplace_back();
    lines.back() += piece;
    begin = end;
  }
  std::string joined;
  for (std::size_t i = 0; i < lines.size(); ++i) joined += (i ? "\\n" : "") + GnuplotLiteral(lines[i]);
  return joined;
}

// sqrt of the samples the tests counted (the band of one lag is z/√N).
double SqrtIncluded(const Validation& v) {
  std::size_t n = 0;
  for (unsigned char e : v.excluded) n += e == 0 ? 1 : 0;
  return std::sqrt(static_cast<double>(std::max<std::size_t>(n, 1)));
}

// gnuplot on `script` in `dir` (<stem>.gp kept beside the PNG); false with a warning when
// gnuplot is missing or fails. The CLI's own copy of the experiments' runner
// (experiments/support/experiment.h RunGnuplot): the CLI does not link the experiments'
// support (MPI, trials), nor does the CLI fuzzer.
bool RunGnuplotScript(const std::filesystem::path& dir, const std::string& stem, const std::string& script) {
  WriteFileAtomically(dir / (stem + ".gp"), script);
  if (std::system("command -v gnuplot > /dev/null 2>&1") != 0) {
    std::cerr << fmt::format("warning: gnuplot not found, {}.png not drawn\n", stem);
    return false;
  }
  const std::string command = fmt::format("cd '{}' && gnuplot '{}.gp' 2> '{}.gp.log'", dir.string(), stem, stem);
  if (std::system(command.c_str()) != 0) {
    std::cerr << fmt::format("warning: gnuplot failed on {}/{}.gp (see {}.gp.log)\n", dir.string(), stem, stem);
    return false;
  }
  std::filesystem::remove(dir / (stem + ".gp.log"));
  return true;
}

}  // namespace

std::vector<std::filesystem::path> ValidationPlotFiles(const std::filesystem::path& png) {
  const std::filesystem::path dir = png.parent_path();
  const std::string stem = png.stem().string();
  return {png, dir / (stem + "_traces.csv"), dir / (stem + "_correlation.csv"), dir / (stem + ".gp")};
}

void CheckValidationPlotPath(const std::filesystem::path& png, const std::vector<std::filesystem::path>& keep) {
  const std::filesystem::path dir = png.parent_path();
  if (!dir.empty() && !std::filesystem::is_directory(dir)) {
    throw std::invalid_argument(fmt::format("--plot: folder '{}' does not exist", dir.string()));
  }
  for (const std::filesystem::path& file : ValidationPlotFiles(png)) {
    for (const std::filesystem::path& k : keep) {
      if (!k.empty() && std::filesystem::weakly_canonical(file) == std::filesystem::weakly_canonical(k)) {
        throw std::invalid_argument(
            fmt::format("--plot {}: its figure's file {} would overwrite {}", png.string(), file.string(), k.string()));
      }
    }
  }
}

bool PlotValidation(const Validation& v, const std::string& title, const std::filesystem::path& png) {
  std::filesystem::path dir = png.parent_path();
  if (dir.empty()) dir = ".";
  if (!std::filesystem::is_directory(dir)) {
    throw std::invalid_argument(fmt::format("--plot: folder '{}' does not exist", dir.string()));
  }
  const std::string stem = png.stem().string();
  if (v.t.empty() || !v.tests.available) {
    std::cerr << fmt::format("warning: {}: no simulation to draw ({})\n", png.string(), v.message);
    return false;
  }
  // Traces: t, measured and simulated angles (mrad), residuals (µrad); glitches as NaN.
  const std::size_t stride = std::max<std::size_t>(1, (v.t.size() + kMaxPlottedSamples - 1) / kMaxPlottedSamples);
  std::vector<double> t, tm, ts, pm, ps, et, ep;
  for (std::size_t k = 0; k < v.t.size(); k += stride) {
    const bool out = !v.excluded.empty() && v.excluded[k] != 0;
    t.push_back(v.t[k]);
    tm.push_back(1e3 * v.theta_measured[k]);
    ts.push_back(1e3 * v.theta_simulated[k]);
    pm.push_back(1e3 * v.psi_measured[k]);
    ps.push_back(1e3 * v.psi_simulated[k]);
    et.push_back(out ? std::nan("") : 1e6 * (v.theta_measured[k] - v.theta_simulated[k]));
    ep.push_back(out ? std::nan("") : 1e6 * (v.psi_measured[k] - v.psi_simulated[k]));
  }
  WriteCsvColumns(dir / (stem + "_traces.csv"),
                  {"t", "theta_measured_mrad", "theta_simulated_mrad", "psi_measured_mrad", "psi_simulated_mrad",
                   "theta_residual_urad", "psi_residual_urad"},
                  {&t, &tm, &ts, &pm, &ps, &et, &ep});
  // Correlations by lag: autocorrelation (lags 1…L) and cross-correlation (−L…L).
  std::vector<double> lag, wt, wp, xt, xp;
  const CorrelationTest& at = v.tests.theta.whiteness;
  const CorrelationTest& ap = v.tests.psi.whiteness;
  const CorrelationTest& ct = v.tests.theta.input_correlation;
  const CorrelationTest& cp = v.tests.psi.input_correlation;
  for (std::size_t i = 0; i < ct.lags.size(); ++i) {
    lag.push_back(ct.lags[i]);
    xt.push_back(ct.values[i]);
    xp.push_back(i < cp.values.size() ? cp.values[i] : std::nan(""));
    const auto a = std::find(at.lags.begin(), at.lags.end(), ct.lags[i]);
    wt.push_back(a == at.lags.end() ? std::nan("") : at.values[static_cast<std::size_t>(a - at.lags.begin())]);
    const auto b = std::find(ap.lags.begin(), ap.lags.end(), ct.lags[i]);
    wp.push_back(b == ap.lags.end() ? std::nan("") : ap.values[static_cast<std::size_t>(b - ap.lags.begin())]);
  }
  WriteCsvColumns(dir / (stem + "_correlation.csv"),
                  {"lag", "theta_autocorrelation", "psi_autocorrelation", "theta_cross_correlation",
                   "psi_cross_correlation"},
                  {&lag, &wt, &wp, &xt, &xp});

  const double root_n = SqrtIncluded(v);
  const double white_band = at.threshold / root_n;
  const double input_band = ct.threshold / root_n;
  auto word = [](bool passed) { return passed ? "passed" : "FAILED"; };
  const bool white = at.passed && ap.passed;
  const bool uncorrelated = ct.passed && cp.passed;
  std::string s = fmt::format(
      "set terminal pngcairo size 1300,1150 enhanced font 'Sans,11' linewidth 1.5\nset output '{}.png'\n"
      "set datafile separator ','\nset grid lc rgb '#d0d0d0'\nset key box opaque\n",
      stem);
  s += "set datafile missing 'nan'\nset key top right font ',9'\n";
  s += fmt::format("set multiplot layout 3,2 title \"{}\" font ',13'\n", FigureTitle(title, v));
  s += "set xlabel 't (s)'\n";
  s += fmt::format("set ylabel 'θ (mrad)'\nset title 'θ: fit {:.3f} %'\n", v.theta.fit_percent);
  s += fmt::format("plot '{0}_traces.csv' u 1:2 skip 1 w l lc rgb '#888888' lw 3 t 'measured', '' u 1:3 skip 1 w l lc rgb "
                   "'#d62728' t 'simulated'\n",
                   stem);
  s += fmt::format("set ylabel 'ψ (mrad)'\nset title 'ψ: fit {:.3f} %'\n", v.psi.fit_percent);
  s += fmt::format("plot '{0}_traces.csv' u 1:4 skip 1 w l lc rgb '#888888' lw 3 t 'measured', '' u 1:5 skip 1 w l lc rgb "
                   "'#1f77b4' t 'simulated'\n",
                   stem);
  const double st = 1e6 * v.theta.noise_sigma_rad, sp = 1e6 * v.psi.noise_sigma_rad;
  s += fmt::format("set ylabel 'residual (µrad)'\nset title 'θ residual: RMS {:.3g} µrad, noise σ̂ {:.3g} µrad'\n",
                   1e6 * v.theta.residual_rms_rad, st);
  s += fmt::format("plot '{0}_traces.csv' u 1:6 skip 1 w l lc rgb '#d62728' t 'measured − simulated', {1} w l dt 2 lc rgb "
                   "'black' t '±3σ̂', -{1} w l dt 2 lc rgb 'black' notitle\n",
                   stem, 3.0 * st);
  s += fmt::format("set title 'ψ residual: RMS {:.3g} µrad, noise σ̂ {:.3g} µrad'\n", 1e6 * v.psi.residual_rms_rad, sp);
  s += fmt::format("plot '{0}_traces.csv' u 1:7 skip 1 w l lc rgb '#1f77b4' t 'measured − simulated', {1} w l dt 2 lc rgb "
                   "'black' t '±3σ̂', -{1} w l dt 2 lc rgb 'black' notitle\n",
                   stem, 3.0 * sp);
  s += "set xlabel 'lag (samples)'\nset ylabel 'correlation'\nset xzeroaxis\n";
  s += fmt::format("set title 'residual autocorrelation: whiteness {}'\n", word(white));
  s += fmt::format("plot [0:{0}] '{1}_correlation.csv' u ($1-0.15):2 skip 1 w impulses lw 3 lc rgb '#d62728' t 'θ', "
                   "'' u ($1+0.15):3 skip 1 w impulses lw 3 lc rgb '#1f77b4' t 'ψ', {2} w l dt 2 lc rgb 'black' "
                   "t 'test band', -{2} w l dt 2 lc rgb 'black' notitle\n",
                   v.max_lag + 1, stem, white_band);
  s += fmt::format("set title 'cross-correlation with the torques: {}'\n", word(uncorrelated));
  s += fmt::format("plot [-{0}:{0}] '{1}_correlation.csv' u ($1-0.15):4 skip 1 w impulses lw 3 lc rgb '#d62728' "
                   "t 'θ × {2}', '' u ($1+0.15):5 skip 1 w impulses lw 3 lc rgb '#1f77b4' t 'ψ × {3}', {4} w l dt 2 "
                   "lc rgb 'black' t 'test band', -{4} w l dt 2 lc rgb 'black' notitle\n",
                   v.max_lag + 1, stem, v.tests.theta.input == "tau1" ? "τ1" : "τ2",
                   v.tests.psi.input == "tau1" ? "τ1" : "τ2", input_band);
  s += "unset multiplot\n";
  return RunGnuplotScript(dir, stem, s);
}

}  // namespace hosmid::cli
