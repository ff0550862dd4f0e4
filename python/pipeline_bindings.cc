// hosmid.simulate, the native identify (Identification), crlb and the registries'
// lists (docs/python.md). Each does what its `hosmid` command does, without the files.

#include <algorithm>
#include <array>
#include <filesystem>
#include <map>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "core/differentiator.h"
#include "core/excitation.h"
#include "core/model_structure.h"
#include "core/rotor_momentum.h"
#include "core/time_axis.h"
#include "estimators/estimator_options.h"
#include "estimators/identify.h"
#include "estimators/parameter_constraints.h"
#include "estimators/registry.h"
#include "estimators/validation.h"
#include "python/bindings.h"
#include "solvers/cramer_rao_bound.h"
#include "solvers/simulator.h"
#include "solvers/solver_logging.h"

namespace hosmid::python {
namespace {

using InitialState = std::optional<std::array<double, 4>>;

State4d ToState(const InitialState& x) {
  return x ? State4d((*x)[0], (*x)[1], (*x)[2], (*x)[3]) : State4d::Zero();
}

// The torques of simulate's `excitation`: a known name on the grid (duration, rate,
// start; defaults 10 s, 3 kHz, 0 s as in the CLI), a Recording or (t, tau1, tau2), or a
// torque CSV's path (its time grid; the grid arguments then do not apply).
TorqueProfile ExcitationFromPython(py::handle excitation, const Parameters& p, std::optional<double> duration_s,
                                   std::optional<double> rate_hz, std::optional<double> start_s,
                                   const std::optional<std::string>& column_map) {
  const std::vector<std::string> known = KnownExcitationNames();
  const bool named = py::isinstance<py::str>(excitation) &&
                     std::find(known.begin(), known.end(), excitation.cast<std::string>()) != known.end();
  if (!named && (duration_s || rate_hz || start_s)) {
    throw std::invalid_argument(
        "duration, rate and start do not apply with a recorded excitation (it gives the time grid)");
  }
  if (column_map && !(py::isinstance<py::str>(excitation) || py::hasattr(excitation, "__fspath__"))) {
    throw std::invalid_argument("columns applies to a torque CSV file given as excitation");
  }
  try {
    if (named) {
      if (column_map) throw std::invalid_argument("columns applies to a torque CSV file, not a named excitation");
      const std::vector<double> grid = UniformTimeGrid(duration_s.value_or(10.0), rate_hz.value_or(3000.0),
                                                       start_s.value_or(0.0));
      return MakeExcitation(excitation.cast<std::string>(), grid, p);
    }
    if (py::isinstance<PyRecording>(excitation)) {
      return ExcitationFromRecording(excitation.cast<const PyRecording&>().recording);
    }
    if (py::isinstance<py::tuple>(excitation) || py::isinstance<py::list>(excitation)) {
      const py::sequence columns = py::reinterpret_borrow<py::sequence>(excitation);
      if (columns.size() != 3) throw std::invalid_argument("expected (t, tau1, tau2)");
      TorqueProfile u{VectorFromPython(columns[0], "t"), VectorFromPython(columns[1], "tau1"),
                      VectorFromPython(columns[2], "tau2")};
      Recording check{u.t, std::vector<double>(u.size()), std::vector<double>(u.size()), u.tau1, u.tau2, {}, {}};
      check.Validate();
      return u;
    }
    if (py::isinstance<py::str>(excitation) || py::hasattr(excitation, "__fspath__")) {
      const std::string path = py::str(excitation).cast<std::string>();
      if (path.ends_with(".csv") || path.find('/') != std::string::npos || std::filesystem::exists(path)) {
        return ExcitationFromRecording(ReadTorqueCsv(path, ColumnsFromPython(column_map)));
      }
      throw std::invalid_argument(fmt::format("unknown excitation '{}' (known: {}, or a torque CSV file)", path,
                                              fmt::join(known, ", ")));
    }
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(fmt::format("excitation: {}", e.what()));
  }
  throw std::invalid_argument(fmt::format(
      "excitation: expected a name ({}), a Recording, (t, tau1, tau2) or a torque CSV file",
      fmt::join(known, ", ")));
}

py::object Simulate(py::handle params, py::handle excitation, std::optional<double> duration_s,
                    std::optional<double> rate_hz, std::optional<double> start_s, double noise_sigma_rad,
                    std::uint64_t seed, double quantization_rad, const InitialState& initial_state,
                    bool with_states, const std::optional<std::string>& columns) {
  const Parameters p = ParametersFromPython(params);
  const TorqueProfile u = ExcitationFromPython(excitation, p, duration_s, rate_hz, start_s, columns);
  SimulationOptions options;
  options.noise_sigma_rad = noise_sigma_rad;
  options.quantization_step_rad = quantization_rad;
  options.seed = seed;
  options.initial_state = ToState(initial_state);
  SimulationResult result;
  {
    py::gil_scoped_release release;
    result = Simulate(p, u, options);
  }
  const std::size_t n = result.recording.size();
  py::object recording = py::cast(PyRecording{std::move(result.recording), ""});
  if (!with_states) return recording;
  // The truth as fresh arrays: θ, θ̇, ψ, ψ̇ (rad, rad/s) and θ̈, ψ̈ (rad/s², under the
  // torque held from each sample), the CLI's --with-states columns.
  const char* names[6] = {"theta", "theta_d", "psi", "psi_d", "theta_dd", "psi_dd"};
  py::dict truth;
  for (int c = 0; c < 6; ++c) {
    py::array_t<double> column(static_cast<py::ssize_t>(n));
    double* out = column.mutable_data();
    for (std::size_t k = 0; k < n; ++k) {
      out[k] = c < 4 ? result.states[k][c] : result.accelerations[k][c - 4];
    }
    truth[names[c]] = column;
  }
  return py::make_tuple(recording, truth);
}

// verbose= of identify and validate: the solvers' own output on stderr for one call
// (solvers/solver_logging.h), the process-wide setting as it was afterwards.
class ScopedSolverVerbosity {
 public:
  explicit ScopedSolverVerbosity(bool verbose) : before_(SolverVerbose()) { SetSolverVerbose(verbose); }
  ~ScopedSolverVerbosity() { SetSolverVerbose(before_); }
  ScopedSolverVerbosity(const ScopedSolverVerbosity&) = delete;
  ScopedSolverVerbosity& operator=(const ScopedSolverVerbosity&) = delete;

