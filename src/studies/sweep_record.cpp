// A sweep point's record (sweep_record.hpp).
#include "helisynth/sweep_record.hpp"

#include <cmath>
#include <sstream>

namespace helisynth {

using nlohmann::json;

namespace {

template <typename T>
json optional_json(const std::optional<T>& value) {
  return value ? json(*value) : json(nullptr);
}

}  // namespace

PointStatus point_status(SolveStatus status) {
  switch (status) {
    case SolveStatus::Feasible:
      return PointStatus::Feasible;
    case SolveStatus::Infeasible:
      return PointStatus::Infeasible;
    case SolveStatus::Inaccurate:
      return PointStatus::Inaccurate;
  }
  return PointStatus::Error;
}

json to_json(const SweepRecord& r) {
  json j = {{"index", r.index},
            {"values", r.values},
            {"status", enum_name(r.status)},
            {"t", optional_json(r.t)},
            {"gamma", optional_json(r.gamma)},
            {"eps", r.eps},
            {"M1", optional_json(r.M1)},
            {"M2", optional_json(r.M2)},
            {"L1_norm", optional_json(r.L1_norm)},
            {"L2_norm", optional_json(r.L2_norm)},
            {"warm", optional_json(r.warm)},
            {"newton", optional_json(r.newton)},
            {"seconds", optional_json(r.seconds)},
            {"error", optional_json(r.error)}};
  if (r.with_replay) j["replay"] = r.replay ? to_json(*r.replay) : json(nullptr);
  return j;
}

json eps_json(const Certificate& cert) {
  // The form's multipliers: six (paper form) or eight (sound form); null where the form does
  // not use one (eps3, eps4 of the polytopic rate bound: NaN in the certificate's decision).
  json eps = json::array();
  for (int i = 0; i < cert.epsilon_count; ++i) {
    const double e = cert.decision.epsilon[static_cast<std::size_t>(i)];
    eps.push_back(std::isnan(e) ? json(nullptr) : json(e));
  }
  return eps;
}

std::string replay_failure_text(const Failure& f) {
  std::ostringstream s;
  s << "replay: " << to_string(f.kind) << " at t = " << f.time;
  if (!f.channel.empty()) s << " (" << f.channel << ")";
  s << ": " << f.reason;
  return s.str();
}

}  // namespace helisynth
