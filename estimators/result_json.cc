#include "estimators/result_json.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <stdexcept>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/parameters.h"
#include "estimators/output_error_details.h"

namespace hosmid {
namespace {

using nlohmann::json;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// diagnostics.outlier_samples lists at most this many indices (diagnostics.outliers
// counts them all).
constexpr std::size_t kListedOutlierSamples = 100;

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
  for (const ParameterInfo& info : kParameterTable) {
    if (info.kind != ParameterKind::kExtension) continue;
    const std::optional<double>& v = e.parameters.*info.optional;
    if (v) object["parameters"][std::string(info.name)] = Number(*v);
  }
  if (e.parameters.coulomb1 || e.parameters.coulomb2) {
    object["parameters"]["friction_velocity"] = e.parameters.friction_velocity;
  }
  if (e.standard_errors) {
    object["standard_errors"] = ParameterObject(*e.standard_errors);
    for (const auto& [name, value] : e.extension_standard_errors) object["standard_errors"][name] = Number(value);
  }
  if (e.crlb_standard_deviations) {
    object["crlb"] = ParameterObject(*e.crlb_standard_deviations);
    for (const auto& [name, value] : e.extension_crlb) object["crlb"][name] = Number(value);
  }
  if (e.initial_state) {
    const State4d& x = *e.initial_state;
    object["initial_state"] = {{"theta", x[0]}, {"theta_d", x[1]}, {"psi", x[2]}, {"psi_d", x[3]}};
  }
  return object;
}

// A number, or NaN for null; `what` names the entry in errors.
double NumberOrNull(const json& value, const std::string& what) {
  if (value.is_null()) return kNaN;
  if (!value.is_number()) throw std::invalid_argument(fmt::format("{} must be a number or null", what));
  return value.get<double>();
}

// {"h": …, …, "k4": …} with entries number or null; missing entries are unknown (NaN).
ParameterVector ParameterVectorFromObject(const json& object, const std::string& what,
                                          std::map<std::string, double>* extensions) {
  if (!object.is_object()) throw std::invalid_argument(fmt::format("result '{}' must be an object", what));
  ParameterVector v = ParameterVector::Constant(kNaN);
  for (const auto& [key, value] : object.items()) {
    const ParameterInfo* info = FindParameterInfo(key);
    if (info == nullptr) {
      throw std::invalid_argument(fmt::format(
          "unknown key '{}.{}' (known: h, Jy, Jz, k1, k2, k3, k4)", what, key));
    }
    const double number = NumberOrNull(value, fmt::format("result '{}.{}'", what, key));
    if (info->kind == ParameterKind::kCore) {
      v[info - kParameterTable.data()] = number;
    } else {
      (*extensions)[key] = number;
    }
  }
  return v;
}

json ResidualTestsObject(const ResidualDiagnostics& d) {
  auto test = [](const CorrelationTest& t) {
    return json{{"passed", t.passed}, {"worst_lag", t.worst_lag}, {"statistic", Number(t.statistic)},
                {"threshold", Number(t.threshold)}};
  };
  return {{"passed", d.passed()},
          {"theta", {{"whiteness", test(d.theta.whiteness)}, {"input_correlation", test(d.theta.input_correlation)}}},
          {"psi", {{"whiteness", test(d.psi.whiteness)}, {"input_correlation", test(d.psi.input_correlation)}}}};
}

json RecordObject(const RecordReport& r, const IdentifiedRecord& record) {
  json object = json::object();
  object["input"] = record.input.empty() ? r.input : record.input;
  object["log"] = record.data.log;
  object["rows"] = {record.first_row, record.last_row};
  object["samples"] = record.samples;
  object["sample_time_s"] = Number(record.sample_time_s);
  object["time_axis"] = json::parse(record.time_axis.ToJson());
  const State4d& x = r.initial_state;
  object["initial_state"] = {{"theta", x[0]}, {"theta_d", x[1]}, {"psi", x[2]}, {"psi_d", x[3]}};
  if (r.theta_offset || r.psi_offset) {
    object["offsets"] = {{"theta_offset", Number(r.theta_offset.value_or(0.0))},
                         {"psi_offset", Number(r.psi_offset.value_or(0.0))}};
  }
  object["residual_rms_rad"] = Number(r.residual_rms_rad);
  object["noise_sigma_rad"] = Number(r.noise_sigma_rad);
  if (r.residual_tests.available) object["residual_tests"] = ResidualTestsObject(r.residual_tests);
  object["agrees"] = r.agrees;
  object["worst_parameter"] = r.worst_parameter;
  object["worst_disagreement_std"] = Number(r.worst_disagreement_std);
  json own = EstimateObject(r.own.estimate);
  own["status"] = std::string(ToString(r.own.status));
  own["message"] = r.own.message;
  own["model"] = {{"extensions", r.own.model_extensions}, {"removed", r.own.model_removed}};
  own["noise_sigma_rad"] = Number(r.own.noise_sigma_rad);
  object["own"] = own;
  return object;
}

}  // namespace

