#pragma once
// Internal: the replay's transcendental functions in IEEE double arithmetic only, so that a
// replay gives the same bits on every x86-64 processor (integration.arithmetic "portable").
//
// Why: glibc picks an FMA or a plain variant of sin, cos and pow when it is loaded, and the two
// differ in about 6 of 10,000 results (measured: 2e6 arguments, GLIBC_TUNABLES=
// glibc.cpu.hwcaps=-AVX2,-FMA against the default on this machine). A replay makes about 200,000
// sin/cos pairs and 6,000 step-size roots, so its last bits, and with them fields that the
// verifier compares to 1e-9 (dopri5's largest error estimate moves by 1e-6 relative), depended on
// the processor: a certificate synthesised on a machine with FMA was REJECTED by `verify` on one
// without (tests/test_portable_arithmetic.py). Certificates that record no arithmetic were made
// with the C library's functions and are replayed with them (Arithmetic::Libm).
//
// Here the arithmetic is IEEE double only: no tables, no libm call on the common path, and no FMA
// (the core is compiled with -ffp-contract=off, CMakeLists.txt, so not even a -mfma build fuses
// a product into a sum). It is also faster: one reduction serves sin and cos, which were the
// largest item of a campaign's profile (31 % of `helisynth clear`), and sin_cos2 takes two
// arguments in SSE2's two lanes (phi and theta; the reference's channels in pairs).
//
// sin_cos: x = n pi/2 + y with |y| <= pi/4 (about); n = round(x 2/pi) by adding and subtracting
// 1.5 2^52; y + yy = x - n P1 - n P1t in the Cody-Waite manner, P1 = pi/2 to 33 bits (so n P1 is
// exact for |n| < 2^20 and x - n P1 is exact by Sterbenz's lemma) and P1t = pi/2 - P1 rounded;
// yy carries the rounding of y. sin y and cos y from their Taylor series through y^17 and y^18
// (truncation below 2^-62 relative on |y| <= pi/4), evaluated in Estrin's scheme; cos y as
// w + ((1 - w) - y^2/2 + ...) with w = 1 - y^2/2, which recovers the rounding of w. The
// quadrant n mod 4 then swaps and negates. Accuracy (tests/test_portable_math.cpp, against the
// x87 long-double sinl, cosl): below 0.9 ulp on |x| <= 1.6e6 (glibc's: below 0.52 ulp).
// Handed to std::sin and std::cos, which are then the only libm calls: |x| > 1.6e6, NaN and
// infinities, and x within 1e-3 of a non-zero multiple of pi/2 (where the reduction's absolute
// error, below 1e-20, would be a large part of a small sin or cos); these are rare in a replay
// (the attitude angles are far below 1.6e6 and the reference's arguments pass such points only
// occasionally), so those calls' results still come from libm. sin(-0) = -0, as std::sin gives.
//
// inverse_root(x, k) = x^(-1/k), k = 3 or 5, for Odeint's step-size control (it calls
// pow(err, -1/3) and pow(err, -1/5)): x = m 2^e split exactly (frexp), e = k q + r, a guess
// within 3 % for t = m 2^r, four Newton steps y <- y + y (1 - t y^k) / k (the error squares at
// each, so the guess's 3 % is far below an ulp after three), then the exact scaling by 2^-q.
// Below 1.3 ulp against powl (tests/test_portable_math.cpp, whose bound is 3 ulp).
#include <cmath>

#include "helisynth/closed_loop.hpp"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace helisynth::loop {

