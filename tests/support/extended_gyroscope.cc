#include "tests/support/extended_gyroscope.h"

#include "core/model_structure.h"

namespace hosmid::testing {

Parameters ExtendedPaperGyroscope(std::string_view groups) {
  const ModelStructure s = ModelStructure::Parse(groups);
  Parameters p = Parameters::Paper();
  if (s.Has(ModelExtension::kOffsets)) {
    p.theta_offset = 2e-3;
    p.psi_offset = -1.5e-3;
  }
  if (s.Has(ModelExtension::kBias)) {
    p.tau1_bias = 1e-5;
    p.tau2_bias = -8e-6;
  }
  if (s.Has(ModelExtension::kFriction)) {
    p.coulomb1 = 1e-4;
    p.coulomb2 = 1e-4;
  }
  if (s.Has(ModelExtension::kLag)) p.actuator_lag = 5e-4;
  // A leading delay of 0.36 samples at 3 kHz, gains 15 % off, limits at 60–70 % of the
  // multisine's peak command (1e-2 N·m).
  if (s.Has(ModelExtension::kDelay)) p.input_delay = -1.2e-4;
  if (s.Has(ModelExtension::kGain)) {
    p.tau1_gain = 0.85;
    p.tau2_gain = 1.15;
  }
  if (s.Has(ModelExtension::kSaturation)) {
    p.tau1_limit = 6e-3;
    p.tau2_limit = 7e-3;
  }
  return p;
}

}  // namespace hosmid::testing
