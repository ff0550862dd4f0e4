#include "tests/support/differentiator_records.h"

#include <cmath>

#include "core/excitation.h"

namespace hosmid::testing {

SimulationResult SimulatedMultisine(const Parameters& p, double duration_s, double rate_hz,
                                    double noise, unsigned seed, const State4d& x0) {
  SimulationOptions options;
  options.noise_sigma_rad = noise;
  options.seed = seed;
  options.initial_state = x0;
  return Simulate(p, MultisineExcitation(UniformTimeGrid(duration_s, rate_hz)), options);
}

Parameters AnotherGyroscope() {
  Parameters p;
  p.h = 0.3;
  p.Jy = 1.1e-3;
  p.Jz = 1.4e-3;
  p.D = p.Jy;
  p.k1 = 6e-3;
  p.k2 = 2e-3;
  p.k3 = 5e-3;
  p.k4 = 2.5e-3;
  return p;
}

TruthWindow ScoredWindow(const SimulationResult& truth) {
  const double tau = truth.recording.sample_time_s();
  return {static_cast<std::size_t>(std::lround(1.0 / tau)),
          truth.recording.size() - static_cast<std::size_t>(std::lround(0.5 / tau))};
}

TruthWindow MiddleEightyPercent(const SimulationResult& truth) {
  const std::size_t n = truth.recording.size();
  return {n / 10, n - n / 10};
}

double RelativeTruthError(const std::vector<double>& estimate, const SimulationResult& truth,
                          int channel, int derivative) {
  return RelativeTruthError(estimate, truth, channel, derivative, ScoredWindow(truth));
}

double RelativeTruthError(const std::vector<double>& estimate, const SimulationResult& truth,
                          int channel, int derivative, const TruthWindow& w) {
  double e = 0.0, f = 0.0;
  for (std::size_t k = w.begin; k < w.end; ++k) {
    const double exact = derivative == 1 ? truth.states[k][1 + 2 * channel]
                                         : truth.accelerations[k][channel];
    e += (estimate[k] - exact) * (estimate[k] - exact);
    f += exact * exact;
  }
  return std::sqrt(e / f);
}

double TruthError(const DifferentiatedDataset& d, const SimulationResult& truth) {
  double log_sum = 0.0;
  for (int channel = 0; channel < 2; ++channel) {
    std::vector<double> rate(d.size()), acceleration(d.size());
    for (std::size_t k = 0; k < d.size(); ++k) {
      rate[k] = d.x[k][1 + 2 * channel];
      acceleration[k] = d.acceleration[k][channel];
    }
    log_sum += std::log(RelativeTruthError(rate, truth, channel, 1)) +
               std::log(RelativeTruthError(acceleration, truth, channel, 2));
  }
  return std::exp(log_sum / 4.0);
}

}  // namespace hosmid::testing
