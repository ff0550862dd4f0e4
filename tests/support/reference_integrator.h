#ifndef HOSMID_TESTS_SUPPORT_REFERENCE_INTEGRATOR_H_
#define HOSMID_TESTS_SUPPORT_REFERENCE_INTEGRATOR_H_

// An independent high-accuracy integrator of docs/conventions.md §1 for tests: the equations are
// typed here again from docs/conventions.md §1 (not taken from core/dynamics.h), integrated with the
// classical fourth-order Runge–Kutta method, a fixed number of substeps per
// zero-order-hold interval, and Richardson extrapolation between m and 2m substeps:
// x = (16 x_{2m} − x_m) / 15 cancels the h⁴ term of the global error.

#include <array>
#include <vector>

namespace hosmid::testing {

struct ReferenceGyroscope {
  double h, Jy, Jz, k1, k2, k3, k4, D;
  // The model extensions (docs/model.md): torque biases, Coulomb friction −c tanh(rate /
  // v_s), a first-order actuator lag T_a (0 = none; integrated here as two more ODE
  // states, not in closed form). Offsets only shift the outputs: the tests add them.
  double tau1_bias = 0.0, tau2_bias = 0.0;
  double coulomb1 = 0.0, coulomb2 = 0.0;
  double friction_velocity = 1e-3;
  double actuator_lag = 0.0;
};

using ReferenceState = std::array<double, 4>;  // [θ, θ̇, ψ, ψ̇]

/// ẋ of docs/conventions.md §1 at x under the torques (tau1, tau2).
ReferenceState ReferenceDerivative(const ReferenceState& x, double tau1, double tau2,
                                   const ReferenceGyroscope& g);

/// x(t_k) for every sample; torque k held over [t_k, t_{k+1}). `substeps` = m per
/// interval; if `richardson_gap` is given it receives max |x_m − x_2m| over θ and ψ (an
/// upper bound on the error of the unextrapolated 2m solution).
std::vector<ReferenceState> ReferenceSolution(const ReferenceGyroscope& g,
                                              const std::vector<double>& t,
                                              const std::vector<double>& tau1,
                                              const std::vector<double>& tau2,
                                              const ReferenceState& x0, int substeps,
                                              double* richardson_gap = nullptr);

}  // namespace hosmid::testing

#endif  // HOSMID_TESTS_SUPPORT_REFERENCE_INTEGRATOR_H_
