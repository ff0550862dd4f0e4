#include "core/dynamics.h"

#include <cmath>

namespace hosmid {

LinearModel Linearize(const Parameters& p) {
  LinearModel m;
  // Eq. 7: row 2 is pitch acceleration, row 4 yaw acceleration.
  m.A << 0.0, 1.0, 0.0, 0.0,                      //
      -p.k1 / p.Jy, -p.k2 / p.Jy, 0.0, -p.h / p.Jy,  //
      0.0, 0.0, 0.0, 1.0,                         //
      0.0, p.h / p.Jz, -p.k3 / p.Jz, -p.k4 / p.Jz;
  m.B << 0.0, 0.0,  //
      1.0 / p.Jy, 0.0,  //
      0.0, 0.0,         //
      0.0, 1.0 / p.Jz;
  return m;
}

double NutationFrequency(const Parameters& p) { return p.h / std::sqrt(p.Jy * p.Jz); }

double KineticEnergy(const State4d& x, const Parameters& p) {
  const double s = std::sin(x[0]);
  return 0.5 * p.Jy * x[1] * x[1] + 0.5 * (p.Jz - p.inertia_difference() * s * s) * x[3] * x[3];
}

}  // namespace hosmid
