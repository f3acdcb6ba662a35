// SimulationSummary <-> JSON: the `simulate --json` output and a certificate's `replay`
// (schemas/certificate.schema.json). One field list each way.
#include <string>

#include "helisynth/closed_loop.hpp"
#include "helisynth/error.hpp"
#include "helisynth/json.hpp"

namespace helisynth {
namespace {

using nlohmann::json;

// Reads j[pointer] into `out` when present; a missing required member is an InputError.
template <typename T>
void field(const json& j, const std::string& pointer, T& out, bool required = false) {
  if (required || j.contains(json::json_pointer(pointer))) out = read_at<T>(j, pointer);
}

}  // namespace

json integration_identity(const SimulationSettings& s) {
  return {{"integrator", s.integrator}, {"rtol", s.rtol}, {"atol", s.atol}, {"step", s.step},
          {"max_steps", s.max_steps}, {"arithmetic", s.arithmetic}};
}

json to_json(const SimulationSummary& s) {
  json failure = nullptr;
  if (s.failure) {
    failure = {{"time", s.failure->time},
               {"channel", s.failure->channel},
               {"kind", s.failure->kind},
               {"reason", s.failure->reason}};
  }
  json actuator = nullptr;
  if (s.max_actuator_ratio) {
    actuator = {{"thrust", s.max_actuator_ratio->thrust}, {"torque", s.max_actuator_ratio->torque}};
  }
  const IntegrationInfo& in = s.integration;
  json out = {{"constraints_held", s.constraints_held},
          {"max_e1_ratio", s.max_e1_ratio},
          {"max_e2_ratio", s.max_e2_ratio},
          {"max_abs_u", s.max_abs_u},
          {"final_abs_e1", s.final_abs_e1},
          {"final_abs_x2til", s.final_abs_x2til},
          {"max_lipschitz_ratio", s.max_lipschitz_ratio},
          {"max_rate_ratio", s.max_rate_ratio},
          {"max_attitude_ratio", s.max_attitude_ratio ? json(*s.max_attitude_ratio) : json(nullptr)},
          {"max_actuator_ratio", actuator},
          {"t_end", s.t_end},
          {"samples", s.samples},
          {"integration",
           {{"method", in.method},
            {"rtol", in.rtol},
            {"atol", in.atol},
            {"step", in.step},
            {"steps", in.steps},
            {"rejected_steps", in.rejected_steps},
            {"max_error_estimate", in.max_error_estimate},
            {"arithmetic", in.arithmetic}}},
          {"failure", failure}};
  // Written only off nominal, so that a nominal replay (a certificate's) reads as before.
  if (s.empirical) out["empirical"] = true;
  return out;
}

SimulationSummary summary_from_json(const json& j) {
  if (!j.is_object()) throw InputError("", "expected an object");
  SimulationSummary s;
  field(j, "/constraints_held", s.constraints_held, true);
  field(j, "/max_e1_ratio", s.max_e1_ratio, true);
  field(j, "/max_e2_ratio", s.max_e2_ratio, true);
  field(j, "/max_abs_u", s.max_abs_u);
  field(j, "/final_abs_e1", s.final_abs_e1);
  field(j, "/final_abs_x2til", s.final_abs_x2til);
  field(j, "/max_lipschitz_ratio", s.max_lipschitz_ratio);
  field(j, "/max_rate_ratio", s.max_rate_ratio);
  if (const auto a = j.find("max_attitude_ratio"); a != j.end() && !a->is_null()) {
    Eigen::Vector2d ratio;
    field(j, "/max_attitude_ratio", ratio, true);
    s.max_attitude_ratio = ratio;
  }
  // Absent in replays written before actuator limits existed: read as null.
  if (const auto a = j.find("max_actuator_ratio"); a != j.end() && !a->is_null()) {
    ActuatorRatio ratio;
    field(j, "/max_actuator_ratio/thrust", ratio.thrust, true);
    field(j, "/max_actuator_ratio/torque", ratio.torque, true);
    s.max_actuator_ratio = ratio;
  }
  field(j, "/empirical", s.empirical);
  field(j, "/t_end", s.t_end);
  field(j, "/samples", s.samples);
  IntegrationInfo& in = s.integration;
  field(j, "/integration/method", in.method, true);
  field(j, "/integration/rtol", in.rtol, true);
  field(j, "/integration/atol", in.atol, true);
  field(j, "/integration/step", in.step, true);
  field(j, "/integration/steps", in.steps, true);
  field(j, "/integration/rejected_steps", in.rejected_steps, true);
  field(j, "/integration/max_error_estimate", in.max_error_estimate, true);
  // Absent in replays written before the setting existed: they used the C library's functions.
  in.arithmetic = Arithmetic::Libm;
  field(j, "/integration/arithmetic", in.arithmetic);
  const auto failure = j.find("failure");
  if (failure != j.end() && !failure->is_null()) {
    Failure f;
    field(j, "/failure/time", f.time, true);
    field(j, "/failure/channel", f.channel, true);
    field(j, "/failure/kind", f.kind);
    field(j, "/failure/reason", f.reason, true);
    s.failure = f;
  }
  return s;
}

}  // namespace helisynth
