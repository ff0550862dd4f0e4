#include "estimators/validation.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <Eigen/QR>
#include <nlohmann/json.hpp>

#include "core/model_structure.h"
#include "core/outlier_screening.h"
#include "core/savitzky_golay.h"
#include "solvers/fit_coordinates.h"
#include "solvers/fit_segments.h"
#include "solvers/output_error_fit.h"

namespace hosmid {
namespace {

using json = nlohmann::ordered_json;

// Number of tests the verdict combines: whiteness of θ and ψ, and the cross-correlation
// of each with τ1 and τ2.
constexpr int kVerdictTests = 6;
// Samples of the quadratic through the first samples that starts the initial-state fit.
constexpr std::size_t kStartWindowSamples = 32;

// The physical parameters of p held in the initial-state fit: all but the offsets.
std::vector<std::string> HeldParameters(const Parameters& p) {
  std::vector<std::string> held(kParameterNames.begin(), kParameterNames.end());
  if (p.D) held.emplace_back("D");
  for (std::string_view name : StructureOf(p).ParameterNames()) {
    if (name != "theta_offset" && name != "psi_offset") held.emplace_back(name);
  }
  return held;
}

ChannelValidation ChannelFigures(const std::vector<double>& y, const std::vector<double>& y_hat,
                                 const std::vector<unsigned char>& excluded, const std::vector<double>& screened) {
  ChannelValidation c;
  double mean = 0.0;
  std::size_t n = 0;
  for (std::size_t k = 0; k < y.size(); ++k) {
    if (excluded[k] != 0) continue;
    mean += y[k];
    ++n;
  }
  mean /= static_cast<double>(std::max<std::size_t>(n, 1));
  double error = 0.0, spread = 0.0;
  for (std::size_t k = 0; k < y.size(); ++k) {
    if (excluded[k] != 0) continue;
    error += (y[k] - y_hat[k]) * (y[k] - y_hat[k]);
    spread += (y[k] - mean) * (y[k] - mean);
  }
  c.fit_percent = spread > 0.0 ? 100.0 * (1.0 - std::sqrt(error / spread)) : std::nan("");
  c.residual_rms_rad = std::sqrt(error / static_cast<double>(std::max<std::size_t>(n, 1)));
  c.noise_sigma_rad = AngleNoiseSigma(screened);
  return c;
}

// "whiteness failed on psi (5.2 > 3.9 at lag 3)", … for the tests that failed.
std::vector<std::string> FailedTests(const ResidualDiagnostics& d) {
  std::vector<std::string> failed;
  const std::pair<const char*, const ChannelResidualTests*> channels[2] = {{"theta", &d.theta}, {"psi", &d.psi}};
  for (const auto& [name, c] : channels) {
    if (!c->whiteness.passed) {
      failed.push_back(fmt::format("whiteness of {} ({:.1f} > {:.1f} at lag {})", name, c->whiteness.statistic,
                                   c->whiteness.threshold, c->whiteness.worst_lag));
    }
  }
  for (const auto& [name, c] : channels) {
    if (!c->input_correlation.passed) {
      failed.push_back(fmt::format("input correlation of {} with {} ({:.1f} > {:.1f} at lag {})", name, c->input,
                                   c->input_correlation.statistic, c->input_correlation.threshold,
                                   c->input_correlation.worst_lag));
    }
  }
  return failed;
}

// The fit of the states (and the offsets, when the model has them) with the physical
// parameters held.
OutputErrorFitOptions StateFitOptions(const Parameters& model, const ValidationOptions& options) {
  OutputErrorFitOptions fit;
  fit.substeps = options.substeps;
  fit.estimate_inertia_difference = model.D.has_value();
  fit.extensions = StructureOf(model);
  fit.fixed = HeldParameters(model);
  fit.compute_uncertainty = false;
  return fit;
}

// Validation with a horizon: the record cut into windows of about horizon_s; each
// window's x(t_begin) fitted to its own first kHorizonStateFraction (at least
// kStateFromAnglesSamples samples; started from StateFromAngles), all windows in one fit
// sharing the model (its offsets fitted when it has them). False with the status set
// when the fit fails.
bool FitWindowStates(const Parameters& model, const OutputErrorData& data, const ValidationOptions& options,
                     Validation* v) {
  FitRecord whole;
  whole.data = &data;
  const double motion = MotionAmplitude(whole);
  std::vector<FitRecord> heads;
  for (const auto& [begin, end] : SegmentBounds(whole, options.horizon_s)) {
    FitRecord head = whole;
    head.begin = begin;
    const auto quarter = static_cast<std::size_t>(std::ceil(kHorizonStateFraction * static_cast<double>(end - begin)));
    head.end = std::min(end, begin + std::max(quarter, kStateFromAnglesSamples));
    head.start_state = StateFromAngles(data, begin, end, model.theta_offset.value_or(0.0), model.psi_offset.value_or(0.0));
    head.motion_scale_rad = motion;
    heads.push_back(head);
  }
  const OutputErrorFitResult r = FitOutputError(heads, model, StateFitOptions(model, options));
  if (!r.status.usable()) {
    v->status = Status(StatusCode::kFailure, "the windows' state fit failed: " + r.status.message);
    v->message = v->status.message;
    return false;
  }
  v->parameters = r.parameters;
  v->initial_state = r.records.front().initial_state;
  v->window_starts.clear();
  for (std::size_t i = 1; i < heads.size(); ++i) v->window_starts.push_back({heads[i].begin, r.records[i].initial_state});
  v->windows = static_cast<int>(heads.size());
  return true;
}

}  // namespace

bool ValidationOptions::IsValid(std::string* why) const {
  auto fail = [why](const std::string& m) {
    if (why != nullptr) *why = m;
    return false;
  };
  if (!(significance > 0.0 && significance < 1.0)) {
    return fail(fmt::format("significance must be in (0, 1), got {}", significance));
  }
  if (max_lag < 1) return fail(fmt::format("max_lag must be >= 1, got {}", max_lag));
  if (!(horizon_s >= 0.0 && std::isfinite(horizon_s))) {
    return fail(fmt::format("horizon must be finite and >= 0 s (0 = the whole record), got {}", horizon_s));
  }
  if (horizon_s > 0.0 && !fit_initial_state) return fail("a horizon needs the windows' states fitted");
  if (!segment_starts.empty() && fit_initial_state) return fail("segment starts are simulated from, not fitted");
  for (std::size_t i = 0; i < segment_starts.size(); ++i) {
    if (segment_starts[i].begin == 0 || (i > 0 && segment_starts[i].begin <= segment_starts[i - 1].begin)) {
      return fail("segment starts must begin after sample 0, in increasing order");
    }
    if (!segment_starts[i].state.allFinite()) return fail("a segment's initial state is not finite");
  }
  if (substeps < 0 || substeps > kMaxOutputErrorSubsteps) {
    return fail(fmt::format("substeps must be in [0, {}], got {}", kMaxOutputErrorSubsteps, substeps));
  }
  return true;
}

Validation ValidateModel(const Parameters& model, const std::optional<State4d>& initial_state,
                         const Recording& record, const ValidationOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument("validation options: " + why);
  if (!model.IsValid(&why)) throw std::invalid_argument("validation model: " + why);
  record.Validate();
  if (record.size() < kMinOutputErrorSamples + static_cast<std::size_t>(options.max_lag)) {
    throw std::invalid_argument(fmt::format("too few samples to validate: {} rows (at least {} needed)",
                                            record.size(), kMinOutputErrorSamples + options.max_lag));
  }
  if (!options.fit_initial_state && !initial_state) {
    throw std::invalid_argument("validation without an initial-state fit needs the initial state");
  }
  if (initial_state && !initial_state->allFinite()) throw std::invalid_argument("validation: initial state is not finite");

  Validation v;
  v.horizon_s = options.horizon_s;
  v.significance = options.significance;
  v.max_lag = options.max_lag;
  v.parameters = model;
  // Glitches are left out (the screen of identify, core/outlier_screening.h).
  Recording screened = record;
  const OutlierReport glitches = ScreenRecording(&screened);
  OutputErrorData data = OutputErrorDataOf(record);
  data.excluded.assign(record.size(), 0);
  for (std::size_t k : glitches.samples) data.excluded[k] = 1;
  v.excluded_samples = glitches.samples.size();

  // x(t_0) from the quadratic through the first samples of each angle (only a start: the
  // fit is nearly linear in x(t_0)).
  v.initial_state = initial_state.value_or(StateFromAngles(data, 0, data.size(), model.theta_offset.value_or(0.0),
                                                           model.psi_offset.value_or(0.0), kStartWindowSamples));
  if (options.horizon_s > 0.0) {
    if (!FitWindowStates(model, data, options, &v)) return v;
  } else if (options.fit_initial_state) {
    OutputErrorFitOptions fit = StateFitOptions(model, options);
    const OutputErrorFitResult r = FitOutputError(data, model, v.initial_state, fit);
    if (!r.status.usable()) {
      v.status = Status(StatusCode::kFailure, "the initial-state fit failed: " + r.status.message);
      v.message = v.status.message;
      return v;
    }
    v.initial_state = r.initial_state;
    v.parameters = r.parameters;
  } else if (!options.segment_starts.empty()) {
    if (options.segment_starts.back().begin >= record.size()) {
      throw std::invalid_argument("validation: a segment starts after the record's last sample");
    }
    v.window_starts = options.segment_starts;
    v.windows = static_cast<int>(v.window_starts.size()) + 1;
  }

  const std::vector<double> residuals =
      OutputErrorResiduals(data, v.parameters, v.initial_state, options.substeps, v.window_starts);
  if (residuals.empty()) {
    v.status = Status(StatusCode::kFailure, "the model diverges under the record's torques");
    v.message = v.status.message;
    return v;
  }
  const std::size_t n = record.size();
  v.t = record.t;
  v.theta_measured = record.theta;
  v.psi_measured = record.psi;
  v.excluded = data.excluded;
  v.theta_simulated.resize(n);
  v.psi_simulated.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    v.theta_simulated[k] = record.theta[k] + residuals[2 * k];
    v.psi_simulated[k] = record.psi[k] + residuals[2 * k + 1];
  }
  v.theta = ChannelFigures(v.theta_measured, v.theta_simulated, v.excluded, screened.theta);
  v.psi = ChannelFigures(v.psi_measured, v.psi_simulated, v.excluded, screened.psi);
  ResidualTestOptions tests;
  tests.max_lag = options.max_lag;
  tests.significance = options.significance / kVerdictTests;
  std::vector<double> measured(2 * n);
  for (std::size_t k = 0; k < n; ++k) {
    measured[2 * k] = record.theta[k];
    measured[2 * k + 1] = record.psi[k];
  }
  v.tests = TestResiduals(residuals, data.torque, data.excluded, tests, measured);
  v.status = Status(StatusCode::kSuccess, "");
  const std::vector<std::string> failed = FailedTests(v.tests);
  v.consistent = failed.empty();
  v.message = v.consistent
                  ? fmt::format("residuals white and uncorrelated with the torques (overall level {:g} %); fit "
                                "theta {:.3f} %, psi {:.3f} %",
                                100.0 * options.significance, v.theta.fit_percent, v.psi.fit_percent)
                  : fmt::format("failed: {}", fmt::join(failed, "; "));
  return v;
}

