#include "core/zoh_integrator.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include <gtest/gtest.h>

#include "core/excitation.h"
#include "solvers/simulator.h"

namespace hosmid {
namespace {

// Worst |θ − θ_truth|, |ψ − ψ_truth| over the record, rad.
double WorstAngleError(const std::vector<State4d>& states, const SimulationResult& truth) {
  double worst = 0.0;
  EXPECT_EQ(states.size(), truth.states.size());
  for (std::size_t k = 0; k < std::min(states.size(), truth.states.size()); ++k) {
    worst = std::max({worst, std::abs(states[k][0] - truth.states[k][0]),
                      std::abs(states[k][2] - truth.states[k][2])});
  }
  return worst;
}

struct Case {
  const char* name;
  TorqueProfile profile;
  Parameters parameters;
  State4d x0;
};

TEST(ZohIntegratorTest, MeasureAccuracyAgainstCvode) {
  const std::vector<double> t = UniformTimeGrid(10.0, 3000.0);
  const Parameters p = Parameters::Paper();
  std::vector<Case> cases;
  cases.push_back({"multisine-rest", MultisineExcitation(t), p, State4d::Zero()});
  cases.push_back({"multisine-moving", MultisineExcitation(t), p, State4d(0.01, 0.05, -0.02, -0.05)});
  cases.push_back({"large-deflection", LargeDeflectionExcitation(t, p), p, State4d::Zero()});
  cases.push_back({"pulses", PulseExcitation(t), p, State4d::Zero()});
  for (const Case& c : cases) {
    SimulationOptions so;
    so.initial_state = c.x0;
    const SimulationResult truth = Simulate(c.parameters, c.profile, so);
    for (int m = 1; m <= 4; ++m) {
      const double e = WorstAngleError(IntegrateHeldTorques(c.parameters, c.profile, c.x0, m), truth);
      std::printf("%s substeps=%d worst=%.3e\n", c.name, m, e);
    }
  }
}

}  // namespace
}  // namespace hosmid
