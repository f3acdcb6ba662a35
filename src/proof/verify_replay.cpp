// The closed-loop replay: re-run with the recorded integration settings and compared field by
// field with the certificate's `replay`.
#include "helisynth/verify.hpp"
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>
#include "helisynth/certificate.hpp"
#include "helisynth/closed_loop.hpp"
#include "helisynth/error.hpp"
#include "helisynth/lmi.hpp"
#include "helisynth/json_io.hpp"
#include "helisynth/schemas_embedded.hpp"
#include "helisynth/synthesise.hpp"
#include "proof/directed_rounding.hpp"
#include "formats/format.hpp"
#include "proof/verify_checks.hpp"

namespace helisynth::verify_detail {

// The recorded summary against the recomputed one, field by field: every recorded field must be
// one the replay produces and every produced field must be recorded; integers (step counts),
// booleans, strings and nulls must be equal, floating-point numbers equal within kReplayRtol
// relative. Returns the first difference, or "" when they agree. The walk follows the
// recomputed summary, which is shallow, so a deeply nested recorded value ends it at once.
std::string replay_difference(const json& recorded, const json& replayed, const std::string& path) {
  const auto shown = [](const json& v) {
    std::string text = v.dump(-1, ' ', false, json::error_handler_t::replace);
    return text.size() > 60 ? text.substr(0, 56) + " ..." : text;
  };
  const std::string where = path.empty() ? "/" : path;
  if (replayed.is_object()) {
    if (!recorded.is_object()) return where + ": recorded " + shown(recorded) + ", replay gives an object";
    for (const auto& [key, value] : recorded.items()) {
      if (!replayed.contains(key)) {
        return path + "/" + key + ": recorded, but the replay has no such field";
      }
    }
    for (const auto& [key, value] : replayed.items()) {
      const auto it = recorded.find(key);
      if (it == recorded.end()) return path + "/" + key + ": missing from the recorded summary";
      std::string diff = replay_difference(*it, value, path + "/" + key);
      if (!diff.empty()) return diff;
    }
    return "";
  }
  if (replayed.is_array()) {
    if (!recorded.is_array() || recorded.size() != replayed.size()) {
      return where + ": recorded " + shown(recorded) + ", replay gives " + shown(replayed);
    }
    for (std::size_t i = 0; i < replayed.size(); ++i) {
      std::string diff = replay_difference(recorded[i], replayed[i], path + "/" + std::to_string(i));
      if (!diff.empty()) return diff;
    }
    return "";
  }
  if (replayed.is_number_float()) {
    if (recorded.is_number()) {
      const double a = recorded.get<double>();
      const double b = replayed.get<double>();
      if (a == b || std::fabs(a - b) <= kReplayRtol * std::max(std::fabs(a), std::fabs(b))) return "";
      return where + ": recorded " + sci6(a) + ", replay gives " + sci6(b) + " (beyond " +
             detail::sci3(kReplayRtol) + " relative)";
    }
  } else if (replayed.is_number()) {
    if (recorded.is_number_integer() && recorded == replayed) return "";
  } else if (recorded == replayed) {
    return "";
  }
  return where + ": recorded " + shown(recorded) + ", replay gives " + shown(replayed);
}

// The integration settings the certificate's replay records, if they are ones a verdict can
// rest on.
std::optional<SimulationSettings> recorded_settings(const Certificate& cert, std::string& why) {
  if (!cert.replay) {
    why = "the certificate records no replay summary";
    return std::nullopt;
  }
  const SimulationSettings set = repeat_settings(cert.replay->integration);
  if (!(set.rtol > 0 && set.rtol <= kLoosestReplayRtol && set.atol > 0 &&
        set.atol <= kLoosestReplayAtol && std::isfinite(set.step) && set.step >= 0)) {
    why = "recorded integration settings (rtol " + detail::sci3(set.rtol) + ", atol " + detail::sci3(set.atol) +
          ") are looser than rtol " + detail::sci3(kLoosestReplayRtol) + ", atol " +
          detail::sci3(kLoosestReplayAtol) + ": a verdict would depend on them";
    return std::nullopt;
  }
  return set;
}

// The replay's domain ratios, and whether the run stayed in the certified domain.
std::string domain_text(const LmiParams& params, const SimulationSummary& s) {
  if (!params.rate_box) return "";
  std::string text = ", max |w|/rate box = " + vec_text({s.max_rate_ratio(0), s.max_rate_ratio(1), s.max_rate_ratio(2)});
  if (s.max_attitude_ratio) {
    text += ", max |phi|, |theta| / attitude box = " + vec_text({(*s.max_attitude_ratio)(0), (*s.max_attitude_ratio)(1)});
  }
  const bool left = s.failure && s.failure->kind == FailureKind::Domain;
  if (left) return text + " (the run left the certified domain)";
  if (!decided(s) || !s.constraints_held) return text;
  return text + (params.attitude_box ? " (x1 stayed in the attitude box, x2 and x2hat in the rate box)"
                                     : " (x2 and x2hat stayed in the rate box)");
}

// The replay summary in the certificate's format version: version 1 has no max_attitude_ratio
// (it had no attitude box, so the field is null in the replay); certificates written before
// actuator limits have no max_actuator_ratio (null without airframe.limits); certificates written
// before integration.arithmetic were replayed, and are replayed again, with libm's functions.
json replayed_as_recorded(const Certificate& cert, const json& recorded, const SimulationSummary& s) {
  json j = to_json(s);
  const json* integration = recorded.is_object() && recorded.contains("integration") ? &recorded["integration"] : nullptr;
  if (s.integration.arithmetic == Arithmetic::Libm && integration && integration->is_object() &&
      !integration->contains("arithmetic")) {
    j["integration"].erase("arithmetic");
  }
  if (cert.format_version < 2 && j.at("max_attitude_ratio").is_null()) j.erase("max_attitude_ratio");
  if (recorded.is_object() && !recorded.contains("max_actuator_ratio") && j.at("max_actuator_ratio").is_null()) {
    j.erase("max_actuator_ratio");
  }
  return j;
}

// `recorded` is the certificate's replay as written, so that a field the typed summary does not
// know is still compared (and named) rather than dropped.
void check_replay(const Certificate& cert, const json& recorded_json, const Problem& problem, bool required,
                  Checks& out) {
  if (!problem.scenario || !problem.controller) {
    if (cert.replay) {
      out.add("replay", false,
              "the certificate records a replay summary, but the embedded problem has no "
              "controller and scenario to replay");
    } else if (required) {
      out.add("replay", false,
              "--require-replay: the embedded problem has no controller and scenario, so the "
              "gains were not replayed (pin the problem file with --problem)");
    } else {
      out.add("replay", true, "no scenario: nothing to replay");
    }
    return;
  }
  std::string unusable;
  const std::optional<SimulationSettings> recorded = recorded_settings(cert, unusable);
  SimulationSummary s;
  try {
    s = replay(problem, cert, recorded.value_or(SimulationSettings{}));
  } catch (const InputError& e) {
    out.add("replay", false, std::string("cannot replay the closed loop: ") + e.what());
    return;
  }
  const std::vector<double> e1(s.max_e1_ratio.data(), s.max_e1_ratio.data() + 4);
  const std::vector<double> e2(s.max_e2_ratio.data(), s.max_e2_ratio.data() + 4);
  // The Lipschitz-type ratio is reported, not judged: above 1 the LMI's assumption did not
  // hold along this run, so the replay (not the theorem) is what shows these bounds held.
  const std::string ratios =
      "max |e1|/kb1 = " + vec_text(e1) + ", max |e2|/kb2 = " + vec_text(e2) +
      ", max |F|^2/(M1|x1til|^2 + M2|x2til|^2) = " + num(s.max_lipschitz_ratio) +
      (s.max_lipschitz_ratio > 1.0 ? " (> 1: the LMI's Lipschitz-type bound did not hold along this run)" : "") +
      domain_text(problem.lmi, s) +
      (s.max_actuator_ratio ? ", max actuator use / limits (thrust, tau) = " +
                                  vec_text({s.max_actuator_ratio->thrust, s.max_actuator_ratio->torque(0),
                                            s.max_actuator_ratio->torque(1), s.max_actuator_ratio->torque(2)})
                            : std::string());
  std::string bad;
  if (!decided(s)) {
    bad = "the replay gives no verdict: " + s.failure->reason;
  } else if (!s.constraints_held) {
    bad = !s.failure                                  ? "the closed loop with the certified gains violates a constraint"
          : s.failure->kind == FailureKind::Domain   ? "the closed loop with the certified gains leaves the certified domain"
          : s.failure->kind == FailureKind::Actuator ? "the closed loop with the certified gains exceeds an actuator limit"
                                                     : "the closed loop with the certified gains violates a constraint";
    if (s.failure) {
      bad += " at t = " + num(s.failure->time) +
             (s.failure->channel.empty() ? "" : " (" + s.failure->channel + ")") + ": " +
             s.failure->reason;
    }
  }
  const std::string why = !unusable.empty() ? unusable
                          : replay_difference(recorded_json, replayed_as_recorded(cert, recorded_json, s), "/replay");
  if (!why.empty()) bad += (bad.empty() ? "" : "; ") + why;
  const std::string empirical = s.empirical ? std::string(empirical_note()) + "; " : "";
  // A replay in libm's arithmetic repeats the synthesising machine's last bits only where the
  // C library chose the same variant of sin, cos and pow: say so, since a rejection can come
  // from that alone (re-synthesise to record the portable arithmetic).
  const std::string libm_note =
      s.integration.arithmetic == Arithmetic::Libm
          ? "; replayed with the C library's sin, cos and pow, as this certificate's replay was (it records no "
            "integration.arithmetic): fields compared to 1e-9 can differ where the processor's libm variant differs "
            "from the synthesising machine's; synth now records the portable arithmetic"
          : "";
  out.add("replay", bad.empty(),
          empirical +
              (bad.empty() ? std::string("every constraint held, every recorded field agrees with "
                                         "the replay; ")
                           : bad + "; ") +
              ratios + libm_note);
}

}  // namespace helisynth::verify_detail
