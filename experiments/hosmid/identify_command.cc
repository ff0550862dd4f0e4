// hosmid identify: parameters of a gyroscope from a recording CSV (docs/conventions.md §5).
//   hosmid identify --input FILE.csv --output FILE.json [--estimator NAME]
//                   [--config OPTIONS.json] [differentiator flags]
// The recording is validated (every docs/conventions.md §5 bad-input case is one std::invalid_argument
// naming the problem and the row), differentiated, and handed to the estimator from the
// registry (default: the most accurate registered pipeline), the differentiator by
// default Levant order 4 forward–backward (offline records; see docs/estimators.md). The JSON result is written
// atomically (estimators/result_json.h) and only when the estimate is usable — otherwise
// one line names the estimator's status and its cause; a short table goes to stdout.

#include <chrono>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>

#include <fmt/format.h>

#include "core/differentiate_recording.h"
#include "core/model_structure.h"
#include "core/outlier_screening.h"
#include "estimators/output_error.h"
#include "estimators/residual_diagnostics.h"
#include "core/differentiator.h"
#include "core/file_checks.h"
#include "core/parameters.h"
#include "core/recording.h"
#include "estimators/equation_error_data.h"
#include "estimators/estimator_options.h"
#include "estimators/registry.h"
#include "estimators/result_json.h"
#include "experiments/hosmid/commands.h"
#include "experiments/hosmid/differentiator_flags.h"
#include "experiments/hosmid/model_flags.h"

namespace hosmid::cli {
namespace {

struct IdentifyArguments {
  std::string input;
  std::string output;
  std::string estimator;  // empty = DefaultEstimatorName()
  std::string config;     // estimator options JSON (optional)
  std::string model;      // --model (empty = the options' own, default auto)
  std::vector<std::string> fix;    // NAME=VALUE
  std::vector<std::string> bound;  // NAME=LO:HI
  DifferentiatorOptions differentiator;
};

// The torques must move the gimbals: with both identically zero no parameter scale can
// be identified (docs/conventions.md §5, "torques that do not excite the system").
void CheckTorquesExcite(const Recording& recording) {
  for (std::size_t k = 0; k < recording.size(); ++k) {
    if (recording.tau1[k] != 0.0 || recording.tau2[k] != 0.0) return;
  }
  throw std::invalid_argument(
      fmt::format("torques do not excite the system: tau1 and tau2 are zero in every row "
                  "(rows 1 to {})",
                  recording.size()));
}

// "<input>: <estimator> <status>: <message>" for an estimate that is not usable: the
// estimator's own status and message name the cause (a singular regressor, a standard
// error too large, ...). Torques that are zero in every row never get here
// (CheckTorquesExcite).
std::string EstimateFailure(const std::string& input, const std::string& name, const Summary& s) {
  std::string why = s.message;
  std::string invalid;
  if (Usable(s.status) && !s.estimate.parameters.IsValid(&invalid)) {
    why = s.message.empty() ? "unusable parameters: " + invalid
                            : fmt::format("{}; unusable parameters: {}", s.message, invalid);
  }
  return fmt::format("{}: {} {}: {}", input, name, ToString(s.status), why);
}

void RunIdentify(const IdentifyArguments& a) {
  const auto begin = std::chrono::steady_clock::now();
  // The output path, the options and the estimator first: a bad name, config or output
  // fails before any work.
  CheckOutputFile(a.output, "--output");
  EstimatorOptions options;
  if (!a.config.empty()) options = ReadEstimatorOptionsJson(a.config);
  ApplyModelFlags(a.model, a.fix, a.bound, &options);
  const std::string name = a.estimator.empty() ? DefaultEstimatorName() : a.estimator;
  const std::unique_ptr<Estimator> estimator = MakeEstimator(name, options);
  a.differentiator.Validate();

  const Recording recording = ReadRecordingCsv(a.input);  // throws naming the row
  if (recording.size() < kMinEquationErrorSamples) {
    throw std::invalid_argument(fmt::format("{}: too few samples: {} rows (at least {} needed)",
                                            a.input, recording.size(), kMinEquationErrorSamples));
  }
  CheckTorquesExcite(recording);

  const auto differentiate_begin = std::chrono::steady_clock::now();
  // Glitches are screened before differentiating (they wreck HOSM accelerations) and
  // left out of the output-error fit.
  OutlierReport glitches;
  const DifferentiatedDataset data = DifferentiateScreened(recording, a.differentiator, &glitches);
  const double differentiation_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - differentiate_begin).count();
  if (data.valid_size() < kMinEquationErrorSamples) {
    throw std::invalid_argument(fmt::format(
        "{}: too few samples: the differentiator converged on {} of {} rows (at least {} "
        "needed; use a longer record or a smaller --skip)",
        a.input, data.valid_size(), recording.size(), kMinEquationErrorSamples));
  }

  const Summary s = estimator->Estimate(data);
  if (!s.IsUsable()) throw std::runtime_error(EstimateFailure(a.input, name, s));

