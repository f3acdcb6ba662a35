#pragma once
// Internal: plant (1) and the cascade form (5) of MODEL.md sections 1-2, in fixed-size Eigen
// types for the integrator's hot path.
#include <cmath>

#include <Eigen/Dense>

#include "helisynth/problem.hpp"

namespace helisynth::loop {

using Vec3 = Eigen::Vector3d;
using Vec4 = Eigen::Vector4d;
using Mat4 = Eigen::Matrix4d;
using PlantState = Eigen::Matrix<double, 8, 1>;  // h, phi, theta, psi, v, p, q, r

/// w x (J w), the rigid-body term of (1) and of f2 in (5).
inline Vec3 gyroscopic(const Vec3& inertia, const Vec3& w) {
  return w.cross(inertia.cwiseProduct(w));
}

/// f2(x2) = (0, -J^-1 (w x J w)), eq. (5).
inline Vec4 f2(const Vec3& inertia, const Vec4& x2) {
  Vec4 out;
  out(0) = 0.0;
  out.tail<3>() = -gyroscopic(inertia, x2.tail<3>()).cwiseQuotient(inertia);
  return out;
}

/// f1(x1) = blockdiag(1, H(Omega)) of eq. (5), from the sines and cosines of phi, theta.
template <typename T>
Eigen::Matrix<T, 4, 4> f1_of(const T& sphi, const T& cphi, const T& stheta, const T& ctheta) {
  const T ttheta = stheta / ctheta;
  Eigen::Matrix<T, 4, 4> F;
  F << T(1), T(0), T(0), T(0),                    //
      T(0), T(1), sphi * ttheta, cphi * ttheta,  //
      T(0), T(0), cphi, -sphi,                   //
      T(0), T(0), sphi / ctheta, cphi / ctheta;
  return F;
}

/// f1(x1)^-1 = blockdiag(1, H^-1): the Euler-rate to body-rate map, in closed form.
template <typename T>
Eigen::Matrix<T, 4, 4> f1_inverse_of(const T& sphi, const T& cphi, const T& stheta,
                                     const T& ctheta) {
  Eigen::Matrix<T, 4, 4> F;
  F << T(1), T(0), T(0), T(0),     //
      T(0), T(1), T(0), -stheta,  //
      T(0), T(0), cphi, sphi * ctheta,  //
      T(0), T(0), -sphi, cphi * ctheta;
  return F;
}

/// Sines and cosines of phi, theta and f1(x1): computed once per evaluation and shared by the
/// controller, the observer and the plant (all see the same measured angles, y = x1).
struct Trig {
  double sphi, cphi, stheta, ctheta;
  Mat4 F;
  explicit Trig(const Vec4& x1)
      : sphi(std::sin(x1(1))), cphi(std::cos(x1(1))), stheta(std::sin(x1(2))),
        ctheta(std::cos(x1(2))), F(f1_of(sphi, cphi, stheta, ctheta)) {}
};

/// Plant (1) in its 8-state form, with the angles' trigonometry already evaluated; the
/// disturbance force adds to cos(phi) cos(theta) Tm - m g, its torque to tau.
PlantState plant_rhs(const Airframe& airframe, const PlantState& x, const Trig& tr, double Tm,
                     const Vec3& tau, const Disturbance& disturbance = {});

}  // namespace helisynth::loop
