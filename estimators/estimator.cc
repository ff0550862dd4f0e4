#include "estimators/estimator.h"

#include <chrono>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

namespace hosmid {

bool Summary::IsUsable() const {
  return Usable(status) && estimate.parameters.IsValid(nullptr);
}

std::string Summary::BriefReport() const {
  std::string s = fmt::format("{}: {} ({} iterations, {:.3f} s)", estimator, ToString(status),
                              iterations, wall_time_s);
  if (IsUsable()) {
    const ParameterVector v = ToVector(estimate.parameters);
    for (int i = 0; i < 7; ++i) s += fmt::format(" {}={:.6g}", kParameterNames[i], v[i]);
  }
  if (!message.empty()) s += " — " + message;
  return s;
}

namespace {

// Why `data` cannot be estimated from ("" if it can): invalid, or a sample not finite.
std::string RecordProblem(const DifferentiatedDataset& data) {
  try {
    data.Validate();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  for (std::size_t k = 0; k < data.size(); ++k) {
    const bool finite = std::isfinite(data.t[k]) && data.x[k].allFinite() && data.acceleration[k].allFinite() &&
                        data.torque[k].allFinite() && std::isfinite(data.theta_measured[k]) &&
                        std::isfinite(data.psi_measured[k]);
    if (!finite) return fmt::format("sample {} is not finite", k);
  }
  return "";
}

}  // namespace

Summary Estimator::Estimate(std::span<const DifferentiatedDataset> records,
                            const hosmid::Estimate* start) const {
  const auto begin = std::chrono::steady_clock::now();
  Summary summary;
  summary.status = StatusCode::kInvalidData;
  if (records.empty()) {
    summary.message = "no record given";
  } else if (records.size() > 1 && !traits().several_records) {
    summary.message = fmt::format("{} estimates from one record and cannot use {} records together", name(),
                                  records.size());
  } else {
    for (std::size_t r = 0; r < records.size() && summary.message.empty(); ++r) {
      const std::string problem = RecordProblem(records[r]);
      if (!problem.empty()) {
        summary.message = records.size() == 1 ? problem : fmt::format("record {}: {}", r + 1, problem);
      }
    }
  }
  if (summary.message.empty()) {
    try {
      summary = DoEstimate(records, start);
    } catch (const std::invalid_argument& e) {
      summary = Summary{};
      summary.status = StatusCode::kInvalidData;
      summary.message = e.what();
    }
  }
  summary.estimator = std::string(name());
  summary.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  return summary;
}

}  // namespace hosmid