  ResultContext context;
  context.estimator = name;
  context.input = a.input;
  context.differentiator = data.differentiator;
  context.samples = recording.size();
  context.valid_begin = data.valid_begin;
  context.valid_end = data.valid_end;
  context.sample_time_s = recording.sample_time_s();
  context.differentiation_wall_time_s = differentiation_s;
  context.estimator_options = options;
  context.residual_tests = DiagnoseResiduals(data, s.estimate);
  context.total_wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  WriteFileAtomically(a.output, ResultToJson(s, context));

  // The human summary.
  std::cout << fmt::format("{}: {} ({} iterations, {:.3f} s) on {} ({} samples, valid {}..{})\n",
                           name, ToString(s.status), s.iterations, s.wall_time_s, a.input,
                           recording.size(), data.valid_begin, data.valid_end);
  std::cout << fmt::format("  {:<4} {:>15} {:>13}\n", "", "estimate", "std. error");
  const ParameterVector v = ToVector(s.estimate.parameters);
  for (int i = 0; i < 7; ++i) {
    const std::string se = s.estimate.standard_errors
                               ? fmt::format("± {:.3e}", (*s.estimate.standard_errors)[i])
                               : std::string("—");
    std::cout << fmt::format("  {:<4} {:>15.8e} {:>13}\n", kParameterNames[i], v[i], se);
  }
  if (s.estimate.parameters.D) {
    std::cout << fmt::format("  {:<4} {:>15.8e}\n", "D", *s.estimate.parameters.D);
  }
  for (const auto& [pname, se] : s.estimate.extension_standard_errors) {
    std::cout << fmt::format("  {:<4} {:>15.8e} {:>13}\n", pname, FindParameter(s.estimate.parameters, pname).value_or(std::nan("")),
                             fmt::format("± {:.3e}", se));
  }
  if (name == "output-error") {
    const std::string structure =
        s.model_extensions.empty() ? std::string("nominal") : fmt::format("{}", fmt::join(s.model_extensions, "+"));
    std::cout << (s.model_candidates.empty()
                      ? fmt::format("  model: {} (given)\n", structure)
                      : fmt::format("  model: {} ({} candidate{} tried)\n", structure, s.model_candidates.size(),
                                    s.model_candidates.size() == 1 ? "" : "s"));
  }
  if (!s.outlier_samples.empty() || glitches.too_many) {
    std::cout << fmt::format("  glitches: {} sample{} left out{}\n", s.outlier_samples.size(),
                             s.outlier_samples.size() == 1 ? "" : "s",
                             glitches.too_many ? " (screen skipped on a channel: too many candidates)" : "");
  }
  std::cout << "  " << context.residual_tests.Line() << "\n";
  if (!s.message.empty()) std::cout << "  note: " << s.message << "\n";
  std::cout << "  wrote " << a.output << "\n";
}

}  // namespace

void ApplyModelFlags(const std::string& model, const std::vector<std::string>& fix,
                     const std::vector<std::string>& bound, EstimatorOptions* options) {
  OutputErrorEstimator::Options& o = options->output_error;
  if (!model.empty()) {
    if (model != "auto") ModelStructure::Parse(model);  // throws naming the group
    o.model = model;
  }
  for (const std::string& f : fix) {
    for (const auto& [name, value] : ParseFixedParameters(f)) o.fixed[name] = value;
  }
  for (const std::string& b : bound) {
    for (const auto& [name, range] : ParseParameterBounds(b)) o.fit.bounds[name] = range;
  }
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument("output-error options: " + why);
}

void AddIdentifyCommand(CLI::App& app) {
  auto args = std::make_shared<IdentifyArguments>();
  CLI::App* cmd = app.add_subcommand("identify", "Identify the gyroscope's parameters from a recording CSV");
  cmd->add_option("--input", args->input, "Recording CSV (columns t, theta, psi, tau1, tau2)")
      ->required();
  cmd->add_option("--output", args->output, "Result JSON to write")->required();
  cmd->add_option("--estimator", args->estimator,
                  fmt::format("Estimator: {} (default {})",
                              fmt::join(KnownEstimatorNames(), " | "), DefaultEstimatorName()));
  cmd->add_option("--config", args->config,
                  "Estimator options JSON, e.g. {\"separated\": {\"regressors\": \"linear\"}}; "
                  "unknown keys are rejected");
  // identify works on complete records, so its differentiator defaults are the offline
  // ones (DefaultIdentifyDifferentiatorOptions). Every differentiator flag overrides them.
  args->differentiator = DefaultIdentifyDifferentiatorOptions();
  cmd->add_option("--model", args->model,
                  "Model structure (output-error): auto (default: nominal unless extensions are "
                  "strongly supported), nominal, or groups offsets,bias,friction,lag");
  cmd->add_option("--fix", args->fix, "Hold a parameter at a value, NAME=VALUE (SI units; repeatable)");
  cmd->add_option("--bound", args->bound, "Bound a fitted parameter, NAME=LO:HI (SI units; repeatable)");
  AddDifferentiatorFlags(cmd, &args->differentiator);
  cmd->callback([args] { RunIdentify(*args); });
}

}  // namespace hosmid::cli
