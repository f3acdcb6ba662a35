// M2 of MODEL.md section 4a: the largest sigma_max(d f2/d w)^2 over a body-rate box, bounded
// so that floating-point rounding can only make it larger.
#include "helisynth/lipschitz.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "formats/format.hpp"
#include "helisynth/error.hpp"
#include "helisynth/verify.hpp"

namespace helisynth {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kU = std::numeric_limits<double>::epsilon() / 2;  // unit roundoff 2^-53
constexpr double kEta = std::numeric_limits<double>::denorm_min();

// Round-to-nearest is within half an ulp of the exact result, so the next double up is an
// upper bound of it (for finite operands).
double up(double x) { return std::nextafter(x, kInf); }
double add_up(double a, double b) { return up(a + b); }
double mul_up(double a, double b) { return up(a * b); }
double sqrt_up(double x) { return up(std::sqrt(x)); }

struct VertexBound {
  double bound = 0.0;    // proven upper bound on sigma_max(D_exact)^2
  double nominal = 0.0;  // sigma_max(D_float)^2
};

// An upper bound on sigma_max(D_exact)^2 for a D_exact that differs from the floating-point D
// entrywise by at most entry_rel |D| + eta (entry_rel = 0: D itself, or any matrix that D
// bounds entrywise from above when both are non-negative, since the spectral norm is monotone
// on non-negative matrices).
VertexBound sigma_max_squared_bound(const Eigen::Matrix3d& D, double entry_rel) {
  VertexBound v;
  if (D.isZero(0.0)) return v;  // a_k computed as exactly 0 only when J's entries are equal
  const Eigen::Matrix3d G = D.transpose() * D;
  const double lambda = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(G).eigenvalues()(2);
  v.nominal = lambda;
  const Eigen::Matrix3d absD = D.cwiseAbs();
  const double fro_sq = absD.squaredNorm();
  // Each G_ij is a sum of three products: |fl(G) - G| <= gamma_3 (|D|^T |D|) (Higham 3.5).
  const double gamma3 = 3 * kU / (1 - 3 * kU);
  const Eigen::Matrix3d gram_error = (absD.transpose() * absD) * up(gamma3 * (1 + 4 * kU));
  double c = lambda * (1 + 1e-12) + 16 * kU * fro_sq;
  for (int attempt = 0; attempt < 8; ++attempt, c *= 1 + 1e-9 * std::pow(10.0, attempt)) {
    const Eigen::Matrix3d A = c * Eigen::Matrix3d::Identity() - G;
    // Forming c - G_ii costs one more rounding of relative u.
    const Eigen::Matrix3d error =
        gram_error + A.cwiseAbs() * (kU * (1 + 4 * kU)) + Eigen::Matrix3d::Constant(kEta);
    const DefinitenessProof proof = prove_positive_definite(A, error);
    if (!proof.proven) continue;
    // sigma_max(D_float) <= sqrt(c); the exact matrix adds at most |D_exact - D_float|_F.
    const double fro_up = mul_up(sqrt_up(fro_sq), 1 + 8 * kU);
    const double perturbation = add_up(mul_up(fro_up, entry_rel), 3 * kEta);
    const double sigma_up = add_up(sqrt_up(c), perturbation);
    v.bound = mul_up(sigma_up, sigma_up);
    return v;
  }
  throw std::runtime_error("could not bound sigma_max^2 near " +
                           detail::sci6(lambda));
}

// One vertex of the rate box. D_float differs from the exact D entrywise by at most
// 3.0001 u |D_float| + eta: each entry is a (x - y) / z times a rate, three roundings, each
// relative u (or absolute eta/2 in the subnormal range).
VertexBound vertex_bound(const Eigen::Matrix3d& D) { return sigma_max_squared_bound(D, 3.0001 * kU); }

// glibc documents sin, cos and tan on x86_64 as accurate to within 1 ulp (2u relative) of the
// exact value; these bounds allow four times that (8u relative), then round outward.
double libm_up(double v) { return up(std::fabs(v) * (1 + 8 * kU) + kEta); }
double libm_down(double v) { return std::nextafter(std::fabs(v) * (1 - 8 * kU), 0.0); }

}  // namespace

