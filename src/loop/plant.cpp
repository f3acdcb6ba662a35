// Plant (1) of MODEL.md section 1.
#include "loop/plant.hpp"

#include "helisynth/closed_loop.hpp"

namespace helisynth {
namespace loop {

PlantState plant_rhs(const Airframe& airframe, const PlantState& x, const Trig& tr, double Tm,
                     const Vec3& tau) {
  const Vec3 w = x.tail<3>();
  PlantState dx;
  dx(0) = x(4);
  dx(4) = (tr.cphi * tr.ctheta * Tm - airframe.mass * airframe.gravity) / airframe.mass;
  dx.segment<3>(1) = tr.F.bottomRightCorner<3, 3>() * w;
  dx.tail<3>() = (tau - gyroscopic(airframe.inertia, w)).cwiseQuotient(airframe.inertia);
  return dx;
}

}  // namespace loop

Eigen::Matrix<double, 8, 1> plant_rhs(const Airframe& airframe,
                                      const Eigen::Matrix<double, 8, 1>& x, double Tm,
                                      const Eigen::Vector3d& tau) {
  return loop::plant_rhs(airframe, x, loop::Trig(x.head<4>()), Tm, tau);
}

}  // namespace helisynth
