#include "estimators/identification.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "core/parameters.h"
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

std::string Identification::Report() const {
  const Summary& s = summary;
  std::string out;
  const IdentifiedRecord& first = records.front();
  out += fmt::format("{}: {} ({} iterations, {:.3f} s) on {} ({} samples, valid {}..{})\n", estimator,
                     ToString(s.status), s.iterations, s.wall_time_s, first.input, first.samples,
                     first.data.valid_begin, first.data.valid_end);
  out += fmt::format("  {:<4} {:>15} {:>13}\n", "", "estimate", "std. error");
  const ParameterVector v = ToVector(s.estimate.parameters);
  for (int i = 0; i < 7; ++i) {
    const std::string se = s.estimate.standard_errors
                               ? fmt::format("± {:.3e}", (*s.estimate.standard_errors)[i])
                               : std::string("—");
    out += fmt::format("  {:<4} {:>15.8e} {:>13}\n", kParameterNames[i], v[i], se);
  }
  if (s.estimate.parameters.D) out += fmt::format("  {:<4} {:>15.8e}\n", "D", *s.estimate.parameters.D);
  // The extension parameters with a standard error, in the parameter table's order.
  for (const ParameterInfo& info : kParameterTable) {
    const auto se = s.estimate.extension_standard_errors.find(std::string(info.name));
    if (info.kind == ParameterKind::kCore || se == s.estimate.extension_standard_errors.end()) continue;
    out += fmt::format("  {:<4} {:>15.8e} {:>13}\n", info.name,
                       FindParameter(s.estimate.parameters, info.name).value_or(std::nan("")),
                       fmt::format("± {:.3e}", se->second));
  }
  // The model line and the glitches of a strategy that selects a structure (its details).
  static const OutputErrorDetails kNone;
  const OutputErrorDetails* details = s.Details<OutputErrorDetails>();
  const OutputErrorDetails& d = details != nullptr ? *details : kNone;
  if (details != nullptr) {
    const std::string structure = s.model_extensions.empty() ? std::string("nominal")
                                                             : fmt::format("{}", fmt::join(s.model_extensions, "+"));
    const bool given = estimator_options.output_error.model != "auto";
    out += !d.records.empty()
               ? fmt::format("  model: {} ({})\n", structure,
                             given ? "given" : "the records' own choices combined")
           : d.model_candidates.empty()
               ? fmt::format("  model: {} (given)\n", structure)
               : fmt::format("  model: {} ({} candidate{} tried)\n", structure, d.model_candidates.size(),
                             d.model_candidates.size() == 1 ? "" : "s");
  }
  if (!d.outlier_samples.empty() || first.glitches.too_many) {
    out += fmt::format("  glitches: {} sample{} left out{}\n", d.outlier_samples.size(),
                       d.outlier_samples.size() == 1 ? "" : "s",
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