std::string ResultToJson(const Identification& id) {
  const Summary& s = id.summary;
  static const IdentifiedRecord kNoRecord;
  const IdentifiedRecord& first = id.records.empty() ? kNoRecord : id.records.front();
  static const OutputErrorDetails kNone;
  const OutputErrorDetails* details = s.Details<OutputErrorDetails>();
  const OutputErrorDetails& d = details != nullptr ? *details : kNone;
  // The logs (a log split at its gaps is several records of one log).
  std::string input;
  for (std::size_t i = 0; i < id.records.size(); ++i) {
    const IdentifiedRecord& r = id.records[i];
    const std::string& name = r.data.log.empty() ? r.input : r.data.log;
    if (i > 0 && !r.data.log.empty() && id.records[i - 1].data.log == r.data.log) continue;
    input += (input.empty() ? "" : ", ") + name;
  }
  json result = json::object();
  result["estimator"] = id.estimator;
  result["status"] = std::string(ToString(s.status));
  result["usable"] = id.usable();
  result["message"] = s.message;
  result["input"] = input;
  result["differentiator"] = first.data.differentiator;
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
  diagnostics["differentiation_wall_time_s"] = first.differentiation_wall_time_s;
  diagnostics["samples"] = first.samples;
  diagnostics["samples_used"] = s.samples_used;
  diagnostics["valid_window"] = {first.data.valid_begin, first.data.valid_end};
  diagnostics["sample_time_s"] = first.sample_time_s;
  s.details.VisitFigures([&](std::string_view key, double value) { diagnostics[std::string(key)] = Number(value); });
  diagnostics["total_wall_time_s"] = id.total_wall_time_s;
  const std::vector<std::size_t> glitches = id.GlitchSamples();  // without the bridged samples
  diagnostics["outliers"] = glitches.size();
  json outlier_samples = json::array();
  for (std::size_t i = 0; i < glitches.size() && i < kListedOutlierSamples; ++i) {
    outlier_samples.push_back(glitches[i]);
  }
  diagnostics["outlier_samples"] = outlier_samples;
  diagnostics["zero_parameters"] = d.zero_parameters;
  diagnostics["unidentified_parameters"] = d.unidentified_parameters;
  // The standard errors' assumption and what was done where it failed.
  diagnostics["uncertainty"] = {{"method", d.uncertainty.method},
                                {"residuals_white", d.uncertainty.residuals_white},
                                {"batch_samples", d.uncertainty.batch_samples},
                                {"largest_inflation", Number(d.uncertainty.largest_inflation)},
                                {"note", d.uncertainty.note}};
  if (id.residual_tests.available) diagnostics["residual_tests"] = ResidualTestsObject(id.residual_tests);
  // The first log's time axis (each record's is in `records`), and h from a rotor.
  diagnostics["time_axis"] = json::parse(first.time_axis.ToJson());
  if (id.rotor) diagnostics["rotor"] = json::parse(id.rotor->ToJson());
  result["diagnostics"] = diagnostics;
  json stages = json::array();
  for (const auto& [stage, e] : s.stages) {
    json entry = EstimateObject(e);
    entry["name"] = stage;
    stages.push_back(entry);
  }
  result["stages"] = stages;
  result["estimator_options"] = json::parse(EstimatorOptionsToJson(id.estimator_options));
  json model = json::object();
  model["extensions"] = s.model_extensions;
  model["removed"] = s.model_removed;
  // The parameters held at given values (--fix, output_error.fixed), in table order;
  // their standard errors are null.
  json fixed = json::array();
  for (const ParameterInfo& info : kParameterTable) {
    if (id.estimator_options.output_error.fixed.count(std::string(info.name))) fixed.push_back(info.name);
  }
  model["fixed"] = fixed;
  // Multiple shooting: the segments' mean length, s (null: one shooting interval per record).
  model["segment_s"] = Number(d.segment_s);
  model["segments"] = d.segments;
  // The noise model used, and a process model's disturbance (null for output error).
  model["noise_model"] = d.noise_model;
  if (d.disturbance && d.disturbance_torque_rms) {
    model["disturbance"] = {{"q1", Number((*d.disturbance)[0])},
                            {"q2", Number((*d.disturbance)[1])},
                            {"tau1_rms", Number((*d.disturbance_torque_rms)[0])},
                            {"tau2_rms", Number((*d.disturbance_torque_rms)[1])},
                            {"innovation_scale", Number(d.innovation_scale)}};
  } else {
    model["disturbance"] = nullptr;
  }
  json candidates = json::array();
  for (const ModelCandidate& m : d.model_candidates) {
    candidates.push_back({{"structure", m.structure}, {"bic", Number(m.bic)},
                          {"residual_rms_rad", Number(m.residual_rms_rad)},
                          {"residual_to_noise_ratio", Number(m.residual_to_noise_ratio)}, {"status", m.status},
                          {"wall_time_s", m.wall_time_s}});
  }
  model["candidates"] = candidates;
  result["model"] = model;
  if (!d.records.empty()) {
    json records = json::array();
    for (std::size_t i = 0; i < d.records.size() && i < id.records.size(); ++i) {
      records.push_back(RecordObject(d.records[i], id.records[i]));
    }
    result["records"] = records;
  }
  return result.dump(2) + "\n";
}

