#include "tests/support/actuator_stand_ins.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace hosmid::testing {

HardwareRecordOptions ActuatorStandInOptions(const ActuatorStandIn& s) {
  HardwareRecordOptions o;
  o.parameters = s.parameters;
  o.excitation = HardwareExcitation::kMultisine;
  o.sampling.rate_hz = s.rate_hz;
  o.sampling.duration_s = s.duration_s;
  o.sampling.jitter_fraction = s.jitter_fraction;
  o.sampling.missed_sample_probability = s.missed_sample_probability;
  o.actuator.input_delay = s.input_delay_samples / s.rate_hz;
  o.actuator.tau1_gain = s.tau1_gain;
  o.actuator.tau2_gain = s.tau2_gain;
  o.actuator.tau1_command_limit = o.actuator.tau2_command_limit = 0.0;
  o.actuator.tau1_limit = o.actuator.tau2_limit = 0.0;
  o.sensor.quantum = 2.0 * std::numbers::pi / std::exp2(s.encoder_bits);
  o.sensor.noise_sigma = s.noise_sigma;
  o.seed = s.seed;
  if (s.tau1_limit_share > 0.0 || s.tau2_limit_share > 0.0) {
    const Recording unclipped = Generate(o).recording;
    double peak1 = 0.0, peak2 = 0.0;
    for (std::size_t k = 0; k < unclipped.size(); ++k) {
      peak1 = std::max(peak1, std::abs(unclipped.tau1[k]));
      peak2 = std::max(peak2, std::abs(unclipped.tau2[k]));
    }
    o.actuator.tau1_limit = s.tau1_limit_share * peak1;
    o.actuator.tau2_limit = s.tau2_limit_share * peak2;
  }
  return o;
}

}  // namespace hosmid::testing