std::string ValidationToJson(const Validation& v, const std::string& input, const std::string& params) {
  auto number = [](double x) { return std::isfinite(x) ? json(x) : json(nullptr); };
  json root;
  root["verdict"] = v.verdict();
  root["message"] = v.message;
  root["input"] = input;
  root["params"] = params;
  auto channel = [&](const ChannelValidation& c) {
    json o;
    o["fit_percent"] = number(c.fit_percent);
    o["residual_rms_rad"] = number(c.residual_rms_rad);
    o["noise_sigma_rad"] = number(c.noise_sigma_rad);
    return o;
  };
  root["channels"]["theta"] = channel(v.theta);
  root["channels"]["psi"] = channel(v.psi);
  if (v.tests.available) {
    // Each test over both channels: passed when both pass; the worse channel's figures
    // (statistic over its threshold).
    auto worse = [&](auto pick, const char* key) {
      const CorrelationTest& a = pick(v.tests.theta);
      const CorrelationTest& b = pick(v.tests.psi);
      const bool theta_worse = a.statistic / a.threshold >= b.statistic / b.threshold;
      const CorrelationTest& w = theta_worse ? a : b;
      json o;
      o["passed"] = a.passed && b.passed;
      o["worst_lag"] = w.worst_lag;
      o["statistic"] = number(w.statistic);
      o["threshold"] = number(w.threshold);
      o["channel"] = theta_worse ? "theta" : "psi";
      if (std::string(key) == "input_correlation") o["input"] = theta_worse ? v.tests.theta.input : v.tests.psi.input;
      return o;
    };
    root["tests"]["whiteness"] = worse([](const ChannelResidualTests& c) -> const CorrelationTest& { return c.whiteness; },
                                       "whiteness");
    root["tests"]["input_correlation"] = worse(
        [](const ChannelResidualTests& c) -> const CorrelationTest& { return c.input_correlation; },
        "input_correlation");
  } else {
    root["tests"] = json::object();
  }
  root["status"] = std::string(ToString(v.status.code));
  static constexpr const char* kStateKeys[4] = {"theta", "theta_d", "psi", "psi_d"};
  for (int i = 0; i < 4; ++i) root["initial_state"][kStateKeys[i]] = number(v.initial_state[i]);
  if (v.parameters.theta_offset || v.parameters.psi_offset) {
    root["offsets"]["theta_offset"] = number(v.parameters.theta_offset.value_or(0.0));
    root["offsets"]["psi_offset"] = number(v.parameters.psi_offset.value_or(0.0));
  }
  root["model"]["extensions"] = StructureOf(v.parameters).Names();
  // Validation with a horizon: the windows' length and count (null, 1: the whole record).
  root["horizon_s"] = v.horizon_s > 0.0 ? json(v.horizon_s) : json(nullptr);
  root["windows"] = v.windows;
  root["samples"] = v.t.size();
  root["excluded_samples"] = v.excluded_samples;
  root["significance"] = v.significance;
  root["max_lag"] = v.max_lag;
  return root.dump(2) + "\n";
}

}  // namespace hosmid
