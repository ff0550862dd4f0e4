#ifndef HOSMID_TESTS_SUPPORT_DIFFERENTIATOR_RECORDS_H_
#define HOSMID_TESTS_SUPPORT_DIFFERENTIATOR_RECORDS_H_

// Simulated records with their true rates and accelerations, and truth scores, for the
// tests that rank differentiators (best_order_test, kalman_tuning_test,
// auto_differentiator_test).

#include <cstddef>
#include <vector>

#include "core/differentiated_dataset.h"
#include "core/parameters.h"
#include "solvers/simulator.h"

namespace hosmid::testing {

/// The docs/conventions.md §4 multisine with the states (true rates, accelerations).
SimulationResult SimulatedMultisine(const Parameters& p, double duration_s, double rate_hz,
                                    double noise, unsigned seed, const State4d& x0);

/// The held-out "another gyroscope" of docs/differentiators.md (nutation 38 Hz).
Parameters AnotherGyroscope();

/// The scored window of the truth errors: from 1 s after the start to 0.5 s before the end.
struct TruthWindow {
  std::size_t begin = 0, end = 0;
};
TruthWindow ScoredWindow(const SimulationResult& truth);
/// The window the tunings of core/kalman_tuning.h score: the record without 10 % at each end.
TruthWindow MiddleEightyPercent(const SimulationResult& truth);

/// Relative RMS error of one channel's (0 θ, 1 ψ) rate or acceleration estimate
/// (derivative 1 or 2) over `window` (ScoredWindow when absent), the accelerations against
/// the right-limit truth.
double RelativeTruthError(const std::vector<double>& estimate, const SimulationResult& truth,
                          int channel, int derivative);
double RelativeTruthError(const std::vector<double>& estimate, const SimulationResult& truth,
                          int channel, int derivative, const TruthWindow& window);

/// Geometric mean of the relative RMS errors of θ̇, ψ̇, θ̈, ψ̈ (RelativeTruthError).
double TruthError(const DifferentiatedDataset& d, const SimulationResult& truth);

}  // namespace hosmid::testing

#endif  // HOSMID_TESTS_SUPPORT_DIFFERENTIATOR_RECORDS_H_
