// Plant (1) of MODEL.md section 1.
#include "loop/plant.hpp"

#include "helisynth/closed_loop.hpp"

namespace helisynth {
namespace loop {

// m v' = cos(phi) cos(theta) Tm - m g + force, J w' = -w x (J w) + tau + torque. A zero
// disturbance is not added at all, so that the nominal loop is bit for bit what it was.
PlantState plant_rhs(const Airframe& airframe, const PlantState& x, const Trig& tr, double Tm,
                     const Vec3& tau, const Disturbance& disturbance) {
  const Vec3 w = x.tail<3>();
  double lift = tr.cphi * tr.ctheta * Tm - airframe.mass * airframe.gravity;
  if (disturbance.force != 0.0) lift += disturbance.force;
  Vec3 moment = tau - gyroscopic(airframe.inertia, w);
  if (!disturbance.torque.isZero(0.0)) moment += disturbance.torque;
  PlantState dx;
  dx(0) = x(4);
  dx(4) = lift / airframe.mass;
  dx.segment<3>(1) = tr.F.bottomRightCorner<3, 3>() * w;
  dx.tail<3>() = moment.cwiseQuotient(airframe.inertia);
  return dx;
}

}  // namespace loop

Eigen::Matrix<double, 8, 1> plant_rhs(const Airframe& airframe,
                                      const Eigen::Matrix<double, 8, 1>& x, double Tm,
                                      const Eigen::Vector3d& tau) {
  return loop::plant_rhs(airframe, x, loop::Trig(x.head<4>()), Tm, tau);
}

}  // namespace helisynth
