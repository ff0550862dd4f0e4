// The fit problem's compressed residuals (solvers/internal/fit_problem.h, TrajectoryCost):
// Ceres sees m + 1 residuals r̃ and the (m + 1) × m Jacobian J̃ instead of the 2N × m
// problem; they must carry its cost, gradient and Gauss–Newton matrix (hence every
// Levenberg–Marquardt step), on one thread and on two, with excluded samples and with the
// predictor's residuals. The reference is the full problem from ComputeOutputTrajectory.

#include <cmath>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Dense>

#include "core/excitation.h"
#include "core/parameters.h"
#include "core/zoh_integrator.h"
#include "solvers/fit_coordinates.h"
#include "solvers/internal/fit_problem.h"
#include "solvers/output_error_fit.h"
#include "solvers/output_sensitivities.h"
#include "tests/support/threads_variable.h"

namespace hosmid {
namespace {

using internal::TrajectoryCost;
using testing::ThreadsVariable;

// 2 s at 500 Hz of the paper's gyroscope with offsets and friction, its measured angles
// the model's plus a sinusoid (so that the residuals are not zero), every 7th sample
// excluded.
OutputErrorData Data(const Parameters& p) {
  OutputErrorData d;
  d.t = UniformTimeGrid(2.0, 500.0);
  const TorqueProfile u = MultisineExcitation(d.t);
  for (std::size_t k = 0; k < d.t.size(); ++k) d.torque.push_back({u.tau1[k], u.tau2[k]});
  const std::vector<State4d> x = IntegrateHeldTorques(p, u, State4d::Zero(), 2);
  for (std::size_t k = 0; k < d.t.size(); ++k) {
    const double wobble = 2e-5 * std::sin(0.37 * static_cast<double>(k));
    d.theta_measured.push_back(x[k][0] + p.theta_offset.value_or(0.0) + wobble);
    d.psi_measured.push_back(x[k][2] + p.psi_offset.value_or(0.0) - wobble);
    d.excluded.push_back(k % 7 == 3 ? 1 : 0);
  }
  return d;
}

Parameters Truth() {
  Parameters p = Parameters::Paper();
  p.theta_offset = 2e-4;
  p.coulomb1 = 1e-4;
  return p;
}

struct Full {
  Eigen::VectorXd r;  // 2N residuals (excluded rows 0)
  Eigen::MatrixXd j;  // 2N × m, z coordinates
};

// The full problem at z from ComputeOutputTrajectory (the same model and substeps).
Full FullProblem(const OutputErrorData& d, const StartPoint& s, const Eigen::VectorXd& z, int substeps,
                 const PredictorInput* predictor) {
  Eigen::VectorXd q, dq_dz;
  s.coordinates.ToPhysical(z.data(), &q, &dq_dz);
  const OutputTrajectory y = ComputeOutputTrajectory(s.coordinates.Model(q), s.coordinates.InitialState(q), d.t,
                                                     d.torque, substeps, s.coordinates.layout, true, predictor);
  const auto rows = static_cast<Eigen::Index>(2 * d.size());
  Full f{Eigen::VectorXd(rows), Eigen::MatrixXd(rows, s.coordinates.size())};
  for (Eigen::Index row = 0; row < rows; ++row) {
    const std::size_t k = static_cast<std::size_t>(row / 2);
    const bool out = d.excluded[k] != 0;
    const double measured = row % 2 == 0 ? d.theta_measured[k] : d.psi_measured[k];
    f.r[row] = out ? 0.0 : y.outputs[static_cast<std::size_t>(row)] - measured;
    f.j.row(row) = out ? Eigen::RowVectorXd::Zero(f.j.cols()) : Eigen::RowVectorXd(y.jacobian.row(row) * dq_dz.asDiagonal());
  }
  return f;
}

void ExpectSameProblem(const TrajectoryCost& cost, const Full& full, const Eigen::VectorXd& z) {
  const int m = static_cast<int>(z.size());
  ASSERT_EQ(cost.num_residuals(), m + 1);
  Eigen::VectorXd r(m + 1);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> j(m + 1, m);
  const double* parameters[1] = {z.data()};
  double* jacobians[1] = {j.data()};
  ASSERT_TRUE(cost.Evaluate(parameters, r.data(), jacobians));
  const double scale = full.j.norm();
  EXPECT_NEAR(r.squaredNorm(), full.r.squaredNorm(), 1e-12 * full.r.squaredNorm());
  EXPECT_LE((j.transpose() * r - full.j.transpose() * full.r).norm(), 1e-10 * scale * full.r.norm());
  const Eigen::MatrixXd normal = full.j.transpose() * full.j;
  EXPECT_LE((j.transpose() * j - normal).norm(), 1e-12 * normal.norm());
  // A step's model cost: ‖r̃ + J̃δ‖ = ‖r + Jδ‖.
  const Eigen::VectorXd step = Eigen::VectorXd::LinSpaced(m, -1e-3, 2e-3);
  EXPECT_NEAR((r + j * step).norm(), (full.r + full.j * step).norm(), 1e-10 * full.r.norm());
  // The cost alone (a trial point): ‖r‖ in the first entry.
  Eigen::VectorXd cost_only(m + 1);
  ASSERT_TRUE(cost.Evaluate(parameters, cost_only.data(), nullptr));
  EXPECT_NEAR(cost_only.norm(), full.r.norm(), 1e-12 * full.r.norm());
  EXPECT_EQ(cost_only.tail(m).norm(), 0.0);
}

TEST(TrajectoryCostTest, CompressedResidualsCarryTheFullProblem) {
  const Parameters truth = Truth();
  const OutputErrorData d = Data(truth);
  OutputErrorFitOptions options;
  options.extensions = ModelStructure::Parse("offsets,friction");
  FitRecord record;
  record.data = &d;
  Parameters start = truth;
  start.Jy *= 1.05;
  start.k2 *= 0.9;
  const StartPoint s = MakeStartPoint(record, start, options);
  for (const char* threads : {"1", "2"}) {
    ThreadsVariable v(threads);
    SCOPED_TRACE(threads);
    // Equal substeps (the Jet pass's own residuals) and fewer Jacobian substeps (the
    // residual pass's).
    for (int jacobian_substeps : {2, 1}) {
      SCOPED_TRACE(jacobian_substeps);
      const TrajectoryCost cost(d, 0, d.size(), s.coordinates, 2, jacobian_substeps);
      const Full exact = FullProblem(d, s, s.z, 2, nullptr);
      const Full cheap = FullProblem(d, s, s.z, jacobian_substeps, nullptr);
      // The residuals at 2 substeps, the sensitivities at the Jacobian passes' count.
      ExpectSameProblem(cost, Full{exact.r, cheap.j}, s.z);
    }
  }
}

TEST(TrajectoryCostTest, CompressedPredictorResidualsCarryTheFullProblem) {
  const Parameters truth = Truth();
  const OutputErrorData d = Data(truth);
  OutputErrorFitOptions options;
  options.extensions = ModelStructure::Parse("offsets,friction");
  options.noise_model = NoiseModel::kProcess;
  FitRecord record;
  record.data = &d;
  const StartPoint s = MakeStartPoint(record, truth, options);
  ASSERT_TRUE(s.coordinates.layout.with_disturbance);
  std::vector<double> measured;
  for (std::size_t k = 0; k < d.size(); ++k) measured.insert(measured.end(), {d.theta_measured[k], d.psi_measured[k]});
  Eigen::VectorXd q, dq_dz;
  s.coordinates.ToPhysical(s.z.data(), &q, &dq_dz);
  PredictorInput predictor;
  predictor.measured = measured.data();
  predictor.excluded = d.excluded.data();
  predictor.disturbance = s.coordinates.Disturbance(q);
  predictor.sample_time_s = (d.t.back() - d.t.front()) / static_cast<double>(d.size() - 1);
  for (const char* threads : {"1", "2"}) {
    ThreadsVariable v(threads);
    SCOPED_TRACE(threads);
    const TrajectoryCost cost(d, 0, d.size(), s.coordinates, 2, 2);
    ExpectSameProblem(cost, FullProblem(d, s, s.z, 2, &predictor), s.z);
  }
}

}  // namespace
}  // namespace hosmid
