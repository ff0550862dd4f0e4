#include "core/differentiated_dataset.h"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

namespace hosmid {

double DifferentiatedDataset::sample_time_s() const {
  if (t.size() < 2) throw std::invalid_argument("dataset needs at least 2 samples");
  return (t.back() - t.front()) / static_cast<double>(t.size() - 1);
}

void DifferentiatedDataset::Validate() const {
  const std::size_t n = t.size();
  if (n < 2) throw std::invalid_argument(fmt::format("too few samples: {}", n));
  if (x.size() != n || acceleration.size() != n || torque.size() != n ||
      theta_measured.size() != n || psi_measured.size() != n) {
    throw std::invalid_argument("dataset columns differ in length");
  }
  if (valid_begin > valid_end || valid_end > n) {
    throw std::invalid_argument(fmt::format("dataset valid window [{}, {}) outside [0, {})",
                                            valid_begin, valid_end, n));
  }
}

std::size_t FirstIndexAfter(const std::vector<double>& t, double skip_s) {
  if (t.empty()) return 0;
  const double start = t.front() + skip_s;
  std::size_t k = 0;
  // Half a part in 1e9 of slack so that a skip of an exact number of samples lands on it.
  while (k < t.size() && t[k] < start - 1e-9 * std::abs(skip_s)) ++k;
  return k;
}

DifferentiatedDataset DatasetFromStates(const Recording& recording,
                                        const std::vector<State4d>& states,
                                        const std::vector<Eigen::Vector2d>& accelerations,
                                        double skip_s) {
  const std::size_t n = recording.size();
  if (states.size() != n || accelerations.size() != n) {
    throw std::invalid_argument("DatasetFromStates: states, accelerations and recording differ in length");
  }
  DifferentiatedDataset d;
  d.t = recording.t;
  d.x = states;
  d.acceleration = accelerations;
  d.torque.resize(n);
  for (std::size_t k = 0; k < n; ++k) d.torque[k] = {recording.tau1[k], recording.tau2[k]};
  d.theta_measured = recording.theta;
  d.psi_measured = recording.psi;
  d.valid_begin = FirstIndexAfter(d.t, skip_s);
  d.valid_end = n;
  d.differentiator = "truth";
  d.Validate();
  return d;
}

}  // namespace hosmid
