// hosmid validate: does an identified model reproduce a record it was not fitted to?
//   hosmid validate --params RESULT.json --input RECORD.csv --output VALIDATION.json
//                   [--plot FILE.png] [--significance A] [--max-lag L] [--columns MAP] [--verbose]
// The model (identify's result JSON, or a parameters JSON as simulate takes) is
// simulated under the record's torques with only its initial state (and the sensor
// offsets, when the model has them) fitted (estimators/validation.h, docs/validation.md).
// Writes the verdict, the fit percentage and residual RMS per channel, and the residual
// tests; prints a short summary. Bad input gives one line on stderr, exit code 1, and no
// output file.

#include <filesystem>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/parameters.h"
#include "core/recording.h"
#include "core/time_axis.h"
#include "estimators/validation.h"
#include "experiments/hosmid/column_flag.h"
#include "experiments/hosmid/commands.h"
#include "experiments/hosmid/validation_plot.h"
#include "solvers/solver_logging.h"

namespace hosmid::cli {
namespace {

struct ValidateArguments {
  std::string params;
  std::string input;
  std::string output;
  std::string plot;
  ValidationOptions options;
  bool verbose = false;  // --verbose: the solvers' own messages and reports on stderr
  std::string columns;   // --columns: the record's column map
};

// The model: `paper`, identify's result JSON or a parameters JSON (core/parameters.h
// reads both: the parameters at top level or under "parameters").
Parameters ReadModel(const std::string& path) {
  if (path == "paper") return Parameters::Paper();
  if (std::filesystem::is_directory(path)) throw std::invalid_argument(fmt::format("{}: is a directory", path));
  return ReadParametersJson(path);
}

void RunValidate(const ValidateArguments& a) {
  std::string why;
  if (!a.options.IsValid(&why)) throw std::invalid_argument(why);
  const Parameters model = ReadModel(a.params);
  if (!model.IsValid(&why)) throw std::invalid_argument(fmt::format("{}: {}", a.params, why));
  if (!a.plot.empty()) CheckValidationPlotPath(a.plot, {a.input, a.output, a.params});
  // The log's time axis (core/time_axis.h): rounded stamps on their grid, missed samples
  // as the longer intervals they were; a log split at gaps is validated on its longest piece.
  const RecordPiece piece = LongestPiece(ReadRecordingCsv(a.input, ColumnsFromFlag(a.columns)), a.input);
  const Recording& record = piece.recording;
  // The fit's own x(t_0) belongs to its record, not to this one: start from the data.
  const Validation v = ValidateModel(model, std::nullopt, record, a.options);
  nlohmann::json document = nlohmann::json::parse(ValidationToJson(v, a.input, a.params));
  document["time_axis"] = nlohmann::json::parse(piece.time_axis.ToJson());
  document["rows"] = {piece.first_row, piece.last_row};
  WriteFileAtomically(a.output, document.dump(2) + "\n");
  std::cout << fmt::format("{}: {} on {} ({} samples{})\n", a.params, v.verdict(), piece.name, record.size(),
                           v.excluded_samples > 0 ? fmt::format(", {} glitches left out", v.excluded_samples) : "");
  if (piece.time_axis.Remarkable()) std::cout << "  time axis: " << piece.time_axis.Describe() << "\n";
  if (piece.time_axis.pieces > 1) {
    std::cout << fmt::format("  validated on rows {}-{}, the longest of the log's {} pieces\n", piece.first_row,
                             piece.last_row, piece.time_axis.pieces);
  }
  if (v.windows > 1) {
    std::cout << fmt::format("  horizon: {} windows of {:.3g} s, each from a state fitted to its first quarter\n",
                             v.windows, v.horizon_s);
  }
  std::cout << fmt::format("  {:<6} {:>10} {:>16} {:>16}\n", "", "fit %", "residual RMS", "noise sigma");
  std::cout << fmt::format("  {:<6} {:>10.4f} {:>12.3e} rad {:>12.3e} rad\n", "theta", v.theta.fit_percent,
                           v.theta.residual_rms_rad, v.theta.noise_sigma_rad);
  std::cout << fmt::format("  {:<6} {:>10.4f} {:>12.3e} rad {:>12.3e} rad\n", "psi", v.psi.fit_percent,
                           v.psi.residual_rms_rad, v.psi.noise_sigma_rad);
  std::cout << "  " << v.tests.Line() << "\n";
  std::cout << "  " << v.message << "\n";
  std::cout << "  wrote " << a.output << "\n";
  if (!a.plot.empty() && PlotValidation(v, std::filesystem::path(a.input).filename().string(), a.plot)) {
    std::cout << "  wrote " << a.plot << "\n";
  }
}

}  // namespace

void AddValidateCommand(CLI::App& app) {
  auto args = std::make_shared<ValidateArguments>();
  CLI::App* cmd = app.add_subcommand(
      "validate", "Validate an identified model on a record: fit %, residual whiteness and input correlation");
  KeepArgumentsAlive(cmd, args);
  cmd->add_option("--params", args->params, "paper, identify's result JSON, or a parameters JSON")->required();
  cmd->add_option("--input", args->input, "Recording CSV (columns t, theta, psi, tau1, tau2)")->required();
  cmd->add_option("--output", args->output, "Validation JSON to write")->required();
  AddColumnsFlag(cmd, &args->columns);
  cmd->add_option("--plot", args->plot, "Also draw the validation figure to this PNG (gnuplot)");
  cmd->add_option("--significance", args->options.significance,
                  "Overall false-alarm rate of the verdict (default 0.01)");
  cmd->add_option("--max-lag", args->options.max_lag, "Lags of the residual tests (default 25)");
  cmd->add_option("--horizon", args->options.horizon_s,
                  "Validate over windows of this length, s, each simulated from a state fitted to its first "
                  "quarter (docs/validation.md, 'A horizon'): for models whose free simulation drifts; "
                  "default 0 = the whole record from one initial state")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--verbose", args->verbose,
                "Show the solvers' own output on stderr: Ceres' progress and report of the initial-state fit, "
                "its glog warnings, CVODE's messages (default: quiet)");
  cmd->callback([args] {
    SetSolverVerbose(args->verbose);
    RunValidate(*args);
  });
}

}  // namespace hosmid::cli