Eigen::Matrix3d kinematics_deviation(double phi, double theta) {
  const double sp = std::sin(phi), cp = std::cos(phi), ct = std::cos(theta), tt = std::tan(theta);
  Eigen::Matrix3d D;
  D << 0.0, sp * tt, cp * tt,  //
      0.0, cp - 1.0, -sp,       //
      0.0, sp / ct, cp / ct - 1.0;
  return D;
}

AttitudeBound attitude_delta(const Eigen::Vector2d& attitude) {
  for (int i = 0; i < 2; ++i) {
    if (!(std::isfinite(attitude(i)) && attitude(i) > 0.0 && attitude(i) < kHalfPi)) {
      throw InputError("/lmi/lipschitz/attitude/" + std::to_string(i),
                       "must be a number in (0, pi/2), got " + detail::num6(attitude(i)));
    }
  }
  const double phi = attitude(0), theta = attitude(1);
  // Upper bounds of the entries of U (MODEL.md 4b). 1 - cos x = 2 sin^2(x/2) avoids the
  // cancellation of 1 - cos x (x/2 is exact); 1/cos(theta) - 1 = 2 sin^2(theta/2) / cos(theta).
  const double s_phi = libm_up(std::sin(phi));
  const double t_theta = libm_up(std::tan(theta));
  const double c_theta_low = libm_down(std::cos(theta));
  const double half_phi = libm_up(std::sin(phi / 2));
  const double half_theta = libm_up(std::sin(theta / 2));
  const double one_minus_cphi = mul_up(2.0, mul_up(half_phi, half_phi));
  const double sec_minus_one = up(mul_up(2.0, mul_up(half_theta, half_theta)) / c_theta_low);
  AttitudeBound out;
  out.U << 0.0, mul_up(s_phi, t_theta), t_theta,  //
      0.0, one_minus_cphi, s_phi,                  //
      0.0, up(s_phi / c_theta_low), std::max(one_minus_cphi, sec_minus_one);
  const VertexBound v = sigma_max_squared_bound(out.U, 0.0);
  out.delta = sqrt_up(v.bound);
  out.delta_nominal = std::sqrt(v.nominal);
  return out;
}

Eigen::Matrix3d rate_jacobian(const Eigen::Vector3d& inertia, const Eigen::Vector3d& w) {
  const double a1 = (inertia(1) - inertia(2)) / inertia(0);
  const double a2 = (inertia(2) - inertia(0)) / inertia(1);
  const double a3 = (inertia(0) - inertia(1)) / inertia(2);
  Eigen::Matrix3d D;
  D << 0.0, a1 * w(2), a1 * w(1),  //
      a2 * w(2), 0.0, a2 * w(0),   //
      a3 * w(1), a3 * w(0), 0.0;
  return D;
}

LipschitzBound lipschitz_M2(const Airframe& airframe, const Eigen::Vector3d& rates) {
  for (int i = 0; i < 3; ++i) {
    if (!(std::isfinite(rates(i)) && rates(i) > 0.0)) {
      throw InputError("/lmi/lipschitz/rates/" + std::to_string(i),
                       "must be a finite number > 0, got " + detail::num6(rates(i)));
    }
  }
  LipschitzBound out;
  for (int vertex = 0; vertex < 8; ++vertex) {
    Eigen::Vector3d w;
    for (int i = 0; i < 3; ++i) w(i) = (vertex >> i & 1) ? rates(i) : -rates(i);
    const VertexBound v = vertex_bound(rate_jacobian(airframe.inertia, w));
    if (vertex == 0 || v.nominal > out.M2_nominal) {
      out.M2_nominal = v.nominal;
      out.worst_vertex = w;
    }
    out.M2 = std::max(out.M2, v.bound);
  }
  return out;
}

}  // namespace helisynth
