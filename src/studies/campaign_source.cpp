// Where a campaign's gains come from (a certificate, or a problem with gains), and the problem
// file of one point of the box that simulate replays as it is (campaign.hpp).
#include "formats/format.hpp"
#include "helisynth/campaign.hpp"
#include "helisynth/certificate.hpp"
#include "helisynth/error.hpp"
#include "helisynth/json_io.hpp"
#include "helisynth/problem.hpp"

namespace helisynth {

using nlohmann::json;

namespace {

[[noreturn]] void bad(const std::string& file, const InputError& e) {
  throw InputError("", file + ": " + (e.path().empty() ? e.reason() : std::string(e.what())));
}

CampaignSource from_certificate(const json& j, const std::string& file) {
  const Certificate cert = certificate_from_json(j);
  if (cert.status != SolveStatus::Feasible) {
    throw InputError("", file + ": /status: the certificate claims \"" + std::string(to_string(cert.status)) +
                             "\", not \"feasible\": it certifies no gains to clear");
  }
  if (problem_digest(cert.problem) != cert.problem_sha256) {
    throw InputError("", file + ": /problem_sha256: not the digest of the embedded problem (run helisynth verify)");
  }
  CampaignSource s;
  s.kind = "certificate";
  s.problem = cert.problem;
  s.digest = cert.problem_sha256;
  s.L1 = cert.gains.L1;
  s.L2 = cert.gains.L2;
  s.eps1 = cert.decision.epsilon[0];
  s.eps2 = cert.decision.epsilon[1];
  if (cert.replay) {
    // The settings the certificate's own replay used: a campaign replays the way synth did.
    s.settings = repeat_settings(cert.replay->integration);
  }
  return s;
}

CampaignSource from_problem(const json& j, const std::string& file) {
  const Problem p = problem_from_json(j);
  if (!p.gains) throw InputError("", file + ": /gains: the problem has no gains (clear a certificate, or add gains)");
  for (int i = 0; i < 2; ++i) {
    if (p.lmi.epsilon[static_cast<std::size_t>(i)].free) {
      throw InputError("", file + ": /lmi/epsilon/" + std::to_string(i) + ": eps" + std::to_string(i + 1) +
                               " is a decision variable; clear the certificate for its solved value");
    }
  }
  CampaignSource s;
  s.kind = "problem";
  s.problem = j;
  s.digest = problem_digest(j);
  s.L1 = p.gains->L1;
  s.L2 = p.gains->L2;
  s.eps1 = p.lmi.epsilon[0].value;
  s.eps2 = p.lmi.epsilon[1].value;
  return s;
}

}  // namespace

CampaignSource load_campaign_source(const std::string& path, const ReadLimits& limits) {
  const json j = read_json_file(path, limits);
  CampaignSource s;
  try {
    const bool certificate = j.is_object() && j.contains("format_version") && j.contains("problem_sha256");
    s = certificate ? from_certificate(j, path) : from_problem(j, path);
    const Problem p = problem_from_json(s.problem);
    if (!p.controller || !p.scenario) {
      throw InputError("", path + ": the problem has no controller and scenario: there is no closed loop to clear");
    }
  } catch (const InputError& e) {
    if (e.path().empty()) throw;
    bad(path, e);
  }
  return s;
}

json replayable_problem(const CampaignPlan& plan, const std::vector<json>& values) {
  json doc = plan.document_at(values);
  const CampaignSource& s = plan.source();
  doc["gains"] = {{"L1", s.L1}, {"L2", s.L2}};
  // eps1, eps2 fixed as the controller used them (the certificate's solved values); the other
  // multipliers as the problem declares them (they do not enter the replay).
  const Problem p = problem_from_json(doc);
  json eps = json::array();
  for (int i = 0; i < epsilon_count(p.lmi); ++i) {
    const EpsilonSpec& e = p.lmi.epsilon[static_cast<std::size_t>(i)];
    if (i < 2) {
      eps.push_back(i == 0 ? s.eps1 : s.eps2);
    } else if (!epsilon_used(p.lmi, i)) {
      eps.push_back(nullptr);
    } else {
      eps.push_back(e.free ? json{{"min", e.min}, {"max", e.max}} : json(e.value));
    }
  }
  doc["lmi"]["epsilon"] = eps;
  const SimulationSettings& set = s.settings;
  std::string note = "A point of a clearance campaign over " + std::string(s.kind == "certificate" ? "the certificate of " : "") +
                     "problem " + s.digest.substr(0, 12) + ", with its gains embedded. Replay: helisynth simulate FILE";
  const SimulationSettings defaults;
  if (set.integrator != defaults.integrator || set.rtol != defaults.rtol || set.atol != defaults.atol ||
      set.step != defaults.step) {
    note += " --integrator " + std::string(to_string(set.integrator)) + " --rtol " + detail::format_number("%.17g", set.rtol) +
            " --atol " + detail::format_number("%.17g", set.atol) +
            (set.step > 0 ? " --step " + detail::format_number("%.17g", set.step) : std::string());
  }
  if (set.arithmetic == Arithmetic::Libm) {
    note += " (the campaign replayed in libm's arithmetic, as its certificate records no integration.arithmetic; "
            "simulate uses the portable one, so the last digits of its ratios can differ)";
  }
  doc["description"] = note;
  return doc;
}

}  // namespace helisynth
