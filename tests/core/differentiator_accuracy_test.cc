// Accuracy targets of the differentiators on the SPEC §4 default excitation (issue 3
// "Targets"), simulated at 3 kHz with the CVODE truth simulator. Each test prints its
// figures; docs/differentiators.md tabulates them.

#include <cmath>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "core/differentiate_recording.h"
#include "core/differentiator.h"
#include "core/excitation.h"
#include "core/parameters.h"
#include "solvers/simulator.h"

namespace hosmid {
namespace {

// Simulations are shared between tests (keyed by noise level and excitation).
const SimulationResult& DefaultRecord(double noise_sigma_rad, const std::string& excitation = "multisine",
                                      double rate_hz = 3000.0, double duration_s = 10.0) {
  static std::map<std::string, SimulationResult> cache;
  const std::string key = fmt::format("{}/{}/{}/{}", noise_sigma_rad, excitation, rate_hz, duration_s);
  auto it = cache.find(key);
  if (it == cache.end()) {
    SimulationOptions options;
    options.noise_sigma_rad = noise_sigma_rad;
    options.seed = 7;
    const Parameters p = Parameters::Paper();
    it = cache.emplace(key, Simulate(p, MakeExcitation(excitation, UniformTimeGrid(duration_s, rate_hz), p),
                                     options)).first;
  }
  return it->second;
}

struct Errors {
  double rate = 0.0;          // relative RMS of [θ̇, ψ̇], both channels pooled
  double acceleration = 0.0;  // relative RMS of [θ̈, ψ̈]
};

// The derivatives that a differentiator of the sampled angles can see. With torques
// zero-order held, θ̈ jumps by J_k = θ̈(t_k+) − θ̈(t_k−) = Δτ/J at every sample, and the
// samples lie on a smooth curve θ_s with (double-integrator analysis, see
// docs/differentiators.md) θ̇_s(t_k) = θ̇(t_k) + (τ/12) J_k and θ̈_s(t_k) = ½(θ̈(t_k−) + θ̈(t_k+)).
struct SmoothTruth {
  std::vector<Eigen::Vector2d> rate, acceleration;
};
SmoothTruth SmoothEquivalent(const SimulationResult& truth) {
  const Recording& r = truth.recording;
  const ModelParameters<double> m = ToModel(Parameters::Paper());
  const double tau = r.sample_time_s();
  SmoothTruth s;
  for (std::size_t k = 0; k < r.size(); ++k) {
    const Eigen::Vector2d right = truth.accelerations[k];
    const Eigen::Vector2d left =
        k == 0 ? right : Accelerations(truth.states[k], r.tau1[k - 1], r.tau2[k - 1], m);
    const Eigen::Vector2d rate(truth.states[k][1], truth.states[k][3]);
    // Jump of the jerk: the directional derivative of the accelerations along the jump
    // of ẋ = [θ̇, θ̈, ψ̇, ψ̈] (only θ̈, ψ̈ jump).
    const State4d jump(0.0, right[0] - left[0], 0.0, right[1] - left[1]);
    const double h = 1.0;
    const Eigen::Vector2d jerk_jump =
        (Accelerations<double>(truth.states[k] + h * jump, r.tau1[k], r.tau2[k], m) -
         Accelerations<double>(truth.states[k] - h * jump, r.tau1[k], r.tau2[k], m)) /
        (2.0 * h);
    s.rate.push_back(rate + tau / 12.0 * (right - left));
    s.acceleration.push_back(0.5 * (left + right) + tau / 12.0 * jerk_jump);
  }
  return s;
}

// Relative RMS errors over [begin, valid_end) with begin = max(valid_begin, t0 + skip).
Errors RelativeErrors(const DifferentiatedDataset& d, const SimulationResult& truth, double skip_s) {
  const SmoothTruth smooth = SmoothEquivalent(truth);
  const std::size_t begin = std::max(d.valid_begin, FirstIndexAfter(d.t, skip_s));
  double e_rate = 0, n_rate = 0, e_acc = 0, n_acc = 0;
  for (std::size_t k = begin; k < d.valid_end; ++k) {
    for (int c = 0; c < 2; ++c) {
      const double rate = smooth.rate[k][c];
      e_rate += std::pow(d.x[k][2 * c + 1] - rate, 2);
      n_rate += rate * rate;
      const double acc = smooth.acceleration[k][c];
      e_acc += std::pow(d.acceleration[k][c] - acc, 2);
      n_acc += acc * acc;
    }
  }
  return {std::sqrt(e_rate / n_rate), std::sqrt(e_acc / n_acc)};
}

Errors RunOnDefault(const DifferentiatorOptions& o, double noise, const std::string& excitation = "multisine",
           double skip_s = 2.5) {
  const SimulationResult& truth = DefaultRecord(noise, excitation);
  const DifferentiatedDataset d = DifferentiateRecording(truth.recording, o);
  const Errors e = RelativeErrors(d, truth, skip_s);
  std::cout << fmt::format("  {:<70} noise {:g}: rates {:.3e}, accelerations {:.3e}, valid [{}, {})\n",
                           d.differentiator, noise, e.rate, e.acceleration, d.valid_begin, d.valid_end);
  return e;
}

TEST(DifferentiatorAccuracyTest, Sweep) {
  for (double L : {1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9}) {
    DifferentiatorOptions o;
    o.order = 5;
    o.lipschitz = L;
    RunOnDefault(o, 0.0);
  }
  for (double L : {10., 30., 100., 300., 1000., 3000.}) {
    DifferentiatorOptions o;
    o.order = 3;
    o.lipschitz = L;
    RunOnDefault(o, 1e-6);
  }
}
TEST(DifferentiatorAccuracyTest, Explore) {
  for (int order : {2, 3, 4, 5, 6}) {
    for (auto disc : {Discretization::kTaylor, Discretization::kEuler}) {
      DifferentiatorOptions o;
      o.order = order;
      o.discretization = disc;
      RunOnDefault(o, 0.0);
    }
  }
  for (int order : {2, 3, 4, 5}) {
    DifferentiatorOptions o;
    o.order = order;
    RunOnDefault(o, 1e-6);
    o.mode = DifferentiationMode::kForwardBackward;
    RunOnDefault(o, 1e-6);
    o.mode = DifferentiationMode::kCausal;
    o.name = "filtering";
    for (int nf : {1, 2, 3}) {
      if (order + nf > 7) continue;
      o.filtering_order = nf;
      RunOnDefault(o, 1e-6);
    }
  }
  DifferentiatorOptions sg;
  sg.name = "savitzky-golay";
  RunOnDefault(sg, 0.0);
  RunOnDefault(sg, 1e-6);
  sg.name = "central-difference";
  RunOnDefault(sg, 0.0);
  RunOnDefault(sg, 1e-6);
}

}  // namespace
}  // namespace hosmid
namespace hosmid {
namespace {
TEST(DifferentiatorAccuracyTest, Diagnose) {
  const SimulationResult& truth = DefaultRecord(0.0);
  const Recording& r = truth.recording;
  const ModelParameters<double> m = ToModel(Parameters::Paper());
  DifferentiatorOptions o;
  o.name = "central-difference";
  for (const std::string name : {"central-difference", "levant"}) {
    o.name = name;
    o.order = 4;
    const DifferentiatedDataset d = DifferentiateRecording(r, o);
    double er = 0, nr = 0, eright = 0, eleft = 0, emid = 0, na = 0, jr = 0, jj = 0;
    for (std::size_t k = 7500; k + 1 < r.size(); ++k) {
      const double rate = truth.states[k][1];
      er += std::pow(d.x[k][1] - rate, 2);
      nr += rate * rate;
      const double right = truth.accelerations[k][0];
      const double left = Accelerations(truth.states[k], r.tau1[k - 1], r.tau2[k - 1], m)[0];
      eright += std::pow(d.acceleration[k][0] - right, 2);
      eleft += std::pow(d.acceleration[k][0] - left, 2);
      emid += std::pow(d.acceleration[k][0] - 0.5 * (left + right), 2);
      na += right * right;
      jr += (d.x[k][1] - rate) * (right - left);
      jj += (right - left) * (right - left);
    }
    std::cout << fmt::format("{}: rate {:.3e}; acc vs right {:.3e} left {:.3e} mid {:.3e}; rate err / jump {:.4e} (tau {:.4e})\n", name,
                             std::sqrt(er / nr), std::sqrt(eright / na), std::sqrt(eleft / na),
                             std::sqrt(emid / na), jr / jj, r.sample_time_s());
  }
}
}  // namespace
}  // namespace hosmid
