// Eq. 31: Jy, Jz by Newton–Raphson with the row identification inside the loop.

#include "estimators/inertia_newton_raphson.h"

#include <gtest/gtest.h>

#include "core/dynamics.h"
#include "core/excitation.h"
#include "tests/support/estimator_reference_problems.h"

namespace hosmid {
namespace {

// Eq. 7 simulated exactly: with the true h, f(Jy) = 0 exactly at the true Jy.
const EquationErrorData& LinearWindow() {
  static const EquationErrorData window = [] {
    const TorqueProfile u = MultisineExcitation(UniformTimeGrid(4.0, 3000.0));
    return ExtractValidWindow(
        testing::LinearModelDataset(Parameters::Paper(), u, Eigen::Vector4d(1e-3, 0, -2e-3, 0)));
  }();
  return window;
}

TEST(InertiaNewtonRaphsonTest, ConvergesToTheTrueInertiasInAFewIterations) {
  const Parameters truth = Parameters::Paper();
  for (double start_factor : {0.7, 1.3, 1.9}) {
    InertiaNewtonRaphson::Options options;
    options.initial_Jy_kg_m2 = start_factor * truth.Jy;
    options.initial_Jz_kg_m2 = start_factor * truth.Jz;
    const InertiaNewtonRaphson::Result r = InertiaNewtonRaphson(options).Run(LinearWindow(), truth.h);
    ASSERT_EQ(r.status.code, StatusCode::kSuccess) << r.status.message;
    EXPECT_NEAR(r.Jy / truth.Jy, 1.0, 1e-9) << "start ×" << start_factor;
    EXPECT_NEAR(r.Jz / truth.Jz, 1.0, 1e-9) << "start ×" << start_factor;
    // Quadratic convergence (the paper: about four iterations); ×1.9 is near the edge of
    // the basin (0, 2 J*) and needs a few more.
    const int limit = start_factor < 1.5 ? 7 : 10;
    EXPECT_LE(r.iterations_Jy, limit) << "start ×" << start_factor;
    EXPECT_LE(r.iterations_Jz, limit) << "start ×" << start_factor;
    EXPECT_GE(r.iterations_Jy, 2);
    // Row 2 at the root carries the structure of Eq. 7: a24 = −h/Jy, a21 = −k1/Jy.
    EXPECT_NEAR(r.row2[3], -truth.h / truth.Jy, 1e-8 * truth.h / truth.Jy);
    EXPECT_NEAR(r.row2[0], -truth.k1 / truth.Jy, 1e-6 * truth.k1 / truth.Jy);
    EXPECT_NEAR(r.row4[1], truth.h / truth.Jz, 1e-8 * truth.h / truth.Jz);
  }
}

TEST(InertiaNewtonRaphsonTest, DampedStepsRecoverFromAStartOutsideTheBasin) {
  // From 5× the root a plain Newton step lands at a negative inertia; the step is halved.
  const Parameters truth = Parameters::Paper();
  InertiaNewtonRaphson::Options options;
  options.initial_Jy_kg_m2 = 5 * truth.Jy;
  options.initial_Jz_kg_m2 = 5 * truth.Jz;
  const InertiaNewtonRaphson::Result r = InertiaNewtonRaphson(options).Run(LinearWindow(), truth.h);
  ASSERT_EQ(r.status.code, StatusCode::kSuccess) << r.status.message;
  EXPECT_NEAR(r.Jy / truth.Jy, 1.0, 1e-9);
  EXPECT_NEAR(r.Jz / truth.Jz, 1.0, 1e-9);
}

TEST(InertiaNewtonRaphsonTest, AutomaticStartConverges) {
  const Parameters truth = Parameters::Paper();
  const InertiaNewtonRaphson::Result r =
      InertiaNewtonRaphson(InertiaNewtonRaphson::Options{}).Run(LinearWindow(), truth.h);
  ASSERT_EQ(r.status.code, StatusCode::kSuccess) << r.status.message;
  EXPECT_NEAR(r.Jy / truth.Jy, 1.0, 1e-9);
  EXPECT_NEAR(r.Jz / truth.Jz, 1.0, 1e-9);
  EXPECT_GT(r.initial_Jy, 0.0);
}

TEST(InertiaNewtonRaphsonTest, IterationLimitIsReportedAsNotConverged) {
  const Parameters truth = Parameters::Paper();
  InertiaNewtonRaphson::Options options;
  options.initial_Jy_kg_m2 = 1.8 * truth.Jy;
  options.initial_Jz_kg_m2 = 1.8 * truth.Jz;
  options.max_iterations = 1;
  const InertiaNewtonRaphson::Result r = InertiaNewtonRaphson(options).Run(LinearWindow(), truth.h);
  EXPECT_EQ(r.status.code, StatusCode::kNotConverged) << r.status.message;
  EXPECT_TRUE(r.status.usable());
  EXPECT_NE(r.status.message.find("iteration limit reached"), std::string::npos)
      << r.status.message;
  EXPECT_EQ(r.iterations_Jy, 1);
}

TEST(InertiaNewtonRaphsonTest, ConstantStatesAreInsufficientExcitation) {
  EquationErrorData w = LinearWindow();
  w.psi.setZero();
  const InertiaNewtonRaphson::Result r =
      InertiaNewtonRaphson(InertiaNewtonRaphson::Options{}).Run(w, 0.44);
  EXPECT_EQ(r.status.code, StatusCode::kInsufficientExcitation);
  EXPECT_NE(r.status.message.find("psi"), std::string::npos) << r.status.message;
}

}  // namespace
}  // namespace hosmid