 private:
  bool before_;
};

// The estimator options of `config`: None, a dict or JSON text, or a JSON file's path
// (read as `hosmid identify --config FILE`, its name prefixed to errors).
EstimatorOptions EstimatorOptionsFromPython(py::handle config) {
  if (config.is_none()) return {};
  if (py::isinstance<py::dict>(config)) {
    const std::string text = py::module_::import("json").attr("dumps")(config).cast<std::string>();
    try {
      return EstimatorOptionsFromJson(text);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(fmt::format("config: {}", e.what()));
    }
  }
  const std::string text = py::str(config).cast<std::string>();
  if (text.find('{') != std::string::npos) {
    try {
      return EstimatorOptionsFromJson(text);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(fmt::format("config: {}", e.what()));
    }
  }
  return ReadEstimatorOptionsJson(text);
}

// The texts of a fix/bound keyword given as text: one "NAME=…[,…]" or a list of them.
std::vector<std::string> ConstraintTexts(py::handle given) {
  if (py::isinstance<py::str>(given)) return {given.cast<std::string>()};
  std::vector<std::string> texts;
  for (py::handle item : given) texts.push_back(py::str(item).cast<std::string>());
  return texts;
}

// A fix/bound keyword as the request's map: None, {name: value} (each value converted by
// `from_python`, else "<what>: the value of '<name>' must be <wanted>"), or the CLI's
// text(s) "NAME=…[,…]", parsed by the CLI's own parser `parse`
// (estimators/parameter_constraints.h).
template <typename Value, typename FromPython, typename Parse>
std::map<std::string, Value> ConstraintsFromPython(py::handle given, const char* what, const char* wanted,
                                                   FromPython from_python, Parse parse) {
  std::map<std::string, Value> out;
  if (given.is_none()) return out;
  if (!py::isinstance<py::dict>(given)) {
    for (const std::string& text : ConstraintTexts(given)) {
      for (const auto& [name, value] : parse(text)) out[name] = value;
    }
    return out;
  }
  for (const auto& [name, value] : py::reinterpret_borrow<py::dict>(given)) {
    const std::string key = py::str(name).cast<std::string>();
    try {
      out[key] = from_python(value);
    } catch (const py::cast_error&) {
      throw std::invalid_argument(fmt::format("{}: the value of '{}' must be {}", what, key, wanted));
    }
  }
  return out;
}

// fix = None, {name: value} or "NAME=VALUE[,…]".
std::map<std::string, double> FixedFromPython(py::handle fix) {
  return ConstraintsFromPython<double>(
      fix, "fix", "a number", [](py::handle v) { return v.cast<double>(); }, ParseFixedParameters);
}

// bound = None, {name: (lo, hi)} or "NAME=LO:HI[,…]".
std::map<std::string, ParameterBound> BoundsFromPython(py::handle bound) {
  return ConstraintsFromPython<ParameterBound>(
      bound, "bound", "(lower, upper)",
      [](py::handle v) {
        const auto pair = v.cast<std::pair<double, double>>();
        return ParameterBound{pair.first, pair.second};
      },
      ParseParameterBounds);
}

// The identification of `records` as `hosmid identify` makes it: one request (the config,
// model, fix and bound as --model, --fix, --bound, the differentiator keywords over
// identify's default differentiator), validated once.
Identification IdentifyRecords(const std::vector<const PyRecording*>& records, std::vector<std::string> names,
                               const std::string& estimator, py::handle config, const std::string& model,
                               const std::string& segments, const std::string& noise_model, py::handle fix, py::handle bound, const py::dict& differentiator,
                               bool verbose, std::optional<double> rotor_inertia_kg_m2) {
  IdentifyRequest request;
  request.estimator = estimator;
  request.estimator_options = EstimatorOptionsFromPython(config);
  request.model = model;
  request.segments = segments;
  request.noise_model = noise_model;
  request.fixed = FixedFromPython(fix);
  request.bounds = BoundsFromPython(bound);
  const DifferentiatorRequest keywords =
      DifferentiatorRequestFromKeywords(differentiator, DefaultIdentifyDifferentiatorOptions());
  request.differentiator = keywords.options;
  // As the CLI: a differentiator or an order without a mode selects it (not the offline choice).
  request.differentiator_named = NamesDifferentiatorOrOrder(keywords);
  request.differentiator_mode_given = keywords.Given("mode");
  const bool h_given = request.fixed.count("h") || request.estimator_options.output_error.fixed.count("h");
  if (rotor_inertia_kg_m2 && h_given) {
    throw std::invalid_argument("rotor_inertia gives h, and so does fix h (or the config's fixed): use one");
  }
  if (rotor_inertia_kg_m2) request.fixed["h"] = 1.0;  // checked as fixed; the rotor gives its value below
  std::optional<Identifier> identifier(std::in_place, request);
  if (records.empty()) throw std::invalid_argument("identify: no recording given");

  // One record is identified in place; several (or records whose spin-up is cut off) are
  // gathered (Identify takes a span).
  std::vector<Recording> gathered;
  std::span<const Recording> span(&records.front()->recording, 1);
  if (records.size() > 1 || rotor_inertia_kg_m2) {
    for (const PyRecording* r : records) gathered.push_back(r->recording);
    span = gathered;
  }
  std::optional<RotorMomentum> rotor;
  if (rotor_inertia_kg_m2) {  // as identify --rotor-inertia (core/rotor_momentum.h)
    rotor = LeaveOutSpinUp(&gathered, *rotor_inertia_kg_m2);
    request.fixed["h"] = rotor->h;
    identifier.emplace(request);
  }
  const ScopedSolverVerbosity verbosity(verbose);
  py::gil_scoped_release release;
  Identification result = identifier->Run(span, names);
  result.rotor = rotor;
  return result;
}

}  // namespace

void BindPipelines(py::module_& m) {
  m.def("simulate", &Simulate, py::arg("params") = py::none(), py::arg("excitation") = "multisine",
        py::kw_only(), py::arg("duration") = py::none(), py::arg("rate") = py::none(),
        py::arg("start") = py::none(), py::arg("noise") = 0.0, py::arg("seed") = 1,
        py::arg("quantization") = 0.0, py::arg("initial_state") = py::none(),
        py::arg("with_states") = false, py::arg("columns") = py::none(), R"doc(
Truth simulation (`hosmid simulate`, CVODE): params None/"paper" (Eq. 35), a dict, JSON
text or file, or an identify result; excitation "multisine" | "pulses" |
"large-deflection" on duration (s, default 10), rate (Hz, default 3000), start (s, 0),
or a Recording, (t, tau1, tau2) or a torque CSV (columns: its column map, the CLI's
--columns; only t, tau1, tau2 are read); noise (rad, 1σ Gaussian on theta, psi),
seed, quantization (rad), initial_state [θ, θ̇, ψ, ψ̇]. Returns a Recording, or
(Recording, truth) with with_states=True, truth = {theta, theta_d, psi, psi_d,
theta_dd, psi_dd} as arrays.)doc");

  py::class_<Identification>(m, "NativeIdentification",
                             "What estimators/identify.h returns; hosmid.identify wraps it")
      .def_readonly("estimator", &Identification::estimator)
      .def_property_readonly("status", [](const Identification& r) { return std::string(ToString(r.summary.status)); })
      .def_property_readonly("message", [](const Identification& r) { return r.summary.message; })
      .def_property_readonly("usable", &Identification::usable)
      .def("failure_message", &Identification::FailureMessage)
      .def("to_json", &Identification::ToJson)
      .def("report", &Identification::Report)
      .def_property_readonly("records", [](const Identification& r) {
        std::vector<std::string> inputs;
        for (const IdentifiedRecord& record : r.records) inputs.push_back(record.input);
        return inputs;
      });

  m.def("_identify", &IdentifyRecords, py::arg("recordings"), py::arg("names"), py::arg("estimator"),
        py::arg("config"), py::arg("model"), py::arg("segments"), py::arg("noise_model"), py::arg("fix"), py::arg("bound"), py::arg("differentiator"),
        py::arg("verbose") = false, py::arg("rotor_inertia") = py::none(),
        "estimators/identify.h Identify; use hosmid.identify");

  m.def("_validate", [](py::handle params, const PyRecording& recording, const std::string& input,
                        double significance, int max_lag, double horizon, bool verbose) {
    const Parameters p = ParametersFromPython(params);
    ValidationOptions options;
    options.significance = significance;
    options.max_lag = max_lag;
    options.horizon_s = horizon;
    Validation v;
    {
      const ScopedSolverVerbosity verbosity(verbose);
      py::gil_scoped_release release;
      // As `hosmid validate`: the log's time axis, its longest piece (core/time_axis.h).
      v = ValidateModel(p, std::nullopt, LongestPiece(recording.recording, input).recording, options);
    }
    py::dict traces;
    traces["t"] = py::array_t<double>(static_cast<py::ssize_t>(v.t.size()), v.t.data());
    traces["theta_measured"] = py::array_t<double>(static_cast<py::ssize_t>(v.t.size()), v.theta_measured.data());
    traces["psi_measured"] = py::array_t<double>(static_cast<py::ssize_t>(v.t.size()), v.psi_measured.data());
    traces["theta_simulated"] = py::array_t<double>(static_cast<py::ssize_t>(v.t.size()), v.theta_simulated.data());
    traces["psi_simulated"] = py::array_t<double>(static_cast<py::ssize_t>(v.t.size()), v.psi_simulated.data());
    return py::make_tuple(ValidationToJson(v, input, ""), traces);
  }, py::arg("params"), py::arg("recording"), py::arg("input"), py::arg("significance"), py::arg("max_lag"),
        py::arg("horizon"),
        py::arg("verbose") = false, "estimators/validation.h ValidateModel; use hosmid.validate");

  m.def("crlb", [](py::handle params, const PyRecording& recording, double sigma_rad,
                   const InitialState& initial_state, bool estimate_initial_state,
                   bool estimate_inertia_difference, int substeps) {
    const Parameters p = ParametersFromPython(params);
    CramerRaoOptions options;
    options.estimate_initial_state = estimate_initial_state;
    options.estimate_inertia_difference = estimate_inertia_difference;
    options.substeps = substeps;
    CramerRaoBoundResult bound;
    {
      py::gil_scoped_release release;
      bound = CramerRaoBound(p, ExcitationFromRecording(recording.recording), ToState(initial_state),
                             sigma_rad, options);
    }
    py::dict deviations, relative;
    std::vector<std::string> names(kParameterNames.begin(), kParameterNames.end());
    for (int i = 0; i < 7; ++i) {
      deviations[py::str(names[i])] = bound.standard_deviations[i];
      relative[py::str(names[i])] = bound.relative_standard_deviations[i];
    }
    if (bound.inertia_difference_standard_deviation) {
      deviations["D"] = *bound.inertia_difference_standard_deviation;
      names.push_back("D");
    }
    py::dict out;
    if (bound.initial_state_standard_deviations) {
      const State4d& x = *bound.initial_state_standard_deviations;
      out["initial_state"] = py::dict(py::arg("theta") = x[0], py::arg("theta_d") = x[1],
                                      py::arg("psi") = x[2], py::arg("psi_d") = x[3]);
      for (const char* name : {"theta0", "theta_d0", "psi0", "psi_d0"}) names.push_back(name);
    }
    out["standard_deviations"] = deviations;
    out["relative_standard_deviations"] = relative;
    out["covariance"] = bound.covariance;
    out["names"] = names;
    out["reciprocal_condition_number"] = bound.reciprocal_condition_number;
    out["regular"] = bound.regular;
    return out;
  }, py::arg("params"), py::arg("recording"), py::arg("sigma"), py::kw_only(),
        py::arg("initial_state") = py::none(), py::arg("estimate_initial_state") = true,
        py::arg("estimate_inertia_difference") = false, py::arg("substeps") = 0, R"doc(
The Cramér–Rao bound (solvers/cramer_rao_bound.h) for true params on the recording's time
grid and held torques, x(t0) = initial_state (default at rest), noise 1σ = sigma (rad).
Returns {standard_deviations, relative_standard_deviations: {h, …, k4 (, D)},
covariance (numpy, over names), names, initial_state (1σ of x(t0)),
reciprocal_condition_number, regular}.)doc");

  m.def("estimators", &KnownEstimatorNames, "Registry names (estimators/registry.h)");
  m.def("parameter_names", [] {
    return std::vector<std::string>(kAllParameterNames.begin(), kAllParameterNames.end());
  }, "Every parameter name in the canonical order of the parameter table (core/parameter_table.h)");
  m.def("default_estimator", &DefaultEstimatorName, "The estimator identify uses by default");
  m.def("estimator_description", [](const std::string& name) { return std::string(EstimatorDescription(name)); },
        py::arg("name"));
  m.def("differentiators", &KnownDifferentiatorNames, "Differentiator names (core/differentiator.h)");
  m.def("paper_parameters", [] {
    return py::module_::import("json").attr("loads")(ParametersToJson(Parameters::Paper()));
  }, "The paper's gyroscope (Eq. 35) as a dict");
}

}  // namespace hosmid::python
