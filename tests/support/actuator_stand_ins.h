#ifndef HOSMID_TESTS_SUPPORT_ACTUATOR_STAND_INS_H_
#define HOSMID_TESTS_SUPPORT_ACTUATOR_STAND_INS_H_

// Hardware-like multisine records (solvers/hardware_record.h) with an actuator the tests
// choose: gains, the amplifier's limits at shares of the unclipped commands' peaks, a delay
// in samples, and an encoder; nothing clipped before logging.

#include "solvers/hardware_record.h"

namespace hosmid::testing {

struct ActuatorStandIn {
  Parameters parameters = Parameters::Paper();
  double rate_hz = 3000.0, duration_s = 10.0;
  double tau1_gain = 1.0, tau2_gain = 1.0;
  // The limits as shares of each channel's largest unclipped command (0: none).
  double tau1_limit_share = 0.0, tau2_limit_share = 0.0;
  double input_delay_samples = 0.0;
  double jitter_fraction = 0.0, missed_sample_probability = 0.0;
  double encoder_bits = 16.0;  // quantum 2π / 2^bits
  double noise_sigma = 1e-6;
  int seed = 1;
};

/// The options of the stand-in, its limits resolved from a first, unclipped record of the
/// same commands (open loop: the same seed gives the same commands).
HardwareRecordOptions ActuatorStandInOptions(const ActuatorStandIn& s);

}  // namespace hosmid::testing

#endif  // HOSMID_TESTS_SUPPORT_ACTUATOR_STAND_INS_H_
