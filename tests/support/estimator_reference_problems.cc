#include "tests/support/estimator_reference_problems.h"

#include <cmath>
#include <map>
#include <memory>
#include <random>
#include <utility>

#include <fmt/format.h>
#include <unsupported/Eigen/MatrixFunctions>

#include "core/excitation.h"

namespace hosmid::testing {

const ReferenceProblem& PaperMultisine(double duration_s, double rate_hz) {
  static std::map<std::pair<double, double>, std::unique_ptr<ReferenceProblem>> cache;
  auto& slot = cache[{duration_s, rate_hz}];
  if (!slot) {
    slot = std::make_unique<ReferenceProblem>();
    slot->name = fmt::format("paper-multisine-{}s-{}Hz", duration_s, rate_hz);
    slot->truth = Parameters::Paper();
    const TorqueProfile u = MultisineExcitation(UniformTimeGrid(duration_s, rate_hz));
    slot->simulation = Simulate(slot->truth, u);
    slot->data = DatasetFromStates(slot->simulation.recording, slot->simulation.states,
                                   slot->simulation.accelerations, 2.5);
  }
  return *slot;
}

const ReferenceProblem& OtherGyroscopePulses() {
  static std::unique_ptr<ReferenceProblem> problem;
  if (!problem) {
    problem = std::make_unique<ReferenceProblem>();
    problem->name = "other-gyroscope-pulses";
    Parameters p;
    p.h = 0.3;
    p.Jy = 1.1e-3;
    p.Jz = 8e-4;
    p.k1 = 6e-3;
    p.k2 = 2e-3;
    p.k3 = 3e-3;
    p.k4 = 4.5e-3;
    problem->truth = p;
    const TorqueProfile u = PulseExcitation(UniformTimeGrid(6.0, 2000.0, 1.0));
    SimulationOptions options;
    options.initial_state = Eigen::Vector4d(2e-3, -0.01, -1e-3, 0.02);
    problem->simulation = Simulate(p, u, options);
    problem->data = DatasetFromStates(problem->simulation.recording, problem->simulation.states,
                                      problem->simulation.accelerations, 0.5);
  }
  return *problem;
}

DifferentiatedDataset LinearModelDataset(const Parameters& p, const TorqueProfile& u,
                                         const Eigen::Vector4d& initial_state) {
  const LinearModel model = Linearize(p);
  const double dt = (u.t.back() - u.t.front()) / static_cast<double>(u.size() - 1);
  Eigen::Matrix<double, 6, 6> augmented = Eigen::Matrix<double, 6, 6>::Zero();
  augmented.topLeftCorner<4, 4>() = model.A * dt;
  augmented.topRightCorner<4, 2>() = model.B * dt;
  const Eigen::Matrix<double, 6, 6> transition = augmented.exp();
  const Eigen::Matrix4d phi = transition.topLeftCorner<4, 4>();
  const Eigen::Matrix<double, 4, 2> gamma = transition.topRightCorner<4, 2>();
  Recording recording;
  recording.t = u.t;
  recording.tau1 = u.tau1;
  recording.tau2 = u.tau2;
  std::vector<State4d> states(u.size());
  std::vector<Eigen::Vector2d> accelerations(u.size());
  State4d x = initial_state;
  for (std::size_t k = 0; k < u.size(); ++k) {
    const Eigen::Vector2d torque(u.tau1[k], u.tau2[k]);
    states[k] = x;
    const State4d xdot = model.A * x + model.B * torque;
    accelerations[k] = Eigen::Vector2d(xdot[1], xdot[3]);
    recording.theta.push_back(x[0]);
    recording.psi.push_back(x[2]);
    x = phi * x + gamma * torque;
  }
  return DatasetFromStates(recording, states, accelerations, 0.0);
}

DifferentiatedDataset WithDerivativeNoise(const DifferentiatedDataset& data, double angle_sigma_rad,
                                          double rate_sigma_rad_s, double acceleration_sigma_rad_s2,
                                          std::uint64_t seed) {
  DifferentiatedDataset noisy = data;
  std::mt19937_64 generator(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (std::size_t k = 0; k < noisy.size(); ++k) {
    noisy.x[k][0] += angle_sigma_rad * normal(generator);
    noisy.x[k][1] += rate_sigma_rad_s * normal(generator);
    noisy.x[k][2] += angle_sigma_rad * normal(generator);
    noisy.x[k][3] += rate_sigma_rad_s * normal(generator);
    noisy.acceleration[k][0] += acceleration_sigma_rad_s2 * normal(generator);
    noisy.acceleration[k][1] += acceleration_sigma_rad_s2 * normal(generator);
  }
  return noisy;
}

double WorstRelativeError(const Parameters& estimate, const Parameters& truth) {
  const ParameterVector e = ToVector(estimate);
  const ParameterVector t = ToVector(truth);
  double worst = 0.0;
  for (int i = 0; i < 7; ++i) {
    const double r = std::abs(e[i] - t[i]) / std::abs(t[i]);
    if (!(r <= worst)) worst = r;  // NaN propagates as the worst
  }
  return worst;
}

std::string RelativeErrors(const Parameters& estimate, const Parameters& truth) {
  const ParameterVector e = ToVector(estimate);
  const ParameterVector t = ToVector(truth);
  std::string s;
  for (int i = 0; i < 7; ++i) {
    s += fmt::format("{}{} {:+.3e}", i ? ", " : "", kParameterNames[i], (e[i] - t[i]) / t[i]);
  }
  return s;
}

}  // namespace hosmid::testing
