// hosmid identify: parameters of a gyroscope from a recording CSV (docs/conventions.md §5).
//   hosmid identify --input FILE.csv --output FILE.json [--estimator NAME]
//                   [--config OPTIONS.json] [differentiator flags]
// The recording is validated (every docs/conventions.md §5 bad-input case is one std::invalid_argument
// naming the problem and the row), differentiated, and handed to the estimator from the
// registry (default: the most accurate registered pipeline), the differentiator by
// default Levant order 4 forward–backward (offline records; see docs/estimators.md). The JSON result is written
// atomically and only when the estimate is usable; a short table goes to stdout.

#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/differentiate_recording.h"
#include "core/differentiator.h"
#include "core/parameters.h"
#include "core/recording.h"
#include "estimators/equation_error_data.h"
#include "estimators/estimator_options.h"
#include "estimators/registry.h"
#include "experiments/hosmid/commands.h"
#include "experiments/hosmid/differentiator_flags.h"

namespace hosmid::cli {
namespace {

using nlohmann::json;

struct IdentifyArguments {
  std::string input;
  std::string output;
  std::string estimator;  // empty = DefaultEstimatorName()
  std::string config;     // estimator options JSON (optional)
  DifferentiatorOptions differentiator;
};

// A number, or null when it is not finite (JSON has no NaN).
json Number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json ParameterObject(const ParameterVector& v, const std::optional<double>& D = std::nullopt) {
  json object = json::object();
  for (int i = 0; i < 7; ++i) object[std::string(kParameterNames[i])] = Number(v[i]);
  if (D.has_value()) object["D"] = Number(*D);
  return object;
}

json EstimateObject(const Estimate& e) {
  json object = json::object();
  object["parameters"] = ParameterObject(ToVector(e.parameters), e.parameters.D);
  if (e.standard_errors) object["standard_errors"] = ParameterObject(*e.standard_errors);
  if (e.crlb_standard_deviations) object["crlb"] = ParameterObject(*e.crlb_standard_deviations);
  if (e.initial_state) {
    const State4d& x = *e.initial_state;
    object["initial_state"] = {{"theta", x[0]}, {"theta_d", x[1]}, {"psi", x[2]}, {"psi_d", x[3]}};
  }
  return object;
}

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

void RunIdentify(const IdentifyArguments& a) {
  const auto begin = std::chrono::steady_clock::now();
  // Options and the estimator first: a bad name or config fails before any work.
  const EstimatorOptions options =
      a.config.empty() ? EstimatorOptions{} : ReadEstimatorOptionsJson(a.config);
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
  const DifferentiatedDataset data = DifferentiateRecording(recording, a.differentiator);
  const double differentiation_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - differentiate_begin).count();
  if (data.valid_size() < kMinEquationErrorSamples) {
    throw std::invalid_argument(fmt::format(
        "{}: too few samples: the differentiator converged on {} of {} rows (at least {} "
        "needed; use a longer record or a smaller --skip)",
        a.input, data.valid_size(), recording.size(), kMinEquationErrorSamples));
  }

  const Summary s = estimator->Estimate(data);
  if (!s.IsUsable()) {
    if (s.status == EstimatorStatus::kInsufficientExcitation) {
      throw std::invalid_argument(
          fmt::format("{}: torques do not excite the system: {}", a.input, s.message));
    }
    throw std::runtime_error(
        fmt::format("{}: {} failed ({}): {}", a.input, name, ToString(s.status), s.message));
  }

  json result = json::object();
  result["estimator"] = name;
  result["status"] = std::string(ToString(s.status));
  result["message"] = s.message;
  result["input"] = a.input;
  result["differentiator"] = data.differentiator;
  const json estimate = EstimateObject(s.estimate);
  result["parameters"] = estimate["parameters"];
  result["standard_errors"] = estimate.contains("standard_errors") ? estimate["standard_errors"]
                                                                   : json::object();
  if (estimate.contains("crlb")) result["crlb"] = estimate["crlb"];
  if (estimate.contains("initial_state")) result["initial_state"] = estimate["initial_state"];
  json diagnostics = json::object();
  diagnostics["converged"] = s.converged();
  diagnostics["iterations"] = s.iterations;
  diagnostics["residual_rms_rad"] = Number(s.residual_rms_rad);
  diagnostics["noise_sigma_rad"] = Number(s.noise_sigma_rad);
  diagnostics["condition_number"] = Number(s.condition_number);
  diagnostics["wall_time_s"] = s.wall_time_s;
  diagnostics["differentiation_wall_time_s"] = differentiation_s;
  diagnostics["samples"] = recording.size();
  diagnostics["samples_used"] = s.samples_used;
  diagnostics["valid_window"] = {data.valid_begin, data.valid_end};
  diagnostics["sample_time_s"] = recording.sample_time_s();
  for (const auto& [key, value] : s.diagnostics) diagnostics[key] = Number(value);
  diagnostics["total_wall_time_s"] =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  result["diagnostics"] = diagnostics;
  json stages = json::array();
  for (const auto& [stage, e] : s.stages) {
    json entry = EstimateObject(e);
    entry["name"] = stage;
    stages.push_back(entry);
  }
  result["stages"] = stages;
  result["estimator_options"] = json::parse(EstimatorOptionsToJson(options));
  WriteFileAtomically(a.output, result.dump(2) + "\n");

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
  if (!s.message.empty()) std::cout << "  note: " << s.message << "\n";
  std::cout << "  wrote " << a.output << "\n";
}

}  // namespace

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
  AddDifferentiatorFlags(cmd, &args->differentiator);
  cmd->callback([args] { RunIdentify(*args); });
}

}  // namespace hosmid::cli
