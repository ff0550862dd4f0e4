// OutputErrorEstimator on several records of one gyroscope (docs/output_error.md,
// "Several records"): each record is first identified on its own (model selection
// included); the fit of all together (solvers/output_error_fit.h FitOutputError over
// FitRecords) then shares the physical parameters — the seven, D, and the extensions
// except the sensor offsets — gives each record its own x(t_0) and each log its offsets,
// each record's residuals weighted by 1/σ_r (its own fit's noise estimate). The model
// structure is the given one, or with model = "auto" the union of the records' own
// choices. Per record: the residual tests under the joint model, and whether its own
// estimate agrees with the joint one:
//
//   z_i = |p_i,own − p_i,joint| / √(SE_i,own² − SE_i,joint²)
//
// (the joint estimate contains the record's information, so the variance of the
// difference is the difference of the variances, floored at (SE_own/10)²); a record
// with max_i z_i > kDisagreementStd is named in the message.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <stdexcept>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "core/model_structure.h"
#include "estimators/output_error.h"
#include "estimators/residual_diagnostics.h"
#include "solvers/output_error_fit.h"

namespace hosmid {
namespace {

// The own estimate to start the shared parameters from: the one whose worst relative
// standard error over the seven is smallest (the best-identified record).
std::size_t BestRecord(const std::vector<RecordReport>& records) {
  std::size_t best = 0;
  double best_worst = std::numeric_limits<double>::infinity();
  for (std::size_t r = 0; r < records.size(); ++r) {
    const Estimate& e = records[r].own.estimate;
    if (!e.standard_errors) continue;
    const ParameterVector v = ToVector(e.parameters);
    double worst = 0.0;
    for (int i = 0; i < 7; ++i) {
      const double relative = (*e.standard_errors)[i] / std::abs(v[i]);
      if (std::isfinite(relative)) worst = std::max(worst, relative);
    }
    if (worst < best_worst) {
      best_worst = worst;
      best = r;
    }
  }
  return best;
}

// The joint structure: the given one, or ("auto") the union of the records' own (the
// springs removed only when every record removed them).
ModelStructure JointStructure(const OutputErrorEstimator::Options& o, const std::vector<RecordReport>& records) {
  if (o.model != "auto") return ModelStructure::Parse(o.model);
  ModelStructure s;
  s.springs = false;
  for (const RecordReport& r : records) {
    for (const std::string& group : r.own.model_extensions) s.Set(ModelExtensionFromString(group));
    if (r.own.model_removed.empty()) s.springs = true;
  }
  return s;
}

// max_i z_i of a record's own estimate against the joint one over the shared free
// parameters (the seven, D and the extensions other than the offsets).
void CompareWithJoint(const Estimate& joint, const std::map<std::string, double>& fixed, RecordReport* r) {
  const Estimate& own = r->own.estimate;
  auto standard_error = [](const Estimate& e, const ParameterInfo& info) -> double {
    if (info.kind == ParameterKind::kCore) {
      return e.standard_errors ? (*e.standard_errors)[&info - kParameterTable.data()] : std::nan("");
    }
    const auto it = e.extension_standard_errors.find(std::string(info.name));
    return it == e.extension_standard_errors.end() ? std::nan("") : it->second;
  };
  double worst = 0.0;
  for (const ParameterInfo& info : kParameterTable) {
    const std::string name(info.name);
    // The shared parameters: not a log's offsets, not a fixed one.
    if ((info.kind == ParameterKind::kExtension && info.extension == ModelExtension::kOffsets) || fixed.count(name)) {
      continue;
    }
    const std::optional<double> a = FindParameter(own.parameters, name);
    const std::optional<double> b = FindParameter(joint.parameters, name);
    const double sa = standard_error(own, info), sb = standard_error(joint, info);
    if (!a || !b || !std::isfinite(sa) || !std::isfinite(sb)) continue;
    const double variance = std::max(sa * sa - sb * sb, 0.01 * sa * sa);
    const double z = std::abs(*a - *b) / std::sqrt(variance);
    if (z > worst) {
      worst = z;
      r->worst_parameter = name;
    }
  }
  r->worst_disagreement_std = worst;
  r->agrees = worst <= kDisagreementStd;
}

// The records' names: their logs, else "record i".
std::vector<std::string> RecordNames(std::span<const DifferentiatedDataset> records) {
  std::vector<std::string> names;
  for (std::size_t r = 0; r < records.size(); ++r) {
    names.push_back(records[r].log.empty() ? fmt::format("record {}", r + 1) : records[r].log);
  }
  return names;
}

// The log index of each record: records with the same non-empty log share one, in order
// of first appearance; a record without a log has its own.
std::vector<int> LogIndices(std::span<const DifferentiatedDataset> records) {
  std::vector<int> index(records.size());
  std::map<std::string, int> seen;
  int next = 0;
  for (std::size_t r = 0; r < records.size(); ++r) {
    if (records[r].log.empty()) {
      index[r] = next++;
      continue;
    }
    const auto [it, inserted] = seen.emplace(records[r].log, next);
    if (inserted) ++next;
    index[r] = it->second;
  }
  return index;
}

}  // namespace

Summary OutputErrorEstimator::EstimateSeveral(std::span<const DifferentiatedDataset> datasets,
                                              const hosmid::Estimate* /*start*/) const {
  const Options& o = options_;
  const std::vector<std::string> names = RecordNames(datasets);
  Summary s;
  OutputErrorDetails details;
  auto finish = [&](Summary summary) {
    summary.details.Set(std::move(details));
    return summary;
  };
  // 1. Each record on its own: its structure, its noise, a start for its own unknowns.
  for (std::size_t r = 0; r < datasets.size(); ++r) {
    RecordReport report;
    report.input = names[r];
    report.own = Estimate(datasets[r]);
    const bool usable = report.own.IsUsable() && report.own.estimate.initial_state &&
                        report.own.estimate.parameters.IsValid(nullptr);
    if (!usable) {
      s.status = StatusCode::kFailure;
      s.message = fmt::format("{}: its own fit is not usable ({} {}): no joint fit", names[r],
                              ToString(report.own.status), report.own.message);
      details.records.push_back(std::move(report));
      return finish(std::move(s));
    }
    details.records.push_back(std::move(report));
  }

  // 2. The joint fit from the best-identified record's parameters.
  const ModelStructure structure = JointStructure(o, details.records);
  OutputErrorFitOptions fit_options = o.fit;
  fit_options.extensions = structure;
  fit_options.initial_horizon_s = 0.0;
  fit_options.fixed.clear();
  // The records' own segments (each record's choice; the longest where they differ).
  for (const RecordReport& report : details.records) {
    if (const OutputErrorDetails* own = report.own.Details<OutputErrorDetails>(); own && own->segment_s > 0.0) {
      fit_options.segment_s = std::max(fit_options.segment_s, own->segment_s);
    }
  }
  std::vector<OutputErrorData> data;
  data.reserve(datasets.size());
  for (const DifferentiatedDataset& d : datasets) data.push_back(ToOutputErrorData(d));
  Parameters start =
      WithStructure(details.records[BestRecord(details.records)].own.estimate.parameters, structure, FitStartDefaults(data[0]));
  for (const auto& [name, value] : o.fixed) {
    SetParameter(&start, name, value);
    fit_options.fixed.push_back(name);
  }
  const std::vector<int> logs = LogIndices(datasets);
  std::vector<FitRecord> records(datasets.size());
  for (std::size_t r = 0; r < datasets.size(); ++r) {
    const Summary& own = details.records[r].own;
    records[r].data = &data[r];
    records[r].start_state = *own.estimate.initial_state;
    records[r].log = logs[r];
    records[r].theta_offset = own.estimate.parameters.theta_offset.value_or(0.0);
    records[r].psi_offset = own.estimate.parameters.psi_offset.value_or(0.0);
    double sigma = std::isfinite(own.noise_sigma_rad) && own.noise_sigma_rad > 0.0 ? own.noise_sigma_rad
                                                                                  : own.residual_rms_rad;
    if (!(sigma > 0.0)) sigma = kMinAngleNoiseRad;
    records[r].weight = 1.0 / sigma;
    details.records[r].noise_sigma_rad = sigma;
  }
  const OutputErrorFitResult fit = FitOutputError(records, start, fit_options);

  // 3. The joint Summary.
  ReportFitFigures(fit, &s, &details);
  s.samples_used = fit.residual_count / 2;
  s.residual_rms_rad = fit.residual_rms_rad;
  s.noise_sigma_rad = fit.noise_sigma_rad;
  s.model_extensions = structure.Names();
  s.model_removed = structure.Removed();
  details.noise_scale_factor = fit.noise_sigma_rad;
  if (!fit.status.usable()) {
    s.status = StatusCode::kFailure;
    s.message = fmt::format("joint Levenberg–Marquardt failed: {} ({})", fit.termination, fit.status.message);
    return finish(std::move(s));
  }
  s.estimate = EstimateOfFit(fit, o.fixed);
  s.stages.emplace_back("joint output-error", s.estimate);
  s.status = fit.status.succeeded() ? StatusCode::kSuccess : StatusCode::kNotConverged;
  s.message = fmt::format("joint fit of {} records: {}", datasets.size(), fit.status.message);
  if (o.fit.compute_uncertainty && !fit.standard_errors) {
    s.status = StatusCode::kIllConditioned;
    s.message += "; " + fit.covariance_message;
  }

  // 4. Per record: its own unknowns, residual tests, agreement with the joint estimate.
  std::vector<std::string> disagreeing;
  for (std::size_t r = 0; r < datasets.size(); ++r) {
    RecordReport& report = details.records[r];
    const FitRecordResult& own = fit.records[r];
    report.initial_state = own.initial_state;
    report.residual_rms_rad = own.residual_rms_rad;
    hosmid::Estimate e = s.estimate;
    e.initial_state = own.initial_state;
    if (structure.Has(ModelExtension::kOffsets)) {
      report.theta_offset = own.theta_offset;
      report.psi_offset = own.psi_offset;
      e.parameters.theta_offset = own.theta_offset;
      e.parameters.psi_offset = own.psi_offset;
    }
    report.residual_tests = DiagnoseResiduals(datasets[r], e);
    CompareWithJoint(s.estimate, o.fixed, &report);
    if (!report.agrees) {
      disagreeing.push_back(fmt::format("{} ({} differs by {:.1f} std)", report.input, report.worst_parameter,
                                        report.worst_disagreement_std));
    }
  }
  if (!disagreeing.empty()) {
    s.message += fmt::format("; own fit disagrees with the joint one beyond {} std: {}", kDisagreementStd,
                             fmt::join(disagreeing, ", "));
  }
  return finish(std::move(s));
}

}  // namespace hosmid