Estimate EstimateFromResultJson(std::string_view json_text) {
  json root;
  try {
    root = json::parse(json_text);
  } catch (const json::exception& e) {  // parse_error; out_of_range: a number beyond a double
    throw std::invalid_argument(fmt::format("result JSON does not parse: {}", e.what()));
  }
  if (!root.is_object() || !root.contains("parameters")) {
    throw std::invalid_argument("result JSON must be an object with \"parameters\"");
  }
  Estimate e;
  // The one parameter-object parser (core/parameters.h): keys h … k4 and D, validated.
  e.parameters = ParametersFromJson(root.at("parameters").dump());
  if (root.contains("standard_errors") && !root.at("standard_errors").empty()) {
    e.standard_errors =
        ParameterVectorFromObject(root.at("standard_errors"), "standard_errors", &e.extension_standard_errors);
  }
  if (root.contains("crlb")) {
    e.crlb_standard_deviations = ParameterVectorFromObject(root.at("crlb"), "crlb", &e.extension_crlb);
  }
  if (root.contains("initial_state")) {
    const json& object = root.at("initial_state");
    static constexpr const char* kKeys[4] = {"theta", "theta_d", "psi", "psi_d"};
    if (!object.is_object() || object.size() != 4) {
      throw std::invalid_argument(
          "result 'initial_state' must be an object with keys theta, theta_d, psi, psi_d");
    }
    State4d x;
    for (int i = 0; i < 4; ++i) {
      if (!object.contains(kKeys[i])) {
        throw std::invalid_argument(fmt::format("result 'initial_state' lacks the key '{}'", kKeys[i]));
      }
      x[i] = NumberOrNull(object.at(kKeys[i]), fmt::format("result 'initial_state.{}'", kKeys[i]));
    }
    e.initial_state = x;
  }
  return e;
}

}  // namespace hosmid
