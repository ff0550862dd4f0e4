#include "core/excitation.h"

#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

#include <fmt/format.h>

#include "core/dynamics.h"
#include "core/noise.h"

namespace hosmid {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// Raised-cosine fade from 0 to 1 over [0, duration].
double Fade(double t, double duration) {
  if (t <= 0.0) return 0.0;
  if (t >= duration) return 1.0;
  return 0.5 * (1.0 - std::cos(std::numbers::pi * t / duration));
}

// Quintic rest-to-rest path from 0 to 1 over [0, T]: s, ṡ, s̈.
struct Path {
  double s, s_d, s_dd;
};
Path QuinticPath(double t, double T) {
  if (t <= 0.0) return {0.0, 0.0, 0.0};
  if (t >= T) return {1.0, 0.0, 0.0};
  const double r = t / T;
  const double r2 = r * r, r3 = r2 * r, r4 = r3 * r, r5 = r4 * r;
  return {10 * r3 - 15 * r4 + 6 * r5, (30 * r2 - 60 * r3 + 30 * r4) / T,
          (60 * r - 180 * r2 + 120 * r3) / (T * T)};
}

TorqueProfile Allocate(const std::vector<double>& t) {
  return {t, std::vector<double>(t.size()), std::vector<double>(t.size())};
}

}  // namespace

std::vector<double> UniformTimeGrid(double duration_s, double rate_hz, double start_s) {
  if (!(duration_s > 0.0) || !std::isfinite(duration_s)) {
    throw std::invalid_argument(fmt::format("duration must be positive, got {}", duration_s));
  }
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz)) {
    throw std::invalid_argument(fmt::format("sample rate must be positive, got {}", rate_hz));
  }
  // At most a recording's row limit (docs/conventions.md §5): checked on the double, since
  // llround of a product beyond 2^63 is undefined.
  const double samples = duration_s * rate_hz + 1.0;
  if (!(samples <= static_cast<double>(kMaxRecordingRows) + 0.5)) {
    throw std::invalid_argument(fmt::format(
        "duration × rate gives {:.6g} samples, more than the {} a recording may hold", samples,
        kMaxRecordingRows));
  }
  const auto intervals = static_cast<std::size_t>(std::llround(duration_s * rate_hz));
  if (intervals < 1) throw std::invalid_argument("duration shorter than one sample");
  std::vector<double> t(intervals + 1);
  for (std::size_t k = 0; k <= intervals; ++k) t[k] = start_s + static_cast<double>(k) / rate_hz;
  return t;
}

TorqueProfile MultisineExcitation(const std::vector<double>& t) {
  TorqueProfile u = Allocate(t);
  const double t0 = t.empty() ? 0.0 : t.front();
  for (std::size_t k = 0; k < t.size(); ++k) {
    const double s = t[k] - t0;
    const double fade = Fade(s, 0.5);
    u.tau1[k] = fade * (5e-3 * std::sin(kTwoPi * 0.31 * s + 0.3) +
                        3e-3 * std::sin(kTwoPi * 1.13 * s + 1.0) +
                        2e-3 * std::sin(kTwoPi * 2.71 * s + 2.0));
    u.tau2[k] = fade * (5e-3 * std::sin(kTwoPi * 0.23 * s + 0.5) +
                        3e-3 * std::sin(kTwoPi * 1.57 * s + 1.5) +
                        2e-3 * std::sin(kTwoPi * 2.93 * s + 2.5));
  }
  return u;
}

TorqueProfile PulseExcitation(const std::vector<double>& t) {
  TorqueProfile u = Allocate(t);
  const double t0 = t.empty() ? 0.0 : t.front();
  auto pulse = [](double s, double start, double width) {
    return (s >= start && s < start + width) ? 1.0 : 0.0;
  };
  for (std::size_t k = 0; k < t.size(); ++k) {
    const double s = t[k] - t0;
    u.tau1[k] = 5e-3 * pulse(s, 0.5, 0.3) - 4e-3 * pulse(s, 2.0, 0.2) + 2e-3 * (s >= 4.0 ? 1 : 0);
    u.tau2[k] = 5e-3 * pulse(s, 1.2, 0.3) - 3e-3 * pulse(s, 2.8, 0.4) - 2e-3 * (s >= 5.0 ? 1 : 0);
  }
  return u;
}

TorqueProfile LargeDeflectionExcitation(const std::vector<double>& t, const Parameters& p) {
  p.Validate();
  TorqueProfile u = Allocate(t);
  const double t0 = t.empty() ? 0.0 : t.front();
  constexpr double kDegree = std::numbers::pi / 180.0;
  const double theta_final = 20.0 * kDegree;
  const double psi_final = -20.0 * kDegree;
  const ModelParameters<double> m = ToModel(p);
  for (std::size_t k = 0; k < t.size(); ++k) {
    // Evaluate the path at the middle of the hold interval [t_k, t_{k+1}): the held
    // torque then matches the path's average demand over the interval.
    const double dt = k + 1 < t.size() ? t[k + 1] - t[k] : (k > 0 ? t[k] - t[k - 1] : 0.0);
    const Path path = QuinticPath(t[k] - t0 + 0.5 * dt, 1.5);
    const double theta = theta_final * path.s, theta_d = theta_final * path.s_d,
                 theta_dd = theta_final * path.s_dd;
    const double psi = psi_final * path.s, psi_d = psi_final * path.s_d,
                 psi_dd = psi_final * path.s_dd;
    const double c = std::cos(theta), s = std::sin(theta);
    // Inverse dynamics of docs/conventions.md §1
    u.tau1[k] = m.Jy * theta_dd + m.h * psi_d * c + m.D * psi_d * psi_d * s * c + m.k1 * theta +
                m.k2 * theta_d;
    u.tau2[k] = (m.Jz - m.D * s * s) * psi_dd - m.h * theta_d * c -
                2.0 * m.D * s * c * theta_d * psi_d + m.k3 * psi + m.k4 * psi_d;
  }
  return u;
}

TorqueProfile ExcitationFromRecording(const Recording& recording) {
  return {recording.t, recording.tau1, recording.tau2};
}

std::vector<std::string> KnownExcitationNames() { return {"multisine", "pulses", "large-deflection"}; }

TorqueProfile MakeExcitation(std::string_view name, const std::vector<double>& t,
                             const Parameters& p) {
  if (name == "multisine") return MultisineExcitation(t);
  if (name == "pulses") return PulseExcitation(t);
  if (name == "large-deflection") return LargeDeflectionExcitation(t, p);
  throw std::invalid_argument(fmt::format("unknown excitation '{}' (known: {}, or a CSV file)",
                                          name, fmt::join(KnownExcitationNames(), ", ")));
}

TorqueProfile WithWhiteTorqueDisturbance(const TorqueProfile& logged, double fraction, std::uint64_t seed) {
  TorqueProfile applied = logged;
  std::mt19937_64 generator(seed);
  AddRelativeWhiteNoise(fraction, &generator, &applied.tau1);
  AddRelativeWhiteNoise(fraction, &generator, &applied.tau2);
  return applied;
}

}  // namespace hosmid
