#include "core/zoh_integrator.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

namespace hosmid {

int AutomaticSubsteps(const Parameters& p, double sample_time_s) {
  p.Validate();
  if (!(sample_time_s > 0.0 && std::isfinite(sample_time_s))) {
    throw std::invalid_argument(fmt::format("sample time must be positive, got {}", sample_time_s));
  }
  const double phase = NutationFrequency(p) * sample_time_s;
  return std::clamp(static_cast<int>(std::ceil(phase / kMaxNutationPhasePerStepRad)), 1, 64);
}

std::vector<State4d> IntegrateHeldTorques(const Parameters& p, const TorqueProfile& u,
                                          const State4d& x0, int substeps) {
  p.Validate();
  if (substeps < 1) throw std::invalid_argument(fmt::format("substeps must be >= 1, got {}", substeps));
  const std::size_t n = u.size();
  if (n < 1 || u.tau1.size() != n || u.tau2.size() != n) {
    throw std::invalid_argument("torque profile needs >= 1 sample and equal-length columns");
  }
  for (std::size_t k = 1; k < n; ++k) {
    if (!(u.t[k] > u.t[k - 1])) {
      throw std::invalid_argument(
          fmt::format("torque profile row {}: time is not strictly increasing", k + 1));
    }
  }
  std::vector<Eigen::Vector2d> torque(n);
  for (std::size_t k = 0; k < n; ++k) torque[k] = {u.tau1[k], u.tau2[k]};
  std::vector<State4d> states;
  states.reserve(n);
  IntegrateHeldTorques<double>(
      ToModel(p), x0, u.t, torque, substeps,
      [&states](std::size_t, const State4d& x) {
        if (x.allFinite()) states.push_back(x);
      },
      [](const State4d& x) { return x.allFinite(); });
  return states;
}

}  // namespace hosmid
