#include "estimators/identify.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "core/model_structure.h"
#include "core/parameters.h"
#include "estimators/equation_error_data.h"
#include "estimators/multi_record.h"
#include "estimators/output_error.h"
#include "estimators/parameter_constraints.h"
#include "estimators/registry.h"
#include "estimators/residual_diagnostics.h"

namespace hosmid {
namespace {

double SecondsSince(std::chrono::steady_clock::time_point begin) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
}

// The torques must move the gimbals: with both identically zero no parameter scale can
// be identified (docs/conventions.md §5, "torques that do not excite the system").
void CheckTorquesExcite(const std::string& input, const Recording& recording) {
  for (std::size_t k = 0; k < recording.size(); ++k) {
    if (recording.tau1[k] != 0.0 || recording.tau2[k] != 0.0) return;
  }
  throw std::invalid_argument(
      fmt::format("{}torques do not excite the system: tau1 and tau2 are zero in every row "
                  "(rows 1 to {})",
                  input.empty() ? "" : input + ": ", recording.size()));
}

// Checks, screens and differentiates one record. Glitches are screened before
// differentiating (they wreck HOSM accelerations) and left out of the output-error fit.
IdentifiedRecord PrepareRecord(const Recording& recording, const std::string& input,
                               const DifferentiatorOptions& differentiator) {
  recording.Validate();
  if (recording.size() < kMinEquationErrorSamples) {
    throw std::invalid_argument(fmt::format("{}: too few samples: {} rows (at least {} needed)", input,
                                            recording.size(), kMinEquationErrorSamples));
  }
  CheckTorquesExcite(input, recording);
  IdentifiedRecord r;
  r.input = input;
  r.samples = recording.size();
  r.sample_time_s = recording.sample_time_s();
  const auto begin = std::chrono::steady_clock::now();
  r.data = DifferentiateScreened(recording, differentiator, &r.glitches);
  r.differentiation_wall_time_s = SecondsSince(begin);
  if (r.data.valid_size() < kMinEquationErrorSamples) {
    throw std::invalid_argument(fmt::format(
        "{}: too few samples: the differentiator converged on {} of {} rows (at least {} "
        "needed; use a longer record or a smaller --skip)",
        input, r.data.valid_size(), recording.size(), kMinEquationErrorSamples));
  }
  return r;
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
  for (const auto& [name, se] : s.estimate.extension_standard_errors) {
    out += fmt::format("  {:<4} {:>15.8e} {:>13}\n", name,
                       FindParameter(s.estimate.parameters, name).value_or(std::nan("")),
                       fmt::format("± {:.3e}", se));
  }
  if (estimator == "output-error") {
    const std::string structure = s.model_extensions.empty() ? std::string("nominal")
                                                             : fmt::format("{}", fmt::join(s.model_extensions, "+"));
    const bool given = context.estimator_options.output_error.model != "auto";
    out += !context.records.empty()
               ? fmt::format("  model: {} ({})\n", structure,
                             given ? "given" : "the records' own choices combined")
           : s.model_candidates.empty()
               ? fmt::format("  model: {} (given)\n", structure)
               : fmt::format("  model: {} ({} candidate{} tried)\n", structure, s.model_candidates.size(),
                             s.model_candidates.size() == 1 ? "" : "s");
  }
  if (!s.outlier_samples.empty() || first.glitches.too_many) {
    out += fmt::format("  glitches: {} sample{} left out{}\n", s.outlier_samples.size(),
                       s.outlier_samples.size() == 1 ? "" : "s",
                       first.glitches.too_many ? " (screen skipped on a channel: too many candidates)" : "");
  }
  if (context.records.empty()) {
    out += "  " + context.residual_tests.Line() + "\n";
  } else {
    out += fmt::format("  joint fit of {} records (each its own initial state{}):\n", context.records.size(),
                       s.model_extensions.end() != std::find(s.model_extensions.begin(), s.model_extensions.end(), "offsets")
                           ? " and offsets" : "");
    for (const ResultContext::Record& r : context.records) {
      const JointRecordReport& j = r.report;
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

Identification Identify(std::span<const Recording> records, std::span<const std::string> names,
                        const IdentifyOptions& options) {
  const auto begin = std::chrono::steady_clock::now();
  if (records.empty()) throw std::invalid_argument("identify: no recording given");
  if (!names.empty() && names.size() != records.size()) {
    throw std::invalid_argument(
        fmt::format("identify: {} names for {} recordings", names.size(), records.size()));
  }
  // Options and the estimator first: a bad name or config fails before any work.
  Identification out;
  out.estimator = options.estimator.empty() ? DefaultEstimatorName() : options.estimator;
  const std::unique_ptr<Estimator> estimator = MakeEstimator(out.estimator, options.estimator_options);
  options.differentiator.Validate();

  for (std::size_t i = 0; i < records.size(); ++i) {
    const std::string input = names.empty() ? fmt::format("record {}", i + 1) : names[i];
    out.records.push_back(PrepareRecord(records[i], input, options.differentiator));
  }
  const IdentifiedRecord& first = out.records.front();
  ResultContext& context = out.context;
  if (records.size() > 1) {
    // Several records of one gyroscope: one joint output-error fit.
    if (out.estimator != "output-error") {
      throw std::invalid_argument(fmt::format(
          "several records are fitted together by the output-error estimator only, not '{}'", out.estimator));
    }
    std::vector<DifferentiatedDataset> datasets;
    std::vector<std::string> inputs;
    for (const IdentifiedRecord& r : out.records) {
      datasets.push_back(r.data);
      inputs.push_back(r.input);
    }
    JointEstimate joint = EstimateJointly(datasets, inputs, options.estimator_options);
    out.summary = std::move(joint.summary);
    for (std::size_t i = 0; i < joint.records.size(); ++i) {
      context.records.push_back({std::move(joint.records[i]), out.records[i].samples, out.records[i].sample_time_s});
    }
  } else {
    out.summary = estimator->Estimate(first.data);
  }

  context.estimator = out.estimator;
  context.input = first.input;
  for (std::size_t i = 1; i < out.records.size(); ++i) context.input += ", " + out.records[i].input;
  context.differentiator = first.data.differentiator;
  context.samples = first.samples;
  context.valid_begin = first.data.valid_begin;
  context.valid_end = first.data.valid_end;
  context.sample_time_s = first.sample_time_s;
  context.differentiation_wall_time_s = first.differentiation_wall_time_s;
  context.estimator_options = options.estimator_options;
  if (out.usable()) {
    context.residual_tests = context.records.empty() ? DiagnoseResiduals(first.data, out.summary.estimate)
                                                     : context.records.front().report.residual_tests;
  }
  context.total_wall_time_s = SecondsSince(begin);
  return out;
}

}  // namespace hosmid
