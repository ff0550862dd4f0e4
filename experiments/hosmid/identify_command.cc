// hosmid identify: parameters of a gyroscope from a recording CSV (docs/conventions.md §5).
//   hosmid identify --input FILE.csv --output FILE.json [--estimator NAME]
//                   [--config OPTIONS.json] [--columns MAP] [--rotor-inertia KG_M2]
//                   [differentiator flags]
// The inputs are read through the column map (core/column_map.h) and their time axes
// arranged by the Identifier (core/time_axis.h: rounded stamps, missed samples, gaps).
// The recording is validated (every docs/conventions.md §5 bad-input case is one std::invalid_argument
// naming the problem and the row), differentiated, and handed to the estimator from the
// registry (default: the most accurate registered pipeline), the differentiator by
// default mode offline (the held-out choice among forward–backward Levant, Savitzky–Golay
// and the RTS smoother; an explicit --differentiator or --order without --mode selects
// that differentiator: WithExplicitDifferentiatorChoice, estimators/differentiator_request.h;
// docs/estimators.md). The JSON result is written
// atomically (estimators/result_json.h) and only when the estimate is usable — otherwise
// one line names the estimator's status and its cause; a short table goes to stdout.

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <utility>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "core/file_checks.h"
#include "core/model_structure.h"
#include "core/recording.h"
#include "core/rotor_momentum.h"
#include "core/time_axis.h"
#include "estimators/differentiator_request.h"
#include "estimators/estimator_options.h"
#include "estimators/identify.h"
#include "estimators/output_error.h"
#include "estimators/parameter_constraints.h"
#include "estimators/registry.h"
#include "estimators/validation.h"
#include "experiments/hosmid/column_flag.h"
#include "experiments/hosmid/commands.h"
#include "experiments/hosmid/differentiator_flags.h"
#include "experiments/hosmid/validation_plot.h"
#include "solvers/solver_logging.h"

