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
#include "core/time_axis.h"
#include "estimators/equation_error_data.h"
#include "estimators/output_error_details.h"
#include "estimators/output_error.h"
#include "estimators/parameter_constraints.h"
#include "estimators/registry.h"
#include "estimators/residual_diagnostics.h"
#include "estimators/result_json.h"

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

// Checks, screens and differentiates one record (a piece of a log, core/time_axis.h).
// Glitches are screened before differentiating (they wreck HOSM accelerations) and, with
// the samples inserted where the log missed some, left out of the output-error fit.
IdentifiedRecord PrepareRecord(const RecordPiece& piece, const DifferentiatorOptions& differentiator) {
  const Recording& recording = piece.recording;
  const std::string& input = piece.name;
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
  r.data.log = piece.log;
  r.time_axis = piece.time_axis;
  r.first_row = piece.first_row;
  r.last_row = piece.last_row;
  r.inserted = piece.inserted;
  if (!piece.inserted.empty()) {
    if (r.data.excluded.empty()) r.data.excluded.assign(r.data.size(), 0);
    for (std::size_t k = 0; k < piece.inserted.size(); ++k) r.data.excluded[k] |= piece.inserted[k];
  }
  if (r.data.valid_size() < kMinEquationErrorSamples) {
    throw std::invalid_argument(fmt::format(
        "{}: too few samples: the differentiator converged on {} of {} rows (at least {} "
        "needed; use a longer record or a smaller --skip)",
        input, r.data.valid_size(), recording.size(), kMinEquationErrorSamples));
  }
  return r;
}

// The request resolved: the estimator's name, the options it runs with (the model flags
// added to output_error's), identify's differentiator after the gives-way rule. Throws
// std::invalid_argument naming the first problem.
struct ResolvedRequest {
  std::string estimator;
  EstimatorOptions options;
  DifferentiatorOptions differentiator;
};

ResolvedRequest Resolve(const IdentifyRequest& request) {
  ResolvedRequest out;
  out.estimator = request.estimator.empty() ? DefaultEstimatorName() : request.estimator;
  out.options = request.estimator_options;
  OutputErrorEstimator::Options& o = out.options.output_error;
  if (!request.model.empty()) {
    if (request.model != "auto") ModelStructure::Parse(request.model);  // throws naming the group
    o.model = request.model;
  }
  if (!request.segments.empty()) {
    ParseSegments(request.segments);  // throws naming the value
    o.segments = request.segments;
  }
  if (!request.noise_model.empty()) {
    ParseNoiseModel(request.noise_model);  // throws naming the value
    o.noise_model = request.noise_model;
  }
  if (request.friction_velocity != 0.0) o.friction_velocity = request.friction_velocity;
  if (!(o.friction_velocity >= 0.0) || !std::isfinite(o.friction_velocity)) {
    throw std::invalid_argument(fmt::format("output_error.friction_velocity {} rad/s: must be positive and finite (0: "
                                            "the start's own)",
                                            o.friction_velocity));
  }
  for (const auto& [name, value] : request.fixed) o.fixed[name] = value;
  for (const auto& [name, range] : request.bounds) o.fit.bounds[name] = range;
  out.differentiator = WithExplicitDifferentiatorChoice(request.differentiator, request.differentiator_named,
                                                        request.differentiator_mode_given);
  out.differentiator.Validate();
  return out;
}

}  // namespace

bool IdentifyRequest::IsValid(std::string* why) const {
  try {
    const Identifier identifier(*this);
    return true;
  } catch (const std::invalid_argument& e) {
    if (why != nullptr) *why = e.what();
    return false;
  }
}

Identifier::Identifier(const IdentifyRequest& request) {
  ResolvedRequest r = Resolve(request);
  estimator_name_ = std::move(r.estimator);
  options_ = std::move(r.options);
  differentiator_ = std::move(r.differentiator);
  estimator_ = MakeEstimator(estimator_name_, options_);  // throws on an unknown name or invalid options
  const OutputErrorEstimator::Options& o = options_.output_error;
  if (!estimator_->traits().holds_fixed && (!o.fixed.empty() || !o.fit.bounds.empty())) {
    throw std::invalid_argument(fmt::format(
        "{} solves for every parameter: fixed and bounded parameters (--fix, --bound, --rotor-inertia, "
        "the config's output_error.fixed and .bounds) apply to an estimator that holds them (output-error)",
        estimator_name_));
  }
}

Identifier::~Identifier() = default;

std::string Identification::ToJson() const { return ResultToJson(*this); }

Identification Identifier::Run(std::span<const Recording> recordings, std::span<const std::string> names) const {
  const auto begin = std::chrono::steady_clock::now();
  if (recordings.empty()) throw std::invalid_argument("identify: no recording given");
  if (!names.empty() && names.size() != recordings.size()) {
    throw std::invalid_argument(
        fmt::format("identify: {} names for {} recordings", names.size(), recordings.size()));
  }
  Identification out;
  out.estimator = estimator_name_;
  out.estimator_options = options_;
  for (std::size_t i = 0; i < recordings.size(); ++i) {
    const std::string input = names.empty() ? fmt::format("record {}", i + 1) : names[i];
    // The log's time axis: rounded stamps on their grid, missed samples bridged, split at its gaps.
    for (const RecordPiece& piece : PiecesOfLog(recordings[i], input)) {
      out.records.push_back(PrepareRecord(piece, differentiator_));
    }
  }
  // The estimator takes the records as one span: lent to it, then given back.
  std::vector<DifferentiatedDataset> datasets;
  for (IdentifiedRecord& r : out.records) datasets.push_back(std::move(r.data));
  out.summary = estimator_->Estimate(datasets);
  for (std::size_t i = 0; i < datasets.size(); ++i) out.records[i].data = std::move(datasets[i]);
  if (out.usable()) {
    const OutputErrorDetails* details = out.summary.Details<OutputErrorDetails>();
    out.residual_tests = details != nullptr && !details->records.empty()
                             ? details->records.front().residual_tests
                             : DiagnoseResiduals(out.records.front().data, out.summary.estimate);
  }
  out.total_wall_time_s = SecondsSince(begin);
  return out;
}

Identification Identify(std::span<const Recording> records, std::span<const std::string> names,
                        const IdentifyRequest& request) {
  return Identifier(request).Run(records, names);
}

}  // namespace hosmid
