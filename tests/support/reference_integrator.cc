#include "tests/support/reference_integrator.h"

#include <algorithm>
#include <cmath>

namespace hosmid::testing {
namespace {

// The extended state [θ, θ̇, ψ, ψ̇, τa1, τa2] under the held command (u1, u2).
using Extended = std::array<double, 6>;

Extended ExtendedDerivative(const Extended& z, double u1, double u2, const ReferenceGyroscope& g) {
  const bool lag = g.actuator_lag > 0.0;
  const double applied1 = lag ? z[4] : u1;
  const double applied2 = lag ? z[5] : u2;
  const double net1 = applied1 + g.tau1_bias - g.coulomb1 * std::tanh(z[1] / g.friction_velocity);
  const double net2 = applied2 + g.tau2_bias - g.coulomb2 * std::tanh(z[3] / g.friction_velocity);
  const ReferenceState d = ReferenceDerivative({z[0], z[1], z[2], z[3]}, net1, net2, g);
  return {d[0], d[1], d[2], d[3], lag ? (u1 - z[4]) / g.actuator_lag : 0.0,
          lag ? (u2 - z[5]) / g.actuator_lag : 0.0};
}

Extended Axpy6(const Extended& x, double a, const Extended& d) {
  Extended y;
  for (int i = 0; i < 6; ++i) y[i] = x[i] + a * d[i];
  return y;
}

std::vector<ReferenceState> Rk4(const ReferenceGyroscope& g, const std::vector<double>& t,
                                const std::vector<double>& tau1,
                                const std::vector<double>& tau2, const ReferenceState& x0,
                                int substeps) {
  std::vector<ReferenceState> out;
  out.reserve(t.size());
  // The applied torque starts at the first command.
  Extended z = {x0[0], x0[1], x0[2], x0[3], tau1.empty() ? 0.0 : tau1[0], tau2.empty() ? 0.0 : tau2[0]};
  out.push_back(x0);
  for (std::size_t k = 0; k + 1 < t.size(); ++k) {
    const double h = (t[k + 1] - t[k]) / substeps;
    for (int j = 0; j < substeps; ++j) {
      const Extended d1 = ExtendedDerivative(z, tau1[k], tau2[k], g);
      const Extended d2 = ExtendedDerivative(Axpy6(z, 0.5 * h, d1), tau1[k], tau2[k], g);
      const Extended d3 = ExtendedDerivative(Axpy6(z, 0.5 * h, d2), tau1[k], tau2[k], g);
      const Extended d4 = ExtendedDerivative(Axpy6(z, h, d3), tau1[k], tau2[k], g);
      for (int i = 0; i < 6; ++i) z[i] += h / 6.0 * (d1[i] + 2.0 * d2[i] + 2.0 * d3[i] + d4[i]);
    }
    out.push_back({z[0], z[1], z[2], z[3]});
  }
  return out;
}

}  // namespace

ReferenceState ReferenceDerivative(const ReferenceState& x, double tau1, double tau2,
                                   const ReferenceGyroscope& g) {
  // docs/conventions.md §1:
  //   Jy θ̈ + h ψ̇ cos θ + D ψ̇² sin θ cos θ = τ1 − k1 θ − k2 θ̇
  //   (Jz − D sin²θ) ψ̈ − h θ̇ cos θ − 2 D sin θ cos θ θ̇ ψ̇ = τ2 − k3 ψ − k4 ψ̇
  const double theta = x[0], theta_rate = x[1], psi = x[2], psi_rate = x[3];
  const double sin_theta = std::sin(theta), cos_theta = std::cos(theta);
  const double pitch_torque = tau1 - g.k1 * theta - g.k2 * theta_rate -
                              g.h * psi_rate * cos_theta -
                              g.D * psi_rate * psi_rate * sin_theta * cos_theta;
  const double yaw_torque = tau2 - g.k3 * psi - g.k4 * psi_rate + g.h * theta_rate * cos_theta +
                            2.0 * g.D * sin_theta * cos_theta * theta_rate * psi_rate;
  return {theta_rate, pitch_torque / g.Jy, psi_rate,
          yaw_torque / (g.Jz - g.D * sin_theta * sin_theta)};
}

std::vector<ReferenceState> ReferenceSolution(const ReferenceGyroscope& g,
                                              const std::vector<double>& t,
                                              const std::vector<double>& tau1,
                                              const std::vector<double>& tau2,
                                              const ReferenceState& x0, int substeps,
                                              double* richardson_gap) {
  const std::vector<ReferenceState> coarse = Rk4(g, t, tau1, tau2, x0, substeps);
  const std::vector<ReferenceState> fine = Rk4(g, t, tau1, tau2, x0, 2 * substeps);
  std::vector<ReferenceState> out;
  out.reserve(t.size());
  double gap = 0.0;
  for (std::size_t k = 0; k < t.size(); ++k) {
    ReferenceState x;
    for (int i = 0; i < 4; ++i) x[i] = (16.0 * fine[k][i] - coarse[k][i]) / 15.0;
    out.push_back(x);
    gap = std::max({gap, std::abs(fine[k][0] - coarse[k][0]), std::abs(fine[k][2] - coarse[k][2])});
  }
  if (richardson_gap != nullptr) *richardson_gap = gap;
  return out;
}

}  // namespace hosmid::testing
