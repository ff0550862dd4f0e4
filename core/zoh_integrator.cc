#include "core/zoh_integrator.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

#include <fmt/format.h>

#include "core/memo.h"
#include "core/parallel.h"

namespace hosmid {

double DampingRate(const Parameters& p) {
  const double yaw_inertia = p.Jz - std::max(p.D.value_or(p.Jy), 0.0);
  const double pitch = (std::max(p.k2, 0.0) + p.coulomb1.value_or(0.0) / p.friction_velocity) / p.Jy;
  const double yaw = (std::max(p.k4, 0.0) + p.coulomb2.value_or(0.0) / p.friction_velocity) / yaw_inertia;
  return std::max(pitch, yaw);
}

int DampingSubsteps(const Parameters& p, double sample_time_s, double max_decay_per_step) {
  const double steps = std::ceil(DampingRate(p) * sample_time_s / max_decay_per_step);
  // NaN or beyond any count the callers allow: their cap applies.
  return std::isfinite(steps) && steps < 1e6 ? std::max(1, static_cast<int>(steps)) : 1000000;
}

int AutomaticSubsteps(const Parameters& p, double sample_time_s) {
  p.Validate();
  if (!(sample_time_s > 0.0 && std::isfinite(sample_time_s))) {
    throw std::invalid_argument(fmt::format("sample time must be positive, got {}", sample_time_s));
  }
  const double phase = NutationFrequency(p) * sample_time_s;
  const int nutation = static_cast<int>(std::ceil(phase / kMaxNutationPhasePerStepRad));
  return std::clamp(std::max(nutation, DampingSubsteps(p, sample_time_s)), 1, 64);
}

namespace {

std::vector<double> ComputeAngles(const ModelParameters<double>& m, const State4d& x0, const std::vector<double>& t,
                                  const std::vector<Eigen::Vector2d>& torque, int substeps) {
  std::vector<double> y(2 * t.size());
  const bool finite = IntegrateHeldTorques<double>(
      m, x0, t, torque, substeps,
      [&](std::size_t k, const State4d& x) {
        const Eigen::Vector2d a = MeasuredAngles<double>(x, m);
        y[2 * k] = a[0];
        y[2 * k + 1] = a[1];
      },
      [](const State4d& x) { return x.allFinite(); });
  if (!finite) y.clear();
  return y;
}

RecentResults<std::vector<double>>& AnglesMemo() {
  static RecentResults<std::vector<double>> memo(2);
  return memo;
}

std::uint64_t RecordHash(const std::vector<double>& t, const std::vector<Eigen::Vector2d>& torque) {
  return HashBytes(torque.data(), torque.size() * sizeof(Eigen::Vector2d), HashBytes(t.data(), t.size() * sizeof(double)));
}

}  // namespace

std::vector<double> ModelAngles(const ModelParameters<double>& m, const State4d& x0, const std::vector<double>& t,
                                const std::vector<Eigen::Vector2d>& torque, int substeps) {
  std::vector<double> key;
  AppendModelKey(m, &key);
  key.insert(key.end(), {x0[0], x0[1], x0[2], x0[3], static_cast<double>(substeps), static_cast<double>(t.size()),
                         HashKey(RecordHash(t, torque))});
  if (std::optional<std::vector<double>> known = AnglesMemo().Find(key)) return *std::move(known);
  std::vector<double> y = ComputeAngles(m, x0, t, torque, substeps);
  AnglesMemo().Remember(std::move(key), y);
  return y;
}

namespace {

// AccurateSubsteps' answers: the pipeline asks the same question several times (the
// start's residual, the fit's substeps, the residual tests), each asking three passes over
// the record. The key: the model's numbers and flags, x0, the tolerance, the record.
std::vector<double> SubstepsKey(const ModelParameters<double>& m, const State4d& x0, const std::vector<double>& t,
                                const std::vector<Eigen::Vector2d>& torque, double tolerance_rad) {
  std::vector<double> key;
  AppendModelKey(m, &key);
  key.insert(key.end(), {x0[0], x0[1], x0[2], x0[3], tolerance_rad, static_cast<double>(t.size())});
  key.push_back(HashKey(RecordHash(t, torque)));
  return key;
}

RecentResults<int>& SubstepsMemo() {
  static RecentResults<int> memo(16);
  return memo;
}

int AccurateSubstepsUncached(const ModelParameters<double>& model, int m, const State4d& x0,
                             const std::vector<double>& t, const std::vector<Eigen::Vector2d>& torque,
                             double tolerance_rad) {
  constexpr int kMaxSubsteps = 64;
  if (m >= kMaxSubsteps) return m;
  // The first pair of passes side by side (most records stop there), then one finer pass
  // at a time.
  std::vector<double> coarse, finer;
  ParallelFor(2, [&](std::size_t i) {
    (i == 0 ? coarse : finer) = ModelAngles(model, x0, t, torque, i == 0 ? m : std::min(2 * m, kMaxSubsteps));
  });
  while (!coarse.empty() && !finer.empty()) {
    double difference = 0.0;
    for (std::size_t i = 0; i < coarse.size(); ++i) difference = std::max(difference, std::abs(coarse[i] - finer[i]));
    if (!(difference > tolerance_rad)) return m;
    m = std::min(2 * m, kMaxSubsteps);
    if (m >= kMaxSubsteps) return m;
    coarse = std::move(finer);
    finer = ModelAngles(model, x0, t, torque, std::min(2 * m, kMaxSubsteps));
  }
  return m;
}

}  // namespace

int AccurateSubsteps(const Parameters& p, const State4d& x0, const std::vector<double>& t,
                     const std::vector<Eigen::Vector2d>& torque, double tolerance_rad) {
  if (t.size() < 2 || torque.size() != t.size()) {
    throw std::invalid_argument("AccurateSubsteps needs >= 2 samples and one torque each");
  }
  const int m = AutomaticSubsteps(p, (t.back() - t.front()) / static_cast<double>(t.size() - 1));
  const ModelParameters<double> model = ToModel(p);
  std::vector<double> key = SubstepsKey(model, x0, t, torque, tolerance_rad);
  if (const std::optional<int> known = SubstepsMemo().Find(key)) return *known;
  const int substeps = AccurateSubstepsUncached(model, m, x0, t, torque, tolerance_rad);
  SubstepsMemo().Remember(std::move(key), substeps);
  return substeps;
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
