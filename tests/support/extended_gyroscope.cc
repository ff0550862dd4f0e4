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
  return p;
}

}  // namespace hosmid::testing