namespace sincos_detail {

// (sin y - y) / (y z), z = y^2: -1/3! + z/5! - ... + z^7/17!.
// T is double, or SSE2's __m128d with GCC's vector operators (sin_cos2): the same IEEE operations
// in the same order in each lane, so the two give the same bits.
template <typename T>
T sin_series(T z, T z2, T z4) {
  constexpr double c0 = -1.0 / 6, c1 = 1.0 / 120, c2 = -1.0 / 5040, c3 = 1.0 / 362880,
                   c4 = -1.0 / 39916800, c5 = 1.0 / 6227020800, c6 = -1.0 / 1307674368000,
                   c7 = 1.0 / 355687428096000;
  return ((c0 + c1 * z) + z2 * (c2 + c3 * z)) + z4 * ((c4 + c5 * z) + z2 * (c6 + c7 * z));
}

// (cos y - 1 + z/2) / z^2, z = y^2: 1/4! - z/6! + ... - z^7/18!.
template <typename T>
T cos_series(T z, T z2, T z4) {
  constexpr double d0 = 1.0 / 24, d1 = -1.0 / 720, d2 = 1.0 / 40320, d3 = -1.0 / 3628800,
                   d4 = 1.0 / 479001600, d5 = -1.0 / 87178291200, d6 = 1.0 / 20922789888000,
                   d7 = -1.0 / 6402373705728000;
  return ((d0 + d1 * z) + z2 * (d2 + d3 * z)) + z4 * ((d4 + d5 * z) + z2 * (d6 + d7 * z));
}

// cos y + correction, with w = 1 - z/2's rounding recovered: 1 - w is exact (Sterbenz), and so
// is (1 - w) - z/2 (a difference of two numbers within a factor of two).
template <typename T>
T cos_kernel(T z, T z2, T z4, T correction) {
  const T hz = 0.5 * z, w = 1.0 - hz;
  return w + (((1.0 - w) - hz) + (z2 * cos_series(z, z2, z4) + correction));
}

constexpr double kQuarterPi = 0x1.921fb54442d18p-1;
constexpr double kLargest = 1.6e6;  // n below 2^20, so n P1 is exact
constexpr double kTwoOverPi = 0x1.45f306dc9c883p-1;
constexpr double kP1 = 0x1.921fb544p0;          // pi/2 to 33 bits
constexpr double kP1t = 0x1.0b4611a626331p-34;  // pi/2 - kP1
constexpr double kRound = 0x1.8p52;             // adding it rounds to an integer
constexpr double kNearMultiple = 1e-3;          // |y| below it (n != 0): std::sin and std::cos

}  // namespace sincos_detail

/// s = sin x, c = cos x (see the top of this file for the method and its accuracy).
inline void sin_cos(double x, double& s, double& c) {
  using namespace sincos_detail;
  const double ax = std::fabs(x);
  if (ax <= kQuarterPi) {
    if (x == 0.0) {  // sin(+-0) = +-0: the series' correction would be +0 and turn -0 into +0
      s = x;
      c = 1.0;
      return;
    }
    const double z = x * x, z2 = z * z, z4 = z2 * z2;
    s = x + x * (z * sin_series(z, z2, z4));
    c = cos_kernel(z, z2, z4, 0.0);
    return;
  }
  if (!(ax <= kLargest)) {
    s = std::sin(x);
    c = std::cos(x);
    return;
  }
  const double n = (x * kTwoOverPi + kRound) - kRound;
  const double r = x - n * kP1, w = n * kP1t;
  const double y = r - w, yy = (r - y) - w;
  if (std::fabs(y) < kNearMultiple) {
    s = std::sin(x);
    c = std::cos(x);
    return;
  }
  const double z = y * y, z2 = z * z, z4 = z2 * z2;
  // sin(y + yy) = sin y + yy cos y and cos(y + yy) = cos y - yy sin y to well below an ulp.
  const double sy = y + (y * (z * sin_series(z, z2, z4)) + yy * (1.0 - 0.5 * z));
  const double cy = cos_kernel(z, z2, z4, -y * yy);
  switch (static_cast<long>(n) & 3) {
    case 0:
      s = sy;
      c = cy;
      break;
    case 1:
      s = cy;
      c = -sy;
      break;
    case 2:
      s = -sy;
      c = -cy;
      break;
    default:
      s = -cy;
      c = sy;
      break;
  }
}