namespace hosmid::cli {
namespace {

// A multiple-shooting fit's segment starts, indices of the fit's time axis (missed samples
// inserted, core/time_axis.h), as indices of the logged rows `logged_t` (the validation
// figure's); a segment that begins at an inserted sample is left to the one before it.
std::vector<SegmentStart> OnLoggedRows(const std::vector<SegmentStart>& starts, const std::vector<double>& fit_t,
                                       const std::vector<double>& logged_t) {
  std::vector<SegmentStart> out;
  for (const SegmentStart& s : starts) {
    if (s.begin >= fit_t.size()) break;
    const auto at = std::lower_bound(logged_t.begin(), logged_t.end(), fit_t[s.begin]);
    if (at == logged_t.end() || *at != fit_t[s.begin] || at == logged_t.begin()) continue;
    out.push_back({static_cast<std::size_t>(at - logged_t.begin()), s.state});
  }
  return out;
}

struct IdentifyArguments {
  std::vector<std::string> inputs;  // --input, repeatable
  std::string output;
  std::string estimator;  // empty = DefaultEstimatorName()
  std::string config;     // estimator options JSON (optional)
  std::string model;      // --model (empty = the options' own, default auto)
  std::string segments;   // --segments (empty = the options' own, default auto)
  std::string noise_model;  // --noise-model (empty = the options' own, default auto)
  double friction_velocity = 0.0;  // --friction-velocity, rad/s (0 = the options' own)
  std::vector<std::string> fix;    // NAME=VALUE
  std::vector<std::string> bound;  // NAME=LO:HI
  std::string plot;                // --plot FILE.png (empty = none)
  std::unique_ptr<DifferentiatorFlags> differentiator;  // over DefaultIdentifyDifferentiatorOptions
  bool verbose = false;  // --verbose: the solvers' own messages and reports on stderr
  std::string columns;   // --columns: the column map of the inputs (else the config's "columns")
  std::optional<double> rotor_inertia_kg_m2;  // --rotor-inertia: h = J Ω from the rotor column
};

// The request of the parsed flags (estimators/identify.h): the CLI builds it once.
IdentifyRequest RequestOf(const IdentifyArguments& a) {
  IdentifyRequest request;
  request.estimator = a.estimator;
  if (!a.config.empty()) request.estimator_options = ReadEstimatorOptionsJson(a.config);
  request.model = a.model;
  request.segments = a.segments;
  request.noise_model = a.noise_model;
  request.friction_velocity = a.friction_velocity;
  for (const std::string& f : a.fix) {
    for (const auto& [name, value] : ParseFixedParameters(f)) request.fixed[name] = value;
  }
  for (const std::string& b : a.bound) {
    for (const auto& [name, range] : ParseParameterBounds(b)) request.bounds[name] = range;
  }
  const DifferentiatorRequest differentiator = a.differentiator->Request();
  request.differentiator = differentiator.options;
  request.differentiator_named = NamesDifferentiatorOrOrder(differentiator);
  request.differentiator_mode_given = differentiator.Given("mode");
  return request;
}

void RunIdentify(const IdentifyArguments& a) {
  // The output path first: a missing folder or an unwritable file fails before any work.
  CheckOutputFile(a.output, "--output");
  if (!a.plot.empty()) {
    std::vector<std::filesystem::path> keep(a.inputs.begin(), a.inputs.end());
    keep.emplace_back(a.output);
    CheckValidationPlotPath(a.plot, keep);  // the figure never overwrites a record or the result
  }
  // Validated once, before the recordings are read: a bad name or option fails first.
  IdentifyRequest request = RequestOf(a);
  const bool h_given = request.fixed.count("h") || request.estimator_options.output_error.fixed.count("h");
  if (a.rotor_inertia_kg_m2 && h_given) {
    throw std::invalid_argument("--rotor-inertia gives h, and so does --fix h (or the config's fixed): use one");
  }
  // With a rotor, h is fixed (its value from the column, below): the request is checked
  // as such (a gain is identifiable).
  if (a.rotor_inertia_kg_m2) request.fixed["h"] = 1.0;
  std::optional<Identifier> identifier(std::in_place, request);
  const ColumnMap columns = ColumnsFromFlag(a.columns.empty() ? request.estimator_options.columns : a.columns);
  std::vector<Recording> recordings;
  for (const std::string& input : a.inputs) {
    recordings.push_back(ReadRecordingCsv(input, columns));  // throws naming the row
  }
  std::optional<RotorMomentum> rotor;
  if (a.rotor_inertia_kg_m2) {
    // h = J Ω fixed, the spin-up left out (core/rotor_momentum.h).
    rotor = LeaveOutSpinUp(&recordings, *a.rotor_inertia_kg_m2);
    request.fixed["h"] = rotor->h;
    identifier.emplace(request);
  }
  const std::vector<std::string>& names = a.inputs;
  Identification result = identifier->Run(recordings, names);
  result.rotor = rotor;
  if (result.summary.status == StatusCode::kInsufficientData) {
    // Not an error of the input: the record cannot support the model. The result says
    // why (status insufficient-data, usable false), exit 0.
    WriteFileAtomically(a.output, result.ToJson());
    std::cout << result.Report() << "  wrote " << a.output << " (no usable estimate)\n";
    return;
  }
  if (!result.usable()) throw std::runtime_error(result.FailureMessage());
  WriteFileAtomically(a.output, result.ToJson());
  std::cout << result.Report() << "  wrote " << a.output << "\n";
  if (!a.plot.empty()) {
    // The validation figure of the fit on its own record: simulated from the estimate's
    // x(t_0) when it has one (output-error), else with x(t_0) fitted.
    const Estimate& e = result.summary.estimate;
    ValidationOptions o;
    o.fit_initial_state = !e.initial_state.has_value();
    // The first record: the first piece of the first log, as the fit saw it (core/time_axis.h).
    const Recording first = PiecesOfLog(recordings.front(), a.inputs.front(), {.insert_missed_samples = false})
                                .front()
                                .recording;
    std::string title = std::filesystem::path(a.inputs.front()).filename().string() + " (fitted record)";
    if (!e.segment_starts.empty() && e.initial_state) {
      const Recording fitted = PiecesOfLog(recordings.front(), a.inputs.front()).front().recording;
      o.segment_starts = OnLoggedRows(e.segment_starts, fitted.t, first.t);
      title = fmt::format("{} (fitted record, {} segments, each from its fitted state)",
                          std::filesystem::path(a.inputs.front()).filename().string(), o.segment_starts.size() + 1);
    }
    const Validation v = ValidateModel(e.parameters, e.initial_state, first, o);
    if (PlotValidation(v, title, a.plot)) {
      std::cout << "  wrote " << a.plot << "\n";
    }
  }
}

}  // namespace


void AddIdentifyCommand(CLI::App& app, IdentifyAction action) {
  auto args = std::make_shared<IdentifyArguments>();
  CLI::App* cmd = app.add_subcommand("identify", "Identify the gyroscope's parameters from a recording CSV");
  KeepArgumentsAlive(cmd, args);
  cmd->add_option("--input", args->inputs,
                  "Recording CSV (columns t, theta, psi, tau1, tau2); repeat it to fit several records of one "
                  "gyroscope together (output-error: shared parameters, each record its own initial state and "
                  "offsets)")
      ->required();
  cmd->add_option("--output", args->output, "Result JSON to write")->required();
  cmd->add_option("--estimator", args->estimator,
                  fmt::format("Estimator: {} (default {})",
                              fmt::join(KnownEstimatorNames(), " | "), DefaultEstimatorName()));
  cmd->add_option("--config", args->config,
                  "Estimator options JSON, e.g. {\"separated\": {\"regressors\": \"linear\"}}; "
                  "unknown keys are rejected");
  cmd->add_option("--model", args->model,
                  "Model structure (output-error): auto (default: nominal unless extensions are "
                  "strongly supported), nominal, or groups of offsets, bias, friction, lag, delay, gain, "
                  "saturation and no-springs, e.g. delay,gain,saturation (gain needs h or a gain fixed)");
  cmd->add_option("--segments", args->segments,
                  "Multiple shooting (output-error; docs/output_error.md, 'Segments'): auto (default: 2 s segments "
                  "when the model has no springs and the record is 8 s or longer), off, or a segment length in "
                  "seconds; each segment its own initial state, sharing the parameters");
  cmd->add_option("--noise-model", args->noise_model,
                  "Residuals (output-error; docs/output_error.md, 'The noise model'): auto (default: output error, "
                  "and where its residuals miss the noise and are not white, the one-step predictor of an unmeasured "
                  "torque disturbance when its BIC is lower), output, or process");
  cmd->add_option("--friction-velocity", args->friction_velocity,
                  "v_s of the Coulomb friction -c tanh(rate / v_s), rad/s (output-error; docs/output_error.md, "
                  "'Friction velocity'): default 1e-3; on real logs the encoder's step over a sample eases the fit")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--fix", args->fix, "Hold a parameter at a value, NAME=VALUE (SI units; repeatable)");
  AddColumnsFlag(cmd, &args->columns, "the inputs (over the config's \"columns\")");
  cmd->add_option("--rotor-inertia", args->rotor_inertia_kg_m2,
                  "Rotor inertia J, kg·m²: h = J Ω fixed, Ω the median rotor speed of the column map's rotor column "
                  "after its spin-up, whose rows are left out")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--plot", args->plot,
                  "Also draw the fit's validation figure on its own record to this PNG (gnuplot): measured "
                  "vs simulated angles, residuals, their autocorrelation and cross-correlation with the torques");
  cmd->add_option("--bound", args->bound, "Bound a fitted parameter, NAME=LO:HI (SI units; repeatable)");
  // identify works on complete records, so its differentiator defaults are the offline
  // ones (DefaultIdentifyDifferentiatorOptions). Every differentiator flag overrides them;
  // naming a differentiator or an order without --mode selects it instead of the offline
  // choice (WithExplicitDifferentiatorChoice).
  args->differentiator =
      std::make_unique<DifferentiatorFlags>(cmd, DefaultIdentifyDifferentiatorOptions());
  cmd->add_flag("--verbose", args->verbose,
                "Show the solvers' own output on stderr: Ceres' progress and report per solve, its glog "
                "warnings, CVODE's and NLopt's messages (default: quiet)");
  cmd->callback([args, action] {
    if (action == IdentifyAction::kRequestOnly) {
      const Identifier identifier(RequestOf(*args));  // the request, validated; nothing read or run
      ColumnsFromFlag(args->columns);
      return;
    }
    SetSolverVerbose(args->verbose);
    RunIdentify(*args);
  });
}

}  // namespace hosmid::cli
