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

json to_json(const SimulationSummary& s) {
  json failure = nullptr;
  if (s.failure) {
    failure = {{"time", s.failure->time}, {"channel", s.failure->channel}, {"reason", s.failure->reason}};
  }
  return {{"constraints_held", s.constraints_held},
          {"max_e1_ratio", s.max_e1_ratio},
          {"max_e2_ratio", s.max_e2_ratio},
          {"max_abs_u", s.max_abs_u},
          {"final_abs_e1", s.final_abs_e1},
          {"final_abs_x2til", s.final_abs_x2til},
          {"max_lipschitz_ratio", s.max_lipschitz_ratio},
          {"t_end", s.t_end},
          {"steps", s.steps},
          {"failure", failure}};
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
  field(j, "/t_end", s.t_end);
  field(j, "/steps", s.steps);
  const auto failure = j.find("failure");
  if (failure != j.end() && !failure->is_null()) {
    Failure f;
    field(j, "/failure/time", f.time, true);
    field(j, "/failure/channel", f.channel, true);
    field(j, "/failure/reason", f.reason, true);
    s.failure = f;
  }
  return s;
}

}  // namespace helisynth
