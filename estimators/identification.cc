#include "estimators/identification.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "core/parameters.h"
#include "core/model_structure.h"
#include "estimators/output_error.h"
#include "estimators/output_error_details.h"

namespace hosmid {

std::string Identification::FailureMessage() const {
  const std::string input = records.empty() ? std::string("identify") : records.front().input;
  std::string why = summary.message;
  std::string invalid;
  if (Usable(summary.status) && !summary.estimate.parameters.IsValid(&invalid)) {
    why = summary.message.empty() ? "unusable parameters: " + invalid
                                  : fmt::format("{}; unusable parameters: {}", summary.message, invalid);
  }
  return fmt::format("{}: {} {}: {}", input, estimator, ToString(summary.status), why);
}

std::vector<std::size_t> Identification::GlitchSamples() const {
  const OutputErrorDetails* details = summary.Details<OutputErrorDetails>();
  if (details == nullptr) return {};
  const std::vector<unsigned char>* inserted = records.empty() ? nullptr : &records.front().inserted;
  std::vector<std::size_t> out;
  for (std::size_t k : details->outlier_samples) {
    if (inserted == nullptr || k >= inserted->size() || (*inserted)[k] == 0) out.push_back(k);
  }
  return out;
}

namespace {

// The parameter table of the report: every parameter of the estimate in the parameter
// table's order — the value, then its standard error, "fixed" (held at a given value),
// "no springs" (k1, k3 of a structure without springs) or "—" (not known) — and a
// line naming those indistinguishable from zero. D is listed without its error, as the
// seven's table has always been.
std::string ParameterLines(const Summary& s, const std::map<std::string, double>& fixed) {
  const OutputErrorDetails* details = s.Details<OutputErrorDetails>();
  const std::vector<std::string> none;
  const std::vector<std::string>& zero = details != nullptr ? details->zero_parameters : none;
  const bool springs_removed = !s.model_removed.empty();
  std::string out = fmt::format("  {:<4} {:>15} {:>13}\n", "", "estimate", "std. error");
  for (std::size_t row = 0; row < kParameterTable.size(); ++row) {
    const ParameterInfo& info = kParameterTable[row];
    const std::string name(info.name);
    const std::optional<double> value = FindParameter(s.estimate.parameters, name);
    if (!value) continue;
    std::string se;
    if (fixed.count(name)) {
      se = "fixed";
    } else if (details != nullptr && std::ranges::find(details->unidentified_parameters, name) !=
                                         details->unidentified_parameters.end()) {
      se = "held";  // (listed below the table)
    } else if (springs_removed && (name == "k1" || name == "k3")) {
      se = "no springs";
    } else if (info.kind == ParameterKind::kCore && s.estimate.standard_errors) {
      se = fmt::format("± {:.3e}", (*s.estimate.standard_errors)[static_cast<Eigen::Index>(row)]);
    } else if (info.kind == ParameterKind::kExtension && s.estimate.extension_standard_errors.count(name)) {
      se = fmt::format("± {:.3e}", s.estimate.extension_standard_errors.at(name));
    } else if (info.kind == ParameterKind::kInertiaDifference) {
      out += fmt::format("  {:<4} {:>15.8e}\n", name, *value);
      continue;
    } else if (info.kind == ParameterKind::kCore || !s.estimate.standard_errors) {
      se = "—";  // (no standard error at all: every fitted parameter's is unknown)
    } else {
      continue;  // an extension parameter without a standard error: not fitted here
    }
    out += fmt::format("  {:<4} {:>15.8e} {:>13}\n", name, *value, se);
  }
  if (!zero.empty()) {
    out += fmt::format("  {}: indistinguishable from zero (within {} standard errors)\n", fmt::join(zero, ", "),
                       kZeroStandardErrors);
  }
  if (details != nullptr && !details->unidentified_parameters.empty()) {
    out += fmt::format("  {}: not identified by these data (no sensitivity: a limit above every command, a lag at "
                       "0; or collinear with others); the standard errors hold it where the fit ended\n",
                       fmt::join(details->unidentified_parameters, ", "));
  }
  return out;
}

}  // namespace

std::string Identification::Report() const {
  const Summary& s = summary;
  std::string out;
  const IdentifiedRecord& first = records.front();
  out += fmt::format("{}: {} ({} iterations, {:.3f} s) on {} ({} samples, valid {}..{})\n", estimator,
                     ToString(s.status), s.iterations, s.wall_time_s, first.input, first.samples,
                     first.data.valid_begin, first.data.valid_end);
  // The time axes of the logs, where they were other than uniform in one piece.
  for (std::size_t i = 0; i < records.size(); ++i) {
    const IdentifiedRecord& r = records[i];
    if (r.time_axis.Remarkable() && (i == 0 || records[i - 1].data.log != r.data.log)) {
      out += fmt::format("  time axis{}: {}\n", records.size() > 1 ? " of " + r.data.log : std::string(),
                         r.time_axis.Describe());
      for (const std::string& note : r.time_axis.notes) out += "    " + note + "\n";
    }
  }
  if (rotor) out += "  rotor: " + rotor->Describe() + "\n";
  if (s.status == StatusCode::kInsufficientData) {
    // No table presented as a result: the reason alone.
    out += "  no usable estimate: " + s.message + "\n";
    return out;
  }
  out += ParameterLines(s, estimator_options.output_error.fixed);
  // The model line and the glitches of a strategy that selects a structure (its details).
  static const OutputErrorDetails kNone;
  const OutputErrorDetails* details = s.Details<OutputErrorDetails>();
  const OutputErrorDetails& d = details != nullptr ? *details : kNone;
  if (details != nullptr) {
    std::vector<std::string> groups = s.model_extensions;
    if (!s.model_removed.empty()) groups.emplace_back(kNoSprings);
    const std::string structure = groups.empty() ? std::string("nominal") : fmt::format("{}", fmt::join(groups, "+"));
    const bool given = estimator_options.output_error.model != "auto";
    out += !d.records.empty()
               ? fmt::format("  model: {} ({})\n", structure,
                             given ? "given" : "the records' own choices combined")
           : d.model_candidates.empty()
               ? fmt::format("  model: {} (given)\n", structure)
               : fmt::format("  model: {} ({} candidate{} tried)\n", structure, d.model_candidates.size(),
                             d.model_candidates.size() == 1 ? "" : "s");
    if (d.uncertainty.method == "sandwich") {
      out += fmt::format("  uncertainty: the residuals are not white; standard errors from the sandwich (batches of "
                         "{} samples), up to {:.3g} × the Gauss–Newton ones\n",
                         d.uncertainty.batch_samples, d.uncertainty.largest_inflation);
      if (!d.uncertainty.note.empty()) out += "  uncertainty: " + d.uncertainty.note + "\n";
    } else if (!d.uncertainty.note.empty()) {
      out += "  uncertainty: " + d.uncertainty.note + "\n";
    }
    if (d.disturbance_torque_rms) {
      out += fmt::format("  noise model: process (one-step prediction errors; unmeasured torque disturbance RMS "
                         "{:.3g} / {:.3g} N·m on tau1 / tau2)\n",
                         (*d.disturbance_torque_rms)[0], (*d.disturbance_torque_rms)[1]);
    }
    if (d.segments > static_cast<int>(std::max<std::size_t>(1, d.records.size()))) {
      out += fmt::format("  multiple shooting: {} segments of {:.3g} s, each its own initial state\n", d.segments,
                         d.segment_s);
    }
  }
  const std::vector<std::size_t> glitches = GlitchSamples();
  if (!glitches.empty() || first.glitches.too_many) {
    out += fmt::format("  glitches: {} sample{} left out{}\n", glitches.size(), glitches.size() == 1 ? "" : "s",
                       first.glitches.too_many ? " (screen skipped on a channel: too many candidates)" : "");
  }
  if (d.records.empty()) {
    out += "  " + residual_tests.Line() + "\n";
  } else {
    out += fmt::format("  joint fit of {} records (each its own initial state{}):\n", d.records.size(),
                       s.model_extensions.end() != std::find(s.model_extensions.begin(), s.model_extensions.end(), "offsets")
                           ? " and offsets" : "");
    for (std::size_t i = 0; i < d.records.size(); ++i) {
      const RecordReport& j = d.records[i];
      const IdentifiedRecord& r = records[i];
      out += fmt::format("    {}: {} samples at {:.6g} Hz, residual {:.3g} rad (noise {:.3g}); own fit {} ({:.1f} std "
                         "from the joint on {})\n      {}\n",
                         j.input, r.samples, 1.0 / r.sample_time_s, j.residual_rms_rad, j.noise_sigma_rad,
                         j.agrees ? "agrees" : "DISAGREES", j.worst_disagreement_std, j.worst_parameter,
                         j.residual_tests.Line());
    }
  }
  if (!s.message.empty()) out += "  note: " + s.message + "\n";
  return out;
}

}  // namespace hosmid
