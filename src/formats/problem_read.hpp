#pragma once
// Internal: the typed readers of problem-file values, shared by the problem loader's parts.
// Each re-checks the type it relies on (so that no nlohmann type_error escapes whatever the
// schema says) and throws InputError at the value's JSON pointer.
#include <cstddef>
#include <optional>
#include <string>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "formats/json_text.hpp"
#include "helisynth/error.hpp"
#include "helisynth/json.hpp"
#include "helisynth/problem.hpp"

namespace helisynth::detail {

const nlohmann::json* member(const nlohmann::json& object, const char* key);
const nlohmann::json& required_member(const nlohmann::json& object, const char* key,
                                      const std::string& path);
const nlohmann::json& object_at(const nlohmann::json& value, const std::string& path);
double finite_number(const nlohmann::json& value, const std::string& path);
double positive_number(const nlohmann::json& value, const std::string& path);
double nonnegative_number(const nlohmann::json& value, const std::string& path);

using NumberReader = double (*)(const nlohmann::json&, const std::string&);

double optional_number(const nlohmann::json& object, const char* key, const std::string& path,
                       double fallback, NumberReader read);
const nlohmann::json& array_of(const nlohmann::json& value, std::size_t size, const std::string& path);

template <int N>
Eigen::Matrix<double, N, 1> vector_of(const nlohmann::json& value, const std::string& path,
                                      NumberReader read) {
  const nlohmann::json& array = array_of(value, N, path);
  Eigen::Matrix<double, N, 1> out;
  for (int i = 0; i < N; ++i) out(i) = read(array[static_cast<std::size_t>(i)], child(path, static_cast<std::size_t>(i)));
  return out;
}

/// airframe.limits {thrust: [min, max], torque: [3]}: finite, min < max, torque limits > 0.
ActuatorLimits read_actuator_limits(const nlohmann::json& value, const std::string& path);
/// scenario.plant {mass, inertia}: the simulated airframe, mass and inertias > 0.
PlantParams read_plant(const nlohmann::json& value, const std::string& path);
/// scenario.disturbance {force, torque}: finite, each defaulting to 0.
Disturbance read_disturbance(const nlohmann::json& value, const std::string& path);

/// An enum-valued string, looked up in the enum's name table (helisynth/json.hpp).
template <typename E>
E choice(const nlohmann::json& value, const std::string& path) {
  if (value.is_string()) {
    if (const std::optional<E> e = enum_from_name<E>(value.get_ref<const std::string&>())) return *e;
  }
  throw InputError(path, "expected one of " + enum_name_list<E>() + "; got " + describe(value));
}

/// The controller section (problem_scenario.cpp).
ControllerParams read_controller(const nlohmann::json& value, const std::string& path);
/// The scenario section: reference, initial state inside the plant's domain, observer start,
/// horizon and step (at most 1e8 steps), plant and disturbance.
Scenario read_scenario(const nlohmann::json& value, const std::string& path);
/// The problem's fixed gains, two n x n matrices.
Gains read_gains(const nlohmann::json& value, int n, const std::string& path);

}  // namespace helisynth::detail
