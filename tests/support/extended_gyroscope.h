#ifndef HOSMID_TESTS_SUPPORT_EXTENDED_GYROSCOPE_H_
#define HOSMID_TESTS_SUPPORT_EXTENDED_GYROSCOPE_H_

// The paper's gyroscope with the model extensions of `groups` ("offsets,friction", …) at
// the sizes of the real-records study: sensor offsets 2e-3 / −1.5e-3 rad, torque biases
// 1e-5 / −8e-6 N·m, Coulomb friction 1e-4 N·m on each gimbal, a 0.5 ms actuator lag.

#include <string_view>

#include "core/parameters.h"

namespace hosmid::testing {

Parameters ExtendedPaperGyroscope(std::string_view groups);

}  // namespace hosmid::testing

#endif  // HOSMID_TESTS_SUPPORT_EXTENDED_GYROSCOPE_H_
