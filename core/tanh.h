#ifndef HOSMID_CORE_TANH_H_
#define HOSMID_CORE_TANH_H_

// tanh x for the Coulomb friction of the model's right-hand side (core/dynamics.h): every
// RK4 stage of every pass of a friction fit evaluates it twice, and glibc's tanh (through
// expm1) was a third of such a fit's time. For |x| < 0.625 the rational approximation
// x + x³ P(x²)/Q(x²) of Moshier's Cephes library (degrees 2 and 3); for 0.625 ≤ |x| < 22,
// 1 − 2/(e^{2|x|} + 1) with the sign of x (no cancellation there: e^{2|x|} ≥ 3.49); beyond,
// ±1 (tanh is 1 in double precision); below 2^-27, x itself. tests/core/tanh_test.cc
// holds it within 2 ulp of libm over ±30, odd, exact at 0, NaN for NaN.
//
// For a dual number (a type with a value `a` and a derivative vector `v`, as ceres::Jet) the
// value comes from the same double path and the derivative is (1 − tanh²) v, as Ceres'
// own tanh has it: a Jet pass integrates bit for bit the values of the double pass
// (solvers/output_sensitivities.h relies on it).

#include <cmath>

namespace hosmid {

inline double Tanh(double x) {
  const double a = std::fabs(x);
  if (std::isnan(x)) return x;
  if (!(a < 22.0)) return std::copysign(1.0, x);
  // Below 2^-27 the correction x³/3 is under half an ulp of x: x is tanh x rounded (and
  // keeps the sign of a zero).
  if (a < 0x1p-27) return x;
  if (a >= 0.625) {
    const double s = std::exp(2.0 * a);
    return std::copysign(1.0 - 2.0 / (s + 1.0), x);
  }
  const double z = x * x;
  const double p = (-9.64399179425052238628e-1 * z - 9.92877231001918586564e1) * z - 1.61468768441708447952e3;
  const double q = ((z + 1.12811678491632931402e2) * z + 2.23548839060100448583e3) * z + 4.84406305325125486048e3;
  return x + x * z * (p / q);
}

template <typename T>
T Tanh(const T& x) {
  if constexpr (requires { x.a; x.v; }) {
    const double t = Tanh(static_cast<double>(x.a));
    return T(t, (1.0 - t * t) * x.v);
  } else {
    using std::tanh;
    return tanh(x);
  }
}

}  // namespace hosmid

#endif  // HOSMID_CORE_TANH_H_
