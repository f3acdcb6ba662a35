#pragma once
// Internal: the replay's hot path in plain doubles: the products with f1 = blockdiag(1, H),
// its inverse and the matrices built from them, written out.
//
// Why plain doubles: Eigen reads a 3-vector inside a 4- or 8-vector (tail<3>(), segment<3>(5))
// with 16-byte loads that straddle two earlier 16-byte stores, which the processor cannot
// forward from its store buffer; in the replay those stalls were most of the controller's
// time. The results are stored in pairs (store_pair) for the same reason. Why written out: f1 and f1^-1 have ones and structural zeros outside H's lower-right
// 2 x 2 part, and d alpha / d x1 and (d alpha / d x1) f1 are blockdiag(1 x 1, 3 x 3), so most
// terms of their 4 x 4 products are exact zeros.
//
// The order of the additions is the one Eigen 3.4's fixed-size products used before (a
// column-major M v adds k = 0, 1, 2, 3 in turn; a transposed M^T v adds (0 + 2) + (1 + 3), two
// SSE2 lanes reduced at the end; a Matrix3d times a 3-vector adds rows 0 and 1 in turn and row 2
// as a + (b + c)), with the zero terms left out. With no FMA contraction (x86-64 without -mfma),
// x + 0 = x and 1 x = x, so each result is bit for bit the plain Eigen expression's, the sign of
// an exact zero aside: bench/check_replay_identity.sh compares whole replays of the two.
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "loop/plant.hpp"

namespace helisynth::loop {

/// p[0] = a, p[1] = b as one 16-byte store where SSE2 has one, so that the 16-byte loads with
/// which Eigen and Odeint read the results soon after are forwarded (two 8-byte stores are not).
inline void store_pair(double* p, double a, double b) {
#if defined(__SSE2__)
  _mm_storeu_pd(p, _mm_set_pd(b, a));
#else
  p[0] = a;
  p[1] = b;
#endif
}

/// The four values into a 4-vector, as two pairs.
inline void store4(Vec4& v, const double* x) {
  store_pair(v.data(), x[0], x[1]);
  store_pair(v.data() + 2, x[2], x[3]);
}

/// w x (J w) of three doubles.
inline void gyroscopic(const Vec3& J, const double* w, double* out) {
  const double jw0 = J(0) * w[0], jw1 = J(1) * w[1], jw2 = J(2) * w[2];
  out[0] = w[1] * jw2 - w[2] * jw1;
  out[1] = w[2] * jw0 - w[0] * jw2;
  out[2] = w[0] * jw1 - w[1] * jw0;
}

/// f2(x2) = (0, -J^-1 (w x J w)) of four doubles.
inline void f2(const Vec3& J, const double* x2, double* out) {
  double g[3];
  gyroscopic(J, x2 + 1, g);
  out[0] = 0.0;
  for (int i = 0; i < 3; ++i) out[1 + i] = -g[i] / J(i);
}

/// H(Omega) v, v of three doubles (Euler rates from body rates).
inline void h_times(const Trig& tr, const double* v, double* out) {
  out[0] = (v[0] + tr.h12 * v[1]) + tr.h13 * v[2];
  out[1] = tr.cphi * v[1] + -tr.sphi * v[2];
  out[2] = tr.h32 * v[1] + tr.h33 * v[2];
}

/// f1 v.
inline void f1_times(const Trig& tr, const double* v, double* out) {
  out[0] = v[0];
  h_times(tr, v + 1, out + 1);
}

/// f1^T v.
inline void f1_transpose_times(const Trig& tr, const double* v, double* out) {
  out[0] = v[0];
  out[1] = v[1];
  out[2] = tr.cphi * v[2] + (tr.h12 * v[1] + tr.h32 * v[3]);
  out[3] = -tr.sphi * v[2] + (tr.h13 * v[1] + tr.h33 * v[3]);
}

/// f1^-1 v = blockdiag(1, H^-1) v (f1_inverse_of).
inline void f1_inverse_times(const Trig& tr, const double* v, double* out) {
  out[0] = v[0];
  out[1] = v[1] + -tr.stheta * v[3];
  out[2] = tr.cphi * v[2] + (tr.sphi * tr.ctheta) * v[3];
  out[3] = -tr.sphi * v[2] + (tr.cphi * tr.ctheta) * v[3];
}

/// A matrix blockdiag(b00, B) with B 3 x 3 (rows and columns 1..3 of the 4 x 4 form).
struct BlockDiagonal {
  double b00;
  double B[3][3];
  /// M v.
  void times(const double* v, double* out) const {
    out[0] = b00 * v[0];
    for (int i = 0; i < 3; ++i) out[1 + i] = (B[i][0] * v[1] + B[i][1] * v[2]) + B[i][2] * v[3];
  }
  /// M^T v.
  void transpose_times(const double* v, double* out) const {
    out[0] = b00 * v[0];
    for (int j = 0; j < 3; ++j) out[1 + j] = B[1][j] * v[2] + (B[0][j] * v[1] + B[2][j] * v[3]);
  }
  /// M f1, again block diagonal.
  BlockDiagonal times_f1(const Trig& tr) const {
    BlockDiagonal A;
    A.b00 = b00;
    for (int i = 0; i < 3; ++i) {
      A.B[i][0] = B[i][0];
      A.B[i][1] = (B[i][0] * tr.h12 + B[i][1] * tr.cphi) + B[i][2] * tr.h32;
      A.B[i][2] = (B[i][0] * tr.h13 + B[i][1] * -tr.sphi) + B[i][2] * tr.h33;
    }
    return A;
  }
  /// The 4 x 4 matrix.
  Mat4 matrix() const {
    Mat4 M = Mat4::Zero();
    M(0, 0) = b00;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) M(1 + i, 1 + j) = B[i][j];
    return M;
  }
};

/// A general 4 x 4 matrix times v, in Eigen's order.
inline void mat4_times(const Mat4& M, const double* v, double* out) {
  for (int i = 0; i < 4; ++i) out[i] = ((M(i, 0) * v[0] + M(i, 1) * v[1]) + M(i, 2) * v[2]) + M(i, 3) * v[3];
}

}  // namespace helisynth::loop
