// Problem-file sections of the simulated plant: airframe.limits, scenario.plant and
// scenario.disturbance (formats/problem_read.hpp).
#include <string>

#include "formats/problem_read.hpp"
#include "helisynth/error.hpp"

namespace helisynth::detail {

using nlohmann::json;

ActuatorLimits read_actuator_limits(const json& value, const std::string& path) {
  const json& object = object_at(value, path);
  ActuatorLimits limits;
  const std::string thrust_path = child(path, "thrust");
  const Eigen::Vector2d thrust =
      vector_of<2>(required_member(object, "thrust", path), thrust_path, finite_number);
  limits.thrust_min = thrust(0);
  limits.thrust_max = thrust(1);
  if (!(limits.thrust_min < limits.thrust_max)) {
    throw InputError(child(thrust_path, 0), "thrust min " + number_text(limits.thrust_min) +
                                                " must be < max " + number_text(limits.thrust_max));
  }
  limits.torque =
      vector_of<3>(required_member(object, "torque", path), child(path, "torque"), positive_number);
  return limits;
}

PlantParams read_plant(const json& value, const std::string& path) {
  const json& object = object_at(value, path);
  PlantParams plant;
  plant.mass = positive_number(required_member(object, "mass", path), child(path, "mass"));
  plant.inertia =
      vector_of<3>(required_member(object, "inertia", path), child(path, "inertia"), positive_number);
  return plant;
}

Disturbance read_disturbance(const json& value, const std::string& path) {
  const json& object = object_at(value, path);
  Disturbance d;
  d.force = optional_number(object, "force", path, 0.0, finite_number);
  if (const json* torque = member(object, "torque")) {
    d.torque = vector_of<3>(*torque, child(path, "torque"), finite_number);
  }
  return d;
}

}  // namespace helisynth::detail
