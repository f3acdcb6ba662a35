#pragma once
// Internal: plant (1) and the cascade form (5) of MODEL.md sections 1-2, in fixed-size Eigen
// types for the integrator's hot path.
#include <cmath>

#include <Eigen/Dense>

#include "helisynth/closed_loop.hpp"
#include "helisynth/problem.hpp"
#include "loop/portable_math.hpp"

namespace helisynth::loop {

using Vec3 = Eigen::Vector3d;
using Vec4 = Eigen::Vector4d;
using Mat4 = Eigen::Matrix4d;
using PlantState = Eigen::Matrix<double, 8, 1>;  // h, phi, theta, psi, v, p, q, r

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

/// Sines and cosines of phi, theta and the entries of H(Omega) in f1(x1) = blockdiag(1, H):
/// computed once per evaluation and shared by the controller, the observer and the plant (all
/// see the same measured angles, y = x1), in the replay's arithmetic (loop/portable_math.hpp).
/// H = [1 h12 h13; 0 cphi -sphi; 0 h32 h33].
struct Trig {
  double sphi, cphi, stheta, ctheta;
  double ttheta, sec;         // stheta / ctheta, 1 / ctheta
  double h12, h13, h32, h33;  // sphi ttheta, cphi ttheta, sphi / ctheta, cphi / ctheta
  Trig(double phi, double theta, Arithmetic arithmetic) {
    double s[2], c[2];
    sin_cos2(phi, theta, s, c, arithmetic);
    sphi = s[0];
    stheta = s[1];
    cphi = c[0];
    ctheta = c[1];
    ttheta = stheta / ctheta;
    sec = 1.0 / ctheta;
    h12 = sphi * ttheta;
    h13 = cphi * ttheta;
    h32 = sphi / ctheta;
    h33 = cphi / ctheta;
  }
  Trig(const Vec4& x1, Arithmetic arithmetic) : Trig(x1(1), x1(2), arithmetic) {}
  /// f1(x1) as a matrix (the same entries as f1_of).
  Mat4 F() const { return f1_of(sphi, cphi, stheta, ctheta); }
};

/// Plant (1) in its 8-state form, with the angles' trigonometry already evaluated; the
/// disturbance force adds to cos(phi) cos(theta) Tm - m g, its torque to tau. Plain arrays:
/// x and dx hold 8 values, tau 3 (the hot path; loop/f1_products.hpp says why).
void plant_rhs(const Airframe& airframe, const double* x, const Trig& tr, double Tm,
               const double* tau, const Disturbance& disturbance, double* dx);

}  // namespace helisynth::loop
