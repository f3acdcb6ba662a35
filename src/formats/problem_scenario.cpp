// The problem file's controller, scenario and gains sections (the rest is problem.cpp).
#include <cmath>
#include <cstddef>
#include <string>

#include "formats/format.hpp"
#include "formats/json_text.hpp"
#include "formats/problem_read.hpp"
#include "helisynth/error.hpp"
#include "helisynth/json.hpp"
#include "helisynth/problem.hpp"

namespace helisynth::detail {
namespace {

using nlohmann::json;

// A longer simulation is almost certainly a typo in horizon or step, and would look like a hang.
constexpr double kMaxSimulationSteps = 1e8;

}  // namespace

ControllerParams read_controller(const json& value, const std::string& path) {
  const json& object = object_at(value, path);
  ControllerParams controller;
  if (const json* law = member(object, "law")) {
    controller.law = choice<Law>(*law, child(path, "law"));
  }
  controller.k1 = positive_number(required_member(object, "k1", path), child(path, "k1"));
  controller.k2 = positive_number(required_member(object, "k2", path), child(path, "k2"));
  controller.kb1 =
      vector_of<4>(required_member(object, "kb1", path), child(path, "kb1"), positive_number);
  controller.kb2 =
      vector_of<4>(required_member(object, "kb2", path), child(path, "kb2"), positive_number);
  return controller;
}

ReferenceChannel read_reference_channel(const json& value, const std::string& path) {
  const json& object = object_at(value, path);
  ReferenceChannel channel;
  channel.offset = optional_number(object, "offset", path, 0.0, finite_number);
  channel.amplitude = optional_number(object, "amplitude", path, 0.0, finite_number);
  channel.frequency = optional_number(object, "frequency", path, 0.0, finite_number);
  channel.phase = optional_number(object, "phase", path, 0.0, finite_number);
  return channel;
}

// MODEL.md section 1: H(Omega) needs |theta| < pi/2, and the thrust must be able to act upward,
// cos(phi) cos(theta) > 0.
void check_plant_domain(const Eigen::Matrix<double, 8, 1>& x, const std::string& path) {
  const double phi = x(1);
  const double theta = x(2);
  if (!(std::abs(theta) < kHalfPi)) {
    throw InputError(child(path, 2), "theta = " + number_text(theta) +
                                         " is outside the plant domain |theta| < pi/2");
  }
  const double tilt = std::cos(phi) * std::cos(theta);
  if (!(tilt > 0)) {
    throw InputError(child(path, 1), "cos(phi) cos(theta) = " + approx_text(tilt) +
                                         " <= 0 with phi = " + number_text(phi) +
                                         ": outside the plant domain (thrust cannot act upward)");
  }
}

Scenario read_scenario(const json& value, const std::string& path) {
  const json& object = object_at(value, path);
  Scenario scenario;
  if (const json* reference = member(object, "reference")) {
    const std::string at = child(path, "reference");
    const json& array = array_of(*reference, 4, at);
    for (std::size_t i = 0; i < 4; ++i) {
      scenario.reference[i] = read_reference_channel(array[i], child(at, i));
    }
  }
  const std::string state_path = child(path, "initial_state");
  scenario.initial_state =
      vector_of<8>(required_member(object, "initial_state", path), state_path, finite_number);
  check_plant_domain(scenario.initial_state, state_path);

  if (const json* init = member(object, "observer_init")) {
    const std::string at = child(path, "observer_init");
    if (init->is_object()) {
      scenario.observer_init = ObserverInit::Explicit;
      scenario.x1hat0 =
          vector_of<4>(required_member(*init, "x1hat", at), child(at, "x1hat"), finite_number);
      scenario.x2hat0 =
          vector_of<4>(required_member(*init, "x2hat", at), child(at, "x2hat"), finite_number);
    } else {
      scenario.observer_init = choice<ObserverInit>(*init, at);
    }
  }

  if (const json* plant = member(object, "plant")) {
    scenario.plant = detail::read_plant(*plant, child(path, "plant"));
  }
  if (const json* disturbance = member(object, "disturbance")) {
    scenario.disturbance = detail::read_disturbance(*disturbance, child(path, "disturbance"));
  }

  const json* horizon = member(object, "horizon");
  const json* step = member(object, "step");
  scenario.horizon = optional_number(object, "horizon", path, scenario.horizon, positive_number);
  scenario.step = optional_number(object, "step", path, scenario.step, positive_number);
  // Blame the value the user wrote: the step if given, else the horizon.
  const std::string blamed =
      step != nullptr || horizon == nullptr ? child(path, "step") : child(path, "horizon");
  const std::string defaulted = step == nullptr ? " (default)" : "";
  if (scenario.step > scenario.horizon) {
    throw InputError(blamed, "step " + number_text(scenario.step) + defaulted + " > horizon " +
                                 number_text(scenario.horizon));
  }
  const double steps = scenario.horizon / scenario.step;
  if (steps > kMaxSimulationSteps) {
    throw InputError(blamed, "horizon / step = " + approx_text(steps) + " steps" + defaulted +
                                 ", more than the limit of 1e8");
  }
  return scenario;
}

Eigen::MatrixXd read_square_matrix(const json& value, int n, const std::string& path) {
  const std::string why = " (lmi.channels = " + std::to_string(n) + ")";
  if (!value.is_array()) {
    throw InputError(path, "expected an array of rows, got " + describe(value));
  }
  if (value.size() != static_cast<std::size_t>(n)) {
    throw InputError(path, "expected " + std::to_string(n) + " rows" + why + ", got " +
                               std::to_string(value.size()));
  }
  Eigen::MatrixXd out(n, n);
  for (int i = 0; i < n; ++i) {
    const std::string row_path = child(path, i);
    const json& row = value[i];
    if (!row.is_array()) throw InputError(row_path, "expected a row, got " + describe(row));
    if (row.size() != static_cast<std::size_t>(n)) {
      throw InputError(row_path, "expected " + std::to_string(n) + " entries" + why + ", got " +
                                     std::to_string(row.size()));
    }
    for (int j = 0; j < n; ++j) out(i, j) = finite_number(row[j], child(row_path, j));
  }
  return out;
}

Gains read_gains(const json& value, int n, const std::string& path) {
  const json& object = object_at(value, path);
  Gains gains;
  gains.L1 = read_square_matrix(required_member(object, "L1", path), n, child(path, "L1"));
  gains.L2 = read_square_matrix(required_member(object, "L2", path), n, child(path, "L2"));
  return gains;
}


}  // namespace helisynth::detail
