#ifndef HOSMID_TESTS_SUPPORT_ULPS_H_
#define HOSMID_TESTS_SUPPORT_ULPS_H_

// What the tests of core/sin_cos.h and core/tanh.h (fast libm replacements) share: the
// distance of a value from libm's in units in the last place, its worst over random
// arguments, and a minimal dual number
// (the `a`, `v` members the kernels' dual paths look for, as ceres::Jet has them).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

#include <Eigen/Core>

namespace hosmid::testing {

/// |value − reference| in units in the last place of the reference (0 when equal).
inline double Ulps(double value, double reference) {
  if (value == reference) return 0.0;
  const double ulp = std::nextafter(std::fabs(reference), std::numeric_limits<double>::infinity()) - std::fabs(reference);
  return std::fabs(value - reference) / ulp;
}

/// The largest error(x) over `samples` draws of x uniform in [lo, hi) (std::mt19937(seed)).
template <typename Error>
double WorstOverUniform(double lo, double hi, int samples, std::uint32_t seed, const Error& error) {
  std::mt19937 g(seed);
  std::uniform_real_distribution<double> x_of(lo, hi);
  double worst = 0.0;
  for (int i = 0; i < samples; ++i) worst = std::max(worst, error(x_of(g)));
  return worst;
}

/// A minimal dual number: value a, derivatives v.
struct Dual {
  double a;
  Eigen::Vector2d v;
  Dual() = default;
  Dual(double value, const Eigen::Vector2d& derivative) : a(value), v(derivative) {}
};

}  // namespace hosmid::testing

#endif  // HOSMID_TESTS_SUPPORT_ULPS_H_
