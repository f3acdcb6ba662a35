// Plant (1) of MODEL.md section 1.
#include "loop/plant.hpp"

#include "helisynth/closed_loop.hpp"
#include "loop/f1_products.hpp"

namespace helisynth {
namespace loop {

// m v' = cos(phi) cos(theta) Tm - m g + force, J w' = -w x (J w) + tau + torque. A zero
// disturbance is not added at all, so that the nominal loop is bit for bit what it was.
void plant_rhs(const Airframe& airframe, const double* x, const Trig& tr, double Tm,
               const double* tau, const Disturbance& disturbance, double* dx) {
  const double* w = x + 5;
  double lift = tr.cphi * tr.ctheta * Tm - airframe.mass * airframe.gravity;
  if (disturbance.force != 0.0) lift += disturbance.force;
  double gyro[3];
  gyroscopic(airframe.inertia, w, gyro);
  double moment[3];
  for (int i = 0; i < 3; ++i) moment[i] = tau[i] - gyro[i];
  if (!disturbance.torque.isZero(0.0)) {
    for (int i = 0; i < 3; ++i) moment[i] += disturbance.torque(i);
  }
  double euler_rates[3];
  h_times(tr, w, euler_rates);
  store_pair(dx, x[4], euler_rates[0]);
  store_pair(dx + 2, euler_rates[1], euler_rates[2]);
  store_pair(dx + 4, lift / airframe.mass, moment[0] / airframe.inertia(0));
  store_pair(dx + 6, moment[1] / airframe.inertia(1), moment[2] / airframe.inertia(2));
}

}  // namespace loop

Eigen::Matrix<double, 8, 1> plant_rhs(const Airframe& airframe,
                                      const Eigen::Matrix<double, 8, 1>& x, double Tm,
                                      const Eigen::Vector3d& tau) {
  Eigen::Matrix<double, 8, 1> dx;
  loop::plant_rhs(airframe, x.data(), loop::Trig(x(1), x(2), Arithmetic::Portable), Tm, tau.data(), Disturbance{},
                  dx.data());
  return dx;
}

}  // namespace helisynth
