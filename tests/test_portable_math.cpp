// The replay's portable arithmetic (src/loop/portable_math.hpp) against independent references:
// sin_cos against glibc's x87 long-double sinl and cosl (64-bit significands, so their own error
// is about 2^-11 of a double's ulp), inverse_root against powl.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "loop/portable_math.hpp"

namespace {

using helisynth::loop::inverse_root;
using helisynth::loop::sin_cos;
using helisynth::loop::sin_cos2;

// |computed - reference| in units of the double ulp at the reference.
double ulp_error(double computed, long double reference) {
  const double r = static_cast<double>(reference);
  const double ulp = std::nextafter(std::fabs(r), std::numeric_limits<double>::infinity()) - std::fabs(r);
  return static_cast<double>(std::fabs(static_cast<long double>(computed) - reference) / ulp);
}

struct Worst {
  double sin_ulp = 0.0, cos_ulp = 0.0;
};

Worst worst_over(double lo, double hi, int count, std::uint64_t seed) {
  std::mt19937_64 gen(seed);
  std::uniform_real_distribution<double> draw(lo, hi);
  Worst w;
  for (int i = 0; i < count; ++i) {
    const double x = draw(gen);
    double s = 0.0, c = 0.0;
    sin_cos(x, s, c);
    w.sin_ulp = std::max(w.sin_ulp, ulp_error(s, sinl(static_cast<long double>(x))));
    w.cos_ulp = std::max(w.cos_ulp, ulp_error(c, cosl(static_cast<long double>(x))));
  }
  return w;
}

TEST(SinCos, BelowOneUlpOnEveryRange) {
  // The attitude's angles, the reference's arguments over long horizons, up to the reduction's
  // limit 1.6e6; each range drawn symmetric about 0.
  const double ranges[] = {1e-8, 0.1, 0.785, 2.0, 10.0, 100.0, 1e4, 1.6e6};
  std::uint64_t seed = 1;
  for (const double r : ranges) {
    const Worst w = worst_over(-r, r, 400000, seed++);
    EXPECT_LT(w.sin_ulp, 0.9) << "|x| <= " << r;
    EXPECT_LT(w.cos_ulp, 0.9) << "|x| <= " << r;
  }
}

TEST(SinCos, QuadrantsAroundMultiplesOfHalfPi) {
  // Both sides of k pi/2 for k = -40 .. 40, where the quadrant changes (and the reduction rounds
  // n either way), including points handed to std::sin within 1e-3.
  const long double half_pi = 1.57079632679489661923132169163975144L;
  for (int k = -40; k <= 40; ++k) {
    for (const double d : {-0.3, -1e-2, -1.1e-3, -9e-4, -1e-9, 1e-9, 9e-4, 1.1e-3, 1e-2, 0.3, 0.78}) {
      const double x = static_cast<double>(k * half_pi) + d;
      double s = 0.0, c = 0.0;
      sin_cos(x, s, c);
      EXPECT_LT(ulp_error(s, sinl(static_cast<long double>(x))), 0.9) << "x = " << x;
      EXPECT_LT(ulp_error(c, cosl(static_cast<long double>(x))), 0.9) << "x = " << x;
    }
  }
}

TEST(SinCos, SignedZerosAndSpecialValues) {
  double s = 1.0, c = 0.0;
  sin_cos(-0.0, s, c);
  EXPECT_EQ(s, 0.0);
  EXPECT_TRUE(std::signbit(s));  // sin(-0) = -0, as IEEE 754 and std::sin give
  EXPECT_EQ(c, 1.0);
  sin_cos(0.0, s, c);
  EXPECT_FALSE(std::signbit(s));
  EXPECT_EQ(c, 1.0);
  for (const double x : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                         -std::numeric_limits<double>::infinity()}) {
    sin_cos(x, s, c);
    EXPECT_TRUE(std::isnan(s)) << x;
    EXPECT_TRUE(std::isnan(c)) << x;
  }
  // The smallest subnormal and a tiny normal: sin x = x, cos x = 1 exactly.
  for (const double x : {std::numeric_limits<double>::denorm_min(), -1e-200}) {
    sin_cos(x, s, c);
    EXPECT_EQ(s, x);
    EXPECT_EQ(c, 1.0);
  }
}

