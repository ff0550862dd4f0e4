#include "solvers/output_error_fit.h"

#include <chrono>
#include <cstdio>
#include <cstdlib>

#include <gtest/gtest.h>

#include "core/excitation.h"
#include "solvers/output_sensitivities.h"
#include "solvers/simulator.h"
#include <ctime>

namespace hosmid {
namespace {

OutputErrorData FromSimulation(const SimulationResult& sim) {
  OutputErrorData d;
  d.t = sim.recording.t;
  d.theta_measured = sim.recording.theta;
  d.psi_measured = sim.recording.psi;
  for (std::size_t k = 0; k < d.t.size(); ++k) d.torque.push_back({sim.recording.tau1[k], sim.recording.tau2[k]});
  return d;
}

TEST(OutputErrorFitTest, Explore) {
  const std::vector<double> t = UniformTimeGrid(10.0, 3000.0);
  const Parameters truth = Parameters::Paper();
  for (double noise : {0.0, 1e-6}) {
    SimulationOptions so;
    so.noise_sigma_rad = noise;
    const SimulationResult sim = Simulate(truth, MultisineExcitation(t), so);
    const OutputErrorData data = FromSimulation(sim);
    ParameterVector v = ToVector(truth);
    const double f[7] = {1.2, 0.8, 1.2, 0.8, 1.2, 0.8, 1.2};
    for (int i = 0; i < 7; ++i) v[i] *= f[i];
    const auto begin = std::chrono::steady_clock::now();
    OutputErrorFitOptions fo;
    if (const char* ft = std::getenv("FT")) fo.function_tolerance = std::atof(ft);
    if (const char* pt = std::getenv("PT")) fo.parameter_tolerance = std::atof(pt);
    const OutputErrorFitResult r = FitOutputError(data, FromVector(v), State4d::Zero(), fo);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
    std::printf("noise %g: %s %s it=%d time=%.3f cost %.3e -> %.3e sigma %.3e\n", noise, r.termination.c_str(), r.message.c_str(), r.iterations, s, r.initial_cost, r.final_cost, r.noise_sigma_rad);
    std::printf("  jac %d res %d solver %.3f jac %.3f cov %.3f\n", r.jacobian_evaluations, r.residual_evaluations, r.solver_time_s, r.jacobian_time_s, r.covariance_time_s);
    const ParameterVector e = ToVector(r.parameters);
    for (int i = 0; i < 7; ++i) {
      std::printf("  %s rel err %.3e", std::string(kParameterNames[i]).c_str(), e[i] / ToVector(truth)[i] - 1);
      if (r.standard_errors) std::printf(" se %.3e crlb %.3e  err/se %.2f", (*r.standard_errors)[i], (*r.crlb_standard_deviations)[i], (e[i] - ToVector(truth)[i]) / (*r.standard_errors)[i]);
      std::printf("\n");
    }
  }
}

}  // namespace
}  // namespace hosmid
namespace hosmid {
namespace {
TEST(OutputErrorFitTest, PassTiming) {
  const std::vector<double> t = UniformTimeGrid(10.0, 3000.0);
  const TorqueProfile u = MultisineExcitation(t);
  std::vector<Eigen::Vector2d> torque;
  for (std::size_t k = 0; k < t.size(); ++k) torque.push_back({u.tau1[k], u.tau2[k]});
  for (int m = 2; m <= 3; ++m) {
    for (bool d : {false, true}) {
      SensitivityLayout l;
      l.with_inertia_difference = d;
      l.inertia_difference_is_Jy = true;
      const std::clock_t c0 = std::clock();
      for (int r = 0; r < 5; ++r) ComputeOutputTrajectory(ToModel(Parameters::Paper()), State4d::Zero(), t, torque, m, l, true);
      const std::clock_t c1 = std::clock();
      for (int r = 0; r < 5; ++r) ComputeOutputTrajectory(ToModel(Parameters::Paper()), State4d::Zero(), t, torque, m, l, false);
      const std::clock_t c2 = std::clock();
      std::printf("m=%d N=%d jet %.4f s double %.4f s\n", m, l.size(), double(c1 - c0) / CLOCKS_PER_SEC / 5, double(c2 - c1) / CLOCKS_PER_SEC / 5);
    }
  }
}
}  // namespace
}  // namespace hosmid
