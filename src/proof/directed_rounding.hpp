#pragma once
// Internal: directed rounding from round-to-nearest, for the rigorous checks (rigorous.cpp,
// verify.cpp). Each helper computes fl(a op b), recovers the sign of the exact error with an
// error-free transformation, and steps one ulp only when fl went the wrong way. Exact
// operations stay exact (1 * 1 - 1 is exactly 0), which the infinite-radius case of
// prove_infeasible relies on. next_up of a nearest-rounded result is >= the exact value in
// every case, including gradual underflow, which is why it is the fallback.
//
// They need IEEE binary64 in round-to-nearest (the default) and no value-changing optimisation
// (-ffast-math would void the proofs; FMA contraction is harmless: it removes roundings, it
// never adds any).
#include <cmath>
#include <limits>

namespace helisynth::detail {

inline constexpr double kInf = std::numeric_limits<double>::infinity();
inline constexpr double kUnitRoundoff = 0x1p-53;                           // u
inline constexpr double kEta = std::numeric_limits<double>::denorm_min();  // 2^-1074
// From this magnitude down, the rounding error of a product, quotient or square root may
// not be representable, so the helpers below widen by one ulp without looking at its sign.
inline constexpr double kTiny = 0x1p-900;

inline double next_up(double x) { return std::nextafter(x, kInf); }

inline double add_up(double a, double b) {
  const double s = a + b;
  if (!std::isfinite(s)) return s;
  const double bv = s - a;
  const double err = (a - (s - bv)) + (b - bv);  // TwoSum: a + b = s + err exactly
  return err > 0.0 ? next_up(s) : s;
}
inline double add_down(double a, double b) { return -add_up(-a, -b); }

inline double mul_up(double a, double b) {
  const double p = a * b;
  if (!std::isfinite(p) || a == 0.0 || b == 0.0) return p;
  if (std::fabs(p) < kTiny) return next_up(p);
  return std::fma(a, b, -p) > 0.0 ? next_up(p) : p;  // fma gives ab - p exactly here
}
inline double mul_down(double a, double b) { return -mul_up(-a, b); }

inline double div_up(double a, double b) {  // b finite and nonzero
  const double q = a / b;
  if (!std::isfinite(q) || a == 0.0) return q;
  if (std::fabs(q) < kTiny || std::fabs(a) < kTiny) return next_up(q);
  const double r = std::fma(-q, b, a);  // a - qb exactly; a/b - q = r/b
  return (r != 0.0 && ((r > 0.0) == (b > 0.0))) ? next_up(q) : q;
}
inline double div_down(double a, double b) { return -div_up(-a, b); }

inline double sqrt_up(double x) {
  const double s = std::sqrt(x);
  if (!std::isfinite(s) || x <= 0.0) return s;
  if (x < kTiny) return next_up(s);
  return std::fma(-s, s, x) > 0.0 ? next_up(s) : s;
}

/// gamma_k = k u / (1 - k u) (Higham eq. (3.8)), rounded up; k < 2^53.
inline double gamma_up(long long k) {
  const double ku = static_cast<double>(k) * kUnitRoundoff;  // exact for k < 2^53
  return div_up(ku, add_down(1.0, -ku));
}

}  // namespace helisynth::detail