TEST(SinCos, BeyondTheReductionItIsStdSinCos) {
  // |x| > 1.6e6 and a point within 1e-3 of a multiple of pi/2 are handed to libm: equal bits.
  for (const double x : {1.6000001e6, -3e7, 1e300, 3.14159265358979}) {
    double s = 0.0, c = 0.0;
    sin_cos(x, s, c);
    EXPECT_EQ(s, std::sin(x)) << x;
    EXPECT_EQ(c, std::cos(x)) << x;
  }
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// sin_cos2's lanes are sin_cos, bit for bit (memcmp: the signs of zeros too), on random pairs
// from every range, on the special values of either lane, and around the quadrant boundaries
// and the fallback thresholds.
TEST(SinCos2, EachLaneIsSinCosBitForBit) {
  std::mt19937_64 gen(11);
  std::vector<double> xs;
  for (const double r : {1e-300, 1e-8, 0.5, 0.785398163397448, 0.7853981633974484, 2.0, 10.0, 1e4, 1.6e6, 1.7e6}) {
    std::uniform_real_distribution<double> draw(-r, r);
    for (int i = 0; i < 40000; ++i) xs.push_back(draw(gen));
    xs.push_back(r);
    xs.push_back(-r);
    xs.push_back(std::nextafter(r, 0.0));
  }
  const long double half_pi = 1.57079632679489661923132169163975144L;
  for (int k = -9; k <= 9; ++k) {
    for (const double d : {-1.0000001e-3, -0.99999e-3, 0.0, 0.99999e-3, 1.0000001e-3, 0.785398, -0.785398}) {
      xs.push_back(static_cast<double>(k * half_pi) + d);
    }
  }
  for (const double v : {0.0, -0.0, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                         -std::numeric_limits<double>::infinity(), std::numeric_limits<double>::denorm_min(), 1e300}) {
    xs.push_back(v);
  }
  std::uniform_int_distribution<std::size_t> pick(0, xs.size() - 1);
  for (std::size_t i = 0; i < xs.size() + 200000; ++i) {
    const double a = i < xs.size() ? xs[i] : xs[pick(gen)], b = xs[pick(gen)];
    double s[2], c[2], sa, ca, sb, cb;
    sin_cos2(a, b, s, c);
    sin_cos(a, sa, ca);
    sin_cos(b, sb, cb);
    ASSERT_TRUE(same_bits(s[0], sa) && same_bits(c[0], ca)) << "x0 = " << a << " (x1 = " << b << ")";
    ASSERT_TRUE(same_bits(s[1], sb) && same_bits(c[1], cb)) << "x1 = " << b << " (x0 = " << a << ")";
  }
}

TEST(InverseRoot, WithinThreeUlpOfPowl) {
  // Odeint's step control asks err^(-1/3) for err > 1 and err^(-1/5) for err in [5^-5, 0.5);
  // drawn log-uniformly over wider ranges, and at powers of two (where the split e = k q + r
  // changes r).
  std::mt19937_64 gen(7);
  std::uniform_real_distribution<double> exponent(-40.0, 40.0);
  for (const int k : {3, 5}) {
    double worst = 0.0;
    for (int i = 0; i < 400000; ++i) {
      const double x = std::exp2(exponent(gen));
      const long double reference = powl(static_cast<long double>(x), -1.0L / k);
      worst = std::max(worst, ulp_error(inverse_root(x, k), reference));
    }
    for (int e = -60; e <= 60; ++e) {
      const double x = std::ldexp(1.0, e);
      worst = std::max(worst, ulp_error(inverse_root(x, k), powl(static_cast<long double>(x), -1.0L / k)));
    }
    EXPECT_LT(worst, 3.0) << "k = " << k;
  }
  // +inf gives 0 (as pow does: Odeint's step control reads an infinite error estimate so), and a
  // negative argument NaN.
  EXPECT_EQ(inverse_root(std::numeric_limits<double>::infinity(), 3), 0.0);
  EXPECT_TRUE(std::isnan(inverse_root(-1.0, 5)));
}

}  // namespace
