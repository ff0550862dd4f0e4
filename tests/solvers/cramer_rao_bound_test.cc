#include "solvers/cramer_rao_bound.h"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <random>
#include <string>
#include <vector>
#include <stdexcept>

#include <gtest/gtest.h>

#include "core/excitation.h"
#include "core/zoh_integrator.h"
#include "solvers/output_error_fit.h"
#include "solvers/output_sensitivities.h"

namespace hosmid {
namespace {

// docs/conventions.md §4 reference: 10 s at 3 kHz of the multisine, relative standard deviations
// h 0.9σ, Jy 380σ, Jz 300σ, k1 50σ, k2 160σ, k3 60σ, k4 200σ (σ in rad), with x(t_0)
// estimated alongside. Measured: 0.897, 378, 302, 47.7, 156, 60.1, 204.
TEST(CramerRaoBoundTest, MatchesTheReferenceBoundForTheMultisine) {
  const std::vector<double> t = UniformTimeGrid(10.0, 3000.0);
  const double sigma = 1e-6;
  const CramerRaoBoundResult r =
      CramerRaoBound(Parameters::Paper(), MultisineExcitation(t), State4d::Zero(), sigma);
  ASSERT_TRUE(r.regular);
  const double reference[7] = {0.9, 380, 300, 50, 160, 60, 200};
  for (int i = 0; i < 7; ++i) {
    EXPECT_NEAR(r.relative_standard_deviations[i] / sigma / reference[i], 1.0, 0.3)
        << kParameterNames[i] << ": " << r.relative_standard_deviations[i] / sigma << "σ";
  }
  ASSERT_TRUE(r.initial_state_standard_deviations.has_value());
  EXPECT_EQ(r.covariance.rows(), 11);
}

// The bound scales with σ, and knowing x(t_0) can only tighten it.
TEST(CramerRaoBoundTest, ScalesWithSigmaAndNuisanceWidensIt) {
  const std::vector<double> t = UniformTimeGrid(2.0, 3000.0);
  const TorqueProfile u = MultisineExcitation(t);
  const Parameters p = Parameters::Paper();
  const CramerRaoBoundResult a = CramerRaoBound(p, u, State4d::Zero(), 1e-6);
  const CramerRaoBoundResult b = CramerRaoBound(p, u, State4d::Zero(), 1e-5);
  CramerRaoOptions known;
  known.estimate_initial_state = false;
  const CramerRaoBoundResult c = CramerRaoBound(p, u, State4d::Zero(), 1e-6, known);
  ASSERT_TRUE(a.regular && b.regular && c.regular);
  for (int i = 0; i < 7; ++i) {
    EXPECT_NEAR(b.standard_deviations[i] / a.standard_deviations[i], 10.0, 1e-6);
    EXPECT_LE(c.standard_deviations[i], a.standard_deviations[i] * (1.0 + 1e-9));
  }
}

// The Jet sensitivities agree with central differences of the double trajectory.
TEST(OutputSensitivitiesTest, MatchFiniteDifferences) {
  const std::vector<double> t = UniformTimeGrid(0.5, 3000.0);
  const TorqueProfile u = MultisineExcitation(t);
  std::vector<Eigen::Vector2d> torque;
  for (std::size_t k = 0; k < t.size(); ++k) torque.push_back({u.tau1[k], u.tau2[k]});
  ModelParameters<double> m = ToModel(Parameters::Paper());
  m.D = 6e-4;
  const State4d x0(0.01, 0.02, -0.03, 0.01);
  SensitivityLayout layout;
  layout.with_inertia_difference = true;
  const OutputTrajectory y = ComputeOutputTrajectory(m, x0, t, torque, 3, layout, true);
  ASSERT_TRUE(y.finite);
  ASSERT_EQ(y.jacobian.cols(), 12);
  for (int c = 0; c < 12; ++c) {
    double* q[12] = {&m.h, &m.Jy, &m.Jz, &m.k1, &m.k2, &m.k3, &m.k4, &m.D,
                     nullptr, nullptr, nullptr, nullptr};
    auto eval = [&](double delta) {
      ModelParameters<double> mm = m;
      State4d xx = x0;
      double* target = c < 8 ? &mm.h + (q[c] - &m.h) : &xx[c - 8];
      *target += delta;
      SensitivityLayout plain;
      plain.with_initial_state = false;
      plain.inertia_difference_is_Jy = false;
      return ComputeOutputTrajectory(mm, xx, t, torque, 3, plain, false).outputs;
    };
    const double value = c < 8 ? *q[c] : x0[c - 8];
    // D only enters through the small large-angle terms: a larger step keeps its
    // difference above rounding (their effect is quadratic in the angles, so exact).
    const double step = (c == 7 ? 1e-3 : 1e-6) * std::max(std::abs(value), 1e-3);
    const Eigen::VectorXd fd = (eval(step) - eval(-step)) / (2.0 * step);
    const double scale = fd.cwiseAbs().maxCoeff();
    EXPECT_LT((fd - y.jacobian.col(c)).cwiseAbs().maxCoeff(), 1e-5 * scale + 1e-12) << "column " << c;
  }
}

// Coulomb friction on a slow record (Quanser-like, 50 Hz, c/(v_s Jy) = 1440 s⁻¹): at the
// fit's automatic Jacobian substeps the Jet pass is stable and its sensitivities match
// central differences of the accurate double pass; at one step per sample — the nutation's
// own count, the fit's choice before the damping was counted — RK4 is unstable where
// the rates cross zero and the sensitivities are off by orders of magnitude (the gradients
// of 1e19 that stalled the Quanser fits).
TEST(OutputSensitivitiesTest, FrictionSensitivitiesAreStableAtTheAutomaticJacobianSubsteps) {
  Parameters p{0.116, 4.1e-3, 2.34e-2, 0.0, 1e-3, 0.0, 1e-3, std::nullopt};
  p.coulomb1 = 5.9e-3;
  p.coulomb2 = 3.1e-3;
  const std::vector<double> t = UniformTimeGrid(4.0, 50.0);
  std::vector<Eigen::Vector2d> torque;
  for (double tk : t) torque.push_back({0.012 * std::sin(2.0 * M_PI * 0.5 * tk), 0.01 * std::cos(2.0 * M_PI * 0.4 * tk)});
  const State4d x0 = State4d::Zero();
  SensitivityLayout layout;
  layout.extensions.Set(ModelExtension::kFriction);
  const std::vector<std::string> names = layout.ColumnNames();
  const int c1 = static_cast<int>(std::find(names.begin(), names.end(), "coulomb1") - names.begin());
  ASSERT_LT(c1, static_cast<int>(names.size()));
  auto outputs = [&](const Parameters& q) {
    SensitivityLayout plain;
    plain.with_initial_state = false;
    return ComputeOutputTrajectory(ToModel(q), x0, t, torque, 64, plain, false).outputs;
  };
  // Columns Jy and coulomb1 by central differences of the 64-substep pass.
  const double jy_step = 1e-6 * p.Jy, c_step = 1e-6 * *p.coulomb1;
  Parameters a = p, b = p;
  a.Jy += jy_step;
  b.Jy -= jy_step;
  const Eigen::VectorXd fd_jy = (outputs(a) - outputs(b)) / (2.0 * jy_step);
  a = p;
  b = p;
  *a.coulomb1 += c_step;
  *b.coulomb1 -= c_step;
  const Eigen::VectorXd fd_c = (outputs(a) - outputs(b)) / (2.0 * c_step);
  auto worst = [&](int substeps) {
    const OutputTrajectory y = ComputeOutputTrajectory(ToModel(p), x0, t, torque, substeps, layout, true);
    if (!y.finite) return std::numeric_limits<double>::infinity();
    return std::max((y.jacobian.col(1) - fd_jy).cwiseAbs().maxCoeff() / fd_jy.cwiseAbs().maxCoeff(),
                    (y.jacobian.col(c1) - fd_c).cwiseAbs().maxCoeff() / fd_c.cwiseAbs().maxCoeff());
  };
  const int automatic = AutomaticJacobianSubsteps(64, p, 0.02);
  EXPECT_GE(automatic, 12);  // λ Δt = 29 at 2.5 per step
  EXPECT_LT(worst(automatic), 0.05);
  EXPECT_GT(worst(1), 10.0);
  std::cout << "friction sensitivities: " << automatic << " substeps " << worst(automatic) << ", one " << worst(1)
            << " (relative to the largest)\n";
}

TEST(CramerRaoBoundTest, RejectsBadInput) {
  const TorqueProfile u = MultisineExcitation(UniformTimeGrid(0.1, 3000.0));
  EXPECT_THROW(CramerRaoBound(Parameters::Paper(), u, State4d::Zero(), 0.0), std::invalid_argument);
  Parameters bad = Parameters::Paper();
  bad.h = -1.0;
  EXPECT_THROW(CramerRaoBound(bad, u, State4d::Zero(), 1e-6), std::invalid_argument);
}

// No torque, at rest: nothing is excited, the information matrix is singular.
TEST(CramerRaoBoundTest, UnexcitedIsNotRegular) {
  TorqueProfile u = MultisineExcitation(UniformTimeGrid(0.5, 3000.0));
  std::fill(u.tau1.begin(), u.tau1.end(), 0.0);
  std::fill(u.tau2.begin(), u.tau2.end(), 0.0);
  const CramerRaoBoundResult r = CramerRaoBound(Parameters::Paper(), u, State4d::Zero(), 1e-6);
  EXPECT_FALSE(r.regular);
}

}  // namespace
}  // namespace hosmid
