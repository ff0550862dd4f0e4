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

Summary Estimator::Estimate(const DifferentiatedDataset& data,
                            const hosmid::Estimate* start) const {
  const auto begin = std::chrono::steady_clock::now();
  Summary summary;
  try {
    data.Validate();
    bool finite = true;
    for (std::size_t k = 0; k < data.size() && finite; ++k) {
      finite = std::isfinite(data.t[k]) && data.x[k].allFinite() &&
               data.acceleration[k].allFinite() && data.torque[k].allFinite() &&
               std::isfinite(data.theta_measured[k]) && std::isfinite(data.psi_measured[k]);
      if (!finite) {
        summary.status = StatusCode::kInvalidData;
        summary.message = fmt::format("sample {} is not finite", k);
      }
    }
    if (finite) summary = DoEstimate(data, start);
  } catch (const std::invalid_argument& e) {
    summary.status = StatusCode::kInvalidData;
    summary.message = e.what();
  }
  summary.estimator = std::string(name());
  summary.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  return summary;
}

}  // namespace hosmid
