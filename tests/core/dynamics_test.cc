#include "core/dynamics.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <vector>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include "core/parameters.h"
#include "core/taylor_expansion.h"
#include "tests/support/reference_integrator.h"

namespace hosmid {
namespace {

// Central-difference Jacobians of the nonlinear ẋ = f(x, u) at (x, u).
struct NumericalJacobian {
  Eigen::Matrix4d J_xdot_x;
  Eigen::Matrix<double, 4, 2> J_xdot_u;
};
NumericalJacobian Differentiate(const Parameters& p, const State4d& x, const Input2d& u) {
  const ModelParameters<double> m = ToModel(p);
  NumericalJacobian J;
  for (int i = 0; i < 4; ++i) {
    const double step = 1e-6;
    State4d plus = x, minus = x;
    plus[i] += step;
    minus[i] -= step;
    J.J_xdot_x.col(i) = (StateDerivative(plus, u[0], u[1], m) - StateDerivative(minus, u[0], u[1], m)) /
                        (2.0 * step);
  }
  for (int i = 0; i < 2; ++i) {
    const double step = 1e-6;
    Input2d plus = u, minus = u;
    plus[i] += step;
    minus[i] -= step;
    J.J_xdot_u.col(i) = (StateDerivative(x, plus[0], plus[1], m) - StateDerivative(x, minus[0], minus[1], m)) /
                        (2.0 * step);
  }
  return J;
}

TEST(DynamicsTest, LinearizationIsTheJacobianAtRest) {
  for (const double D : {7e-4, 3e-4}) {
    Parameters p = Parameters::Paper();
    p.D = D;  // D is second order at rest: no effect on A, B
    const LinearModel lin = Linearize(p);
    const NumericalJacobian J = Differentiate(p, State4d::Zero(), Input2d::Zero());
    EXPECT_TRUE(lin.A.isApprox(J.J_xdot_x, 1e-8)) << "A =\n" << lin.A << "\nJ =\n" << J.J_xdot_x;
    EXPECT_TRUE(lin.B.isApprox(J.J_xdot_u, 1e-8)) << "B =\n" << lin.B << "\nJ =\n" << J.J_xdot_u;
  }
  // Eq. 7 entries by name, and a24 = −h/Jy ≈ −629 (Eq. 32).
  const LinearModel lin = Linearize(Parameters::Paper());
  EXPECT_NEAR(lin.A(1, 3), -628.571428571, 1e-6);
  EXPECT_DOUBLE_EQ(lin.A(3, 1), 0.44 / 9e-4);
  EXPECT_DOUBLE_EQ(lin.A(1, 2), 0.0);
  EXPECT_DOUBLE_EQ(lin.B(1, 0), 1.0 / 7e-4);
}

TEST(DynamicsTest, JacobianAwayFromRestDiffersByTheLargeAngleTerms) {
  const Parameters p = Parameters::Paper();
  const NumericalJacobian J = Differentiate(p, State4d(0.35, 0.0, 0.0, 0.0), Input2d::Zero());
  // At θ = 20° the gyroscopic entry scales with cos θ.
  EXPECT_NEAR(J.J_xdot_x(1, 3), -p.h / p.Jy * std::cos(0.35), 1e-4);
}

TEST(DynamicsTest, NutationFrequencyIsTheOscillationOfTheUndampedLinearModel) {
  Parameters p = Parameters::Paper();
  EXPECT_NEAR(NutationFrequency(p), 554.3, 0.05);
  p.k1 = p.k2 = p.k3 = p.k4 = 0.0;
  const Eigen::EigenSolver<Eigen::Matrix4d> solver(Linearize(p).A);
  double largest = 0.0;
  for (int i = 0; i < 4; ++i) largest = std::max(largest, std::abs(solver.eigenvalues()[i].imag()));
  EXPECT_NEAR(largest, NutationFrequency(p), 1e-9 * largest);
}

// The two modes of docs/model.md §2: nutation ≈ h/√(Jy Jz) damped at ½(k2/Jy + k4/Jz),
// precession ≈ √(k1 k3)/h.
TEST(DynamicsTest, LinearModesAreNutationAndPrecession) {
  const Parameters p = Parameters::Paper();
  const Eigen::EigenSolver<Eigen::Matrix4d> solver(Linearize(p).A);
  std::vector<std::complex<double>> roots;
  for (int i = 0; i < 4; ++i) roots.push_back(solver.eigenvalues()[i]);
  std::sort(roots.begin(), roots.end(),
            [](auto a, auto b) { return std::abs(a.imag()) < std::abs(b.imag()); });
  EXPECT_NEAR(std::abs(roots[3].imag()), NutationFrequency(p), 1e-3 * NutationFrequency(p));
  EXPECT_NEAR(roots[3].real(), -0.5 * (p.k2 / p.Jy + p.k4 / p.Jz), 0.05);
  const double precession = std::sqrt(p.k1 * p.k3) / p.h;
  EXPECT_NEAR(std::abs(roots[0].imag()), precession, 1e-3 * precession);
  EXPECT_LT(roots[0].real(), 0.0);
  EXPECT_GT(roots[0].real(), -1e-3);
}

TEST(DynamicsTest, AccelerationsMatchTheIndependentlyTypedModel) {
  Parameters p = Parameters::Paper();
  p.D = 4e-4;
  const testing::ReferenceGyroscope g{p.h, p.Jy, p.Jz, p.k1, p.k2, p.k3, p.k4, *p.D};
  const State4d x(0.3, -0.7, -0.2, 1.1);
  const Eigen::Vector2d a = Accelerations<double>(x, 2e-3, -3e-3, ToModel(p));
  const testing::ReferenceState d = testing::ReferenceDerivative({0.3, -0.7, -0.2, 1.1}, 2e-3, -3e-3, g);
  EXPECT_NEAR(a[0], d[1], 1e-12 * std::abs(d[1]));
  EXPECT_NEAR(a[1], d[3], 1e-12 * std::abs(d[3]));
}

TEST(DynamicsTest, KineticEnergy) {
  Parameters p = Parameters::Paper();
  p.D = 5e-4;
  const State4d x(0.5, 2.0, 0.1, 3.0);
  const double s = std::sin(0.5);
  EXPECT_DOUBLE_EQ(KineticEnergy(x, p), 0.5 * 7e-4 * 4.0 + 0.5 * (9e-4 - 5e-4 * s * s) * 9.0);
}

// The Taylor coefficients: x_1 = f(x0), x_2 = ½ (∂f/∂x) f, and the polynomial follows the
// solution over one sample interval to round-off.
TEST(TaylorExpansionTest, CoefficientsAreTheDerivativesOfTheSolution) {
  Parameters p = Parameters::Paper();
  p.D = 5e-4;
  const ModelParameters<double> m = ToModel(p);
  const State4d x0(0.2, 0.4, -0.3, -0.6);
  const double tau1 = 3e-3, tau2 = -2e-3;
  const TaylorExpansion<double> series = ExpandSolution<double>(x0, tau1, tau2, m, 12);
  const State4d f = StateDerivative(x0, tau1, tau2, m);
  const NumericalJacobian J = Differentiate(p, x0, Input2d(tau1, tau2));
  const State4d second = 0.5 * J.J_xdot_x * f;
  for (int c = 0; c < 4; ++c) {
    EXPECT_EQ(series.coefficients[c][0], x0[c]);
    EXPECT_NEAR(series.coefficients[c][1], f[c], 1e-12 * f.norm());
    EXPECT_NEAR(series.coefficients[c][2], second[c], 1e-6 * second.norm());
  }
  // Against the reference integrator over 1/3000 s.
  const testing::ReferenceGyroscope g{p.h, p.Jy, p.Jz, p.k1, p.k2, p.k3, p.k4, *p.D};
  const std::vector<double> t = {0.0, 1.0 / 3000.0};
  const auto ref = testing::ReferenceSolution(g, t, {tau1, tau1}, {tau2, tau2},
                                              {x0[0], x0[1], x0[2], x0[3]}, 256);
  State4d value, derivative;
  series.Evaluate(t[1], &value, &derivative);
  for (int c = 0; c < 4; ++c) EXPECT_NEAR(value[c], ref[1][c], 1e-14) << c;
  const State4d f_end = StateDerivative(value, tau1, tau2, m);
  EXPECT_LT((derivative - f_end).norm(), 1e-9 * f_end.norm());
  // Order 0 is the constant x0 with zero derivative.
  const TaylorExpansion<double> constant = ExpandSolution<double>(x0, tau1, tau2, m, 0);
  constant.Evaluate(1.0, &value, &derivative);
  EXPECT_EQ(value, x0);
  EXPECT_EQ(derivative, State4d::Zero());
}

TEST(TaylorExpansionTest, ErrorShrinksWithTheOrder) {
  const Parameters p = Parameters::Paper();
  const ModelParameters<double> m = ToModel(p);
  const State4d x0(0.01, 0.5, -0.01, -0.5);
  const testing::ReferenceGyroscope g{p.h, p.Jy, p.Jz, p.k1, p.k2, p.k3, p.k4, p.Jy};
  const std::vector<double> t = {0.0, 1.0 / 3000.0};
  const auto ref = testing::ReferenceSolution(g, t, {0.0, 0.0}, {0.0, 0.0},
                                              {x0[0], x0[1], x0[2], x0[3]}, 256);
  double previous = 1.0;
  for (int order : {2, 4, 6, 8}) {
    State4d value, derivative;
    ExpandSolution<double>(x0, 0.0, 0.0, m, order).Evaluate(t[1], &value, &derivative);
    const double error = std::abs(value[0] - ref[1][0]) + std::abs(value[2] - ref[1][2]);
    EXPECT_LT(error, 0.1 * previous) << "order " << order;
    previous = error;
  }
}

}  // namespace
}  // namespace hosmid
