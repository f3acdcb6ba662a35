// Plant (1) of MODEL.md section 1.
#include "loop/plant.hpp"

#include "helisynth/closed_loop.hpp"

namespace helisynth {
namespace loop {

// m v' = cos(phi) cos(theta) Tm - m g + force, J w' = -w x (J w) + tau + torque. A zero
// disturbance is not added at all, so that the nominal loop is bit for bit what it was.
PlantState plant_rhs(const Airframe& airframe, const PlantState& x, const Trig& tr, double Tm,
                     const Vec3& tau, const Disturbance& disturbance) {
  PlantState dx;
  plant_rhs(airframe, x.data(), tr, Tm, tau, disturbance, dx.data());
  return dx;
}

// Entry by entry (see gyroscopic()), in the operation order of the Eigen expressions it
// replaced: moment = tau - w x (J w) (+ torque), H(Omega) w row by row.
void plant_rhs(const Airframe& airframe, const double* x, const Trig& tr, double Tm,
               const Vec3& tau, const Disturbance& disturbance, double* dx) {
  const Vec3 w(x[5], x[6], x[7]);
  double lift = tr.cphi * tr.ctheta * Tm - airframe.mass * airframe.gravity;
  if (disturbance.force != 0.0) lift += disturbance.force;
  const Vec3 g = gyroscopic(airframe.inertia, w);
  double moment[3] = {tau(0) - g(0), tau(1) - g(1), tau(2) - g(2)};
  if (!disturbance.torque.isZero(0.0)) {
    for (int i = 0; i < 3; ++i) moment[i] += disturbance.torque(i);
  }
  const Mat4& F = tr.F;
  dx[0] = x[4];
  dx[4] = lift / airframe.mass;
  for (int i = 0; i < 3; ++i) {
    dx[1 + i] = F(1 + i, 1) * w(0) + F(1 + i, 2) * w(1) + F(1 + i, 3) * w(2);
    dx[5 + i] = moment[i] / airframe.inertia(i);
  }
}

}  // namespace loop

Eigen::Matrix<double, 8, 1> plant_rhs(const Airframe& airframe,
                                      const Eigen::Matrix<double, 8, 1>& x, double Tm,
                                      const Eigen::Vector3d& tau) {
  return loop::plant_rhs(airframe, x, loop::Trig(x.head<4>()), Tm, tau);
}

}  // namespace helisynth
