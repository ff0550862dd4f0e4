#ifndef HOSMID_CORE_SIN_COS_H_
#define HOSMID_CORE_SIN_COS_H_

// sin θ and cos θ together, for the model's right-hand side (core/dynamics.h): every RK4
// step of every pass evaluates them four times, and glibc's sincos (which saves, sets and
// restores the rounding mode on each call) was a sixth of identify's time. This is the
// classic fdlibm scheme, written out here: θ reduced to r ∈ [−π/4, π/4] by the nearest
// multiple n of π/2 (Cody–Waite, π/2 in three parts, exact products for |n| < 2^20), then
// the minimax polynomials of fdlibm's __kernel_sin / __kernel_cos on r (≤ 1 ulp there),
// the quadrant from n mod 4. |θ| ≥ kSinCosReductionLimit and non-finite θ take std::sin,
// std::cos. tests/core/sin_cos_test.cc holds it within 2 ulp of libm over ±1e5 rad (1 ulp
// on ±π/4), exact at 0, odd and even as sin and cos are.
//
// For a dual number (a type with a value `a` and a derivative vector `v`, as ceres::Jet),
// the value's pair comes from the same double path and the derivatives by the chain rule,
// so a Jet pass integrates bit for bit the values of the double pass
// (solvers/output_sensitivities.h relies on it).

#include <cmath>
#include <cstdint>

namespace hosmid {

inline constexpr double kSinCosReductionLimit = 1e5;  // rad

namespace sin_cos_internal {

// fdlibm k_sin.c: sin r ≈ r + r³ (S1 + r² (S2 + … + r² S6)) on |r| ≤ π/4.
inline double KernelSin(double x) {
  constexpr double S1 = -1.66666666666666324348e-01, S2 = 8.33333333332248946124e-03,
                   S3 = -1.98412698298579493134e-04, S4 = 2.75573137070700676789e-06,
                   S5 = -2.50507602534068634195e-08, S6 = 1.58969099521155010221e-10;
  const double z = x * x;
  const double w = z * z;
  const double r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
  const double v = z * x;
  return x + v * (S1 + z * r);
}

// fdlibm k_cos.c (FreeBSD's form): cos r ≈ 1 − r²/2 + r⁴ (C1 + … + r¹⁰ C6) on |r| ≤ π/4,
// 1 − r²/2 summed so that its rounding error is carried.
inline double KernelCos(double x) {
  constexpr double C1 = 4.16666666666666019037e-02, C2 = -1.38888888888741095749e-03,
                   C3 = 2.48015872894767294178e-05, C4 = -2.75573143513906633035e-07,
                   C5 = 2.08757232129817482790e-09, C6 = -1.13596475577881948265e-11;
  const double z = x * x;
  const double w = z * z;
  const double r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
  const double hz = 0.5 * z;
  const double one_minus = 1.0 - hz;
  return one_minus + (((1.0 - one_minus) - hz) + z * r);
}

}  // namespace sin_cos_internal

/// *s = sin x, *c = cos x (the scheme above).
inline void SinCos(double x, double* s, double* c) {
  using namespace sin_cos_internal;
  constexpr double kPiOver4 = 0.78539816339744830962;
  if (std::fabs(x) <= kPiOver4) {
    *s = KernelSin(x);
    *c = KernelCos(x);
    return;
  }
  if (!(std::fabs(x) < kSinCosReductionLimit)) {  // large or not finite
    *s = std::sin(x);
    *c = std::cos(x);
    return;
  }
  // fdlibm e_rem_pio2.c: 2/π, and π/2 as pio2_1 + pio2_2 + pio2_2t (33 + 33 + 53 bits).
  constexpr double kTwoOverPi = 6.36619772367581382433e-01;
  constexpr double kPio2_1 = 1.57079632673412561417e+00;
  constexpr double kPio2_2 = 6.07710050630396597660e-11;
  constexpr double kPio2_2t = 2.02226624879595063154e-21;
  // n = nearest integer to x 2/π (|n| < 2^17: the shift by 1.5·2^52 rounds it exactly in
  // the default rounding mode).
  constexpr double kShift = 6755399441055744.0;  // 1.5 · 2^52
  const double n = (x * kTwoOverPi + kShift) - kShift;
  const double r = ((x - n * kPio2_1) - n * kPio2_2) - n * kPio2_2t;
  const double sr = KernelSin(r), cr = KernelCos(r);
  switch (static_cast<std::int64_t>(n) & 3) {
    case 0: *s = sr; *c = cr; break;
    case 1: *s = cr; *c = -sr; break;
    case 2: *s = -sr; *c = -cr; break;
    default: *s = -cr; *c = sr; break;
  }
}

/// sin x and cos x for the model's scalars: double, a dual number (value from the double
/// path, derivatives by the chain rule), or any other type with sin and cos.
template <typename T>
void SinCos(const T& x, T* s, T* c) {
  if constexpr (requires { x.a; x.v; }) {
    double sa = 0.0, ca = 0.0;
    SinCos(static_cast<double>(x.a), &sa, &ca);
    *s = T(sa, ca * x.v);
    *c = T(ca, -sa * x.v);
  } else {
    using std::cos;
    using std::sin;
    *s = sin(x);
    *c = cos(x);
  }
}

}  // namespace hosmid

#endif  // HOSMID_CORE_SIN_COS_H_