/// sin and cos of x0 and x1 at once: s[i], c[i] are sin_cos(xi)'s bits. Both lanes take
/// sin_cos's reduced-argument route with SSE2's lane operations (the same IEEE operations in the
/// same order); for |x| <= pi/4, n = 0 makes that route sin_cos's unreduced one to the bit (y = x,
/// yy = +0, whose terms add +-0 to non-zero values). Zeros, |x| > 1.6e6, NaN and the points
/// near a multiple of pi/2 are left to sin_cos itself, both lanes.
inline void sin_cos2(double x0, double x1, double* s, double* c) {
#if defined(__SSE2__)
  using namespace sincos_detail;
  const __m128d x = _mm_set_pd(x1, x0);
  const __m128d sign = _mm_set1_pd(-0.0);
  const __m128d ax = _mm_andnot_pd(sign, x);
  const __m128d usual = _mm_and_pd(_mm_cmple_pd(ax, _mm_set1_pd(kLargest)), _mm_cmpneq_pd(x, _mm_setzero_pd()));
  const __m128d small = _mm_cmple_pd(ax, _mm_set1_pd(kQuarterPi));
  const __m128d n = _mm_andnot_pd(small, (x * kTwoOverPi + kRound) - kRound);
  const __m128d r = x - n * kP1, w = n * kP1t;
  const __m128d y = r - w, yy = (r - y) - w;
  const __m128d near = _mm_andnot_pd(small, _mm_cmplt_pd(_mm_andnot_pd(sign, y), _mm_set1_pd(kNearMultiple)));
  if (_mm_movemask_pd(usual) != 3 || _mm_movemask_pd(near) != 0) {
    sin_cos(x0, s[0], c[0]);
    sin_cos(x1, s[1], c[1]);
    return;
  }
  const __m128d z = y * y, z2 = z * z, z4 = z2 * z2;
  const __m128d sy = y + (y * (z * sin_series(z, z2, z4)) + yy * (1.0 - 0.5 * z));
  const __m128d cy = cos_kernel(z, z2, z4, _mm_xor_pd(y, sign) * yy);
  // The quadrant n mod 4 of each lane as a 64-bit mask: odd swaps sin and cos, bit 1 negates.
  const __m128i q = _mm_shuffle_epi32(_mm_cvtpd_epi32(n), _MM_SHUFFLE(1, 1, 0, 0));
  const __m128i one = _mm_set1_epi32(1), two = _mm_set1_epi32(2);
  const __m128d odd = _mm_castsi128_pd(_mm_cmpeq_epi32(_mm_and_si128(q, one), one));
  const __m128d s_neg = _mm_castsi128_pd(_mm_cmpeq_epi32(_mm_and_si128(q, two), two));
  const __m128d c_neg = _mm_castsi128_pd(_mm_cmpeq_epi32(_mm_and_si128(_mm_add_epi32(q, one), two), two));
  const __m128d sv = _mm_or_pd(_mm_and_pd(odd, cy), _mm_andnot_pd(odd, sy));
  const __m128d cv = _mm_or_pd(_mm_and_pd(odd, sy), _mm_andnot_pd(odd, cy));
  _mm_storeu_pd(s, _mm_xor_pd(sv, _mm_and_pd(s_neg, sign)));
  _mm_storeu_pd(c, _mm_xor_pd(cv, _mm_and_pd(c_neg, sign)));
#else
  sin_cos(x0, s[0], c[0]);
  sin_cos(x1, s[1], c[1]);
#endif
}

/// sin and cos in a replay's arithmetic: the portable functions above, or the C library's (how
/// replays were made before integration.arithmetic). The one place that chooses between them.
inline void sin_cos(double x, double& s, double& c, Arithmetic arithmetic) {
  if (arithmetic == Arithmetic::Portable) {
    sin_cos(x, s, c);
  } else {
    s = std::sin(x);
    c = std::cos(x);
  }
}
inline void sin_cos2(double x0, double x1, double* s, double* c, Arithmetic arithmetic) {
  if (arithmetic == Arithmetic::Portable) {
    sin_cos2(x0, x1, s, c);
  } else {
    sin_cos(x0, s[0], c[0], arithmetic);
    sin_cos(x1, s[1], c[1], arithmetic);
  }
}

/// x^(-1/k) for k = 3 or 5 and x > 0 (see the top of this file); 0 for x = +inf.
inline double inverse_root(double x, int k) {
  if (!(x > 0.0) || !std::isfinite(x)) return x == HUGE_VAL ? 0.0 : std::nan("");
  int e = 0;
  const double m = std::frexp(x, &e);  // x = m 2^e, m in [0.5, 1)
  int q = e / k, r = e % k;
  if (r < 0) {
    r += k;
    --q;
  }
  const double t = std::ldexp(m, r);  // x = t 2^(k q), exact
  // Guess: m^(-1/k) linear between m = 1/2 and m = 1, times 2^(-r/k).
  static constexpr double kStep3[3] = {1.0, 0.7937005259840998, 0.6299605249474366};
  static constexpr double kStep5[5] = {1.0, 0.8705505632961241, 0.757858283255199, 0.6597539553864471,
                                       0.5743491774985174};
  const double top = k == 3 ? 1.2599210498948732 : 1.148698354997035;  // 2^(1/k)
  double y = (1.0 + (top - 1.0) * (2.0 - 2.0 * m)) * (k == 3 ? kStep3[r] : kStep5[r]);
  for (int i = 0; i < 4; ++i) {
    double p = t;
    for (int j = 0; j < k; ++j) p *= y;
    y = y + y * ((1.0 - p) / k);
  }
  return std::ldexp(y, -q);
}

}  // namespace helisynth::loop
