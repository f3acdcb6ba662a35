#include "studies/feasibility_probe.hpp"

#include <limits>

#include "helisynth/problem.hpp"
#include "helisynth/synthesise.hpp"

namespace helisynth::detail {
namespace {

bool outside_attitude_domain(const nlohmann::json& doc) {
  const nlohmann::json::json_pointer at("/lmi/lipschitz/attitude");
  if (!doc.contains(at) || !doc.at(at).is_array()) return false;
  for (const nlohmann::json& v : doc.at(at))
    if (v.is_number() && !(v.get<double>() < kHalfPi)) return true;
  return false;
}

}  // namespace

FrontierProbe feasibility_probe(const nlohmann::json& doc, double scale, const SolverSettings& solver) {
  FrontierProbe p;
  p.scale = scale;
  if (outside_attitude_domain(doc)) {
    p.status = SolveStatus::Inaccurate;
    p.t = std::numeric_limits<double>::infinity();
    return p;
  }
  SynthesisOptions options;
  options.objective = Objective::Feasibility;
  options.solver = solver;
  options.replay = false;
  const Synthesis s = synthesise(problem_from_json(doc), options);
  p.status = s.result.status;
  p.t = s.result.t;
  p.M2 = s.certificate.lmi_data.M2;
  return p;
}

}  // namespace helisynth::detail
