#pragma once
// The Lipschitz-type bound of LMI (31) from the airframe over a declared body-rate box
// (MODEL.md section 4a): |f2(x2) - f2(x2hat)|^2 <= M2 |x2 - x2hat|^2 for x2, x2hat in the box.
#include <Eigen/Dense>

#include "helisynth/problem.hpp"

namespace helisynth {

/// D(w) = d f2 / d w of eq. (5) restricted to the body rates w = (p, q, r): with
/// a1 = (Jyy - Jzz)/Jxx, a2 = (Jzz - Jxx)/Jyy, a3 = (Jxx - Jyy)/Jzz,
/// D = [[0, a1 r, a1 q], [a2 r, 0, a2 p], [a3 q, a3 p, 0]] (the altitude row and column of the
/// 4x4 Jacobian are zero, so its singular values are those of D and a zero).
Eigen::Matrix3d rate_jacobian(const Eigen::Vector3d& inertia, const Eigen::Vector3d& w);

struct LipschitzBound {
  double M2 = 0.0;         // proven upper bound on max over the box of sigma_max(D(w))^2
  double M2_nominal = 0.0; // the same maximum computed in plain floating point (not a bound)
  Eigen::Vector3d worst_vertex = Eigen::Vector3d::Zero();
};

/// M2 of MODEL.md 4a: D is linear in w, sigma_max is convex, so the supremum over the box
/// |p| <= rates(0), |q| <= rates(1), |r| <= rates(2) is attained at one of its 8 vertices. The
/// value is rounded so that floating point can only make it larger: at each vertex,
/// sigma_max(D_exact) <= sigma_max(D_float) + |D_exact - D_float|_F, and sigma_max(D_float)^2 is
/// bounded by proving c I - D^T D positive definite with the rigorous Cholesky of verify.hpp.
/// Rates must be finite and > 0 (InputError otherwise).
LipschitzBound lipschitz_M2(const Airframe& airframe, const Eigen::Vector3d& rates);

/// H(Omega) - I of eq. (1) (psi does not enter H): the part of f1(x1) = I + Delta(x1) that the
/// paper form of (31) drops (MODEL.md 4b).
Eigen::Matrix3d kinematics_deviation(double phi, double theta);

struct AttitudeBound {
  double delta = 0.0;          // proven upper bound on sigma_max(U) >= |H(Omega) - I|_2 on the box
  double delta_nominal = 0.0;  // sigma_max(U) in plain floating point (not a bound)
  Eigen::Matrix3d U = Eigen::Matrix3d::Zero();  // entrywise upper bounds of |H - I| (rounded up)
};

/// delta of MODEL.md 4b over |phi| <= attitude(0), |theta| <= attitude(1): the entries of
/// H - I are bounded in absolute value by U, |Delta|_2 <= |U|_2 (the spectral norm is monotone
/// on non-negative matrices), and sigma_max(U) is bounded like M2, so that rounding (and the
/// libm's documented error, allowed four times over) can only make delta larger. Each bound
/// must lie in (0, pi/2) (InputError otherwise).
AttitudeBound attitude_delta(const Eigen::Vector2d& attitude);

}  // namespace helisynth
