// A campaign's plan (campaign.hpp): the --uncertain grammar, the ranges in the problem, the
// draws of a sample, the header and its digest, and one sample's record.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>

#include "formats/format.hpp"
#include "helisynth/campaign.hpp"
#include "helisynth/error.hpp"
#include "helisynth/json.hpp"
#include "helisynth/problem_edit.hpp"
#include "helisynth/sha256.hpp"

namespace helisynth {

using nlohmann::json;

namespace {

bool parse_number(const std::string& text, double& out) {
  if (text.empty()) return false;
  char* end = nullptr;
  out = std::strtod(text.c_str(), &end);
  return end == text.c_str() + text.size() && std::isfinite(out);
}

// A key below scenario.plant or scenario.disturbance on a problem that leaves them out: the
// nominal plant is the airframe, the nominal disturbance zero, written in so that the key
// resolves (and a scaled key has its nominal value).
void fill_nominal(json& doc, const std::string& key) {
  if (!doc.contains("scenario") || !doc["scenario"].is_object()) return;
  json& scenario = doc["scenario"];
  if (key.rfind("scenario.plant", 0) == 0 && !scenario.contains("plant") && doc.contains("airframe")) {
    scenario["plant"] = {{"mass", doc["airframe"].value("mass", json(nullptr))},
                         {"inertia", doc["airframe"].value("inertia", json(nullptr))}};
  }
  if (key.rfind("scenario.disturbance", 0) == 0 && !scenario.contains("disturbance")) {
    scenario["disturbance"] = {{"force", 0.0}, {"torque", {0.0, 0.0, 0.0}}};
  }
}

json element_json(const std::vector<double>& v, bool array) { return array ? json(v) : json(v.front()); }

}  // namespace

Uncertain parse_uncertain(const std::string& text) {
  const auto eq = text.find('=');
  const std::string bad = "--uncertain '" + text + "': ";
  if (eq == std::string::npos || eq == 0) throw InputError("", bad + "expected KEY=LO:HI or KEY=*LO:HI");
  Uncertain u;
  u.key = text.substr(0, eq);
  std::string spec = text.substr(eq + 1);
  if (!spec.empty() && spec[0] == '*') {
    u.scaled = true;
    spec.erase(0, 1);
  }
  const auto colon = spec.find(':');
  if (colon == std::string::npos || !parse_number(spec.substr(0, colon), u.lo) ||
      !parse_number(spec.substr(colon + 1), u.hi)) {
    throw InputError("", bad + "expected KEY=LO:HI or KEY=*LO:HI with finite numbers LO <= HI");
  }
  if (!(u.lo <= u.hi)) throw InputError("", bad + "LO must be at most HI");
  return u;
}

CampaignPlan::CampaignPlan(CampaignSource source, std::vector<Uncertain> uncertain, CampaignOptions options)
    : source_(std::move(source)), options_(options) {
  if (uncertain.empty()) throw InputError("", "clear: at least one --uncertain KEY=LO:HI is needed");
  if (options_.jobs < 1) throw InputError("", "clear: -j must be at least 1");
  if (options_.shard_count < 1 || options_.shard_index >= options_.shard_count) {
    throw InputError("", "clear: --shard I/N needs 0 <= I < N");
  }
  if (options_.samples < 1 || options_.samples > kMaxCampaignSamples) {
    throw InputError("", "clear: --samples must be in [1, 2^40], got " + std::to_string(options_.samples));
  }
  if (!(options_.beta > 0.0 && options_.beta < 1.0)) throw InputError("", "clear: the confidence must be in (0, 1)");
  for (const Uncertain& u : uncertain) {
    for (const Range& r : ranges_) {
      if (r.key == u.key) throw InputError("", "--uncertain " + u.key + ": given twice");
    }
    fill_nominal(source_.problem, u.key);
    Range r;
    r.key = u.key;
    try {
      r.pointer = numeric_key(source_.problem, u.key);
    } catch (const InputError& e) {
      throw InputError(e.path(), "--uncertain " + e.reason());
    }
    const json& nominal = source_.problem.at(r.pointer);
    r.array = nominal.is_array();
    for (const json& v : r.array ? nominal : json::array({nominal})) {
      const double x = v.get<double>();
      // A factor range of a negative nominal value is reversed (lo <= hi always).
      const double a = u.scaled ? x * u.lo : u.lo, b = u.scaled ? x * u.hi : u.hi;
      r.lo.push_back(std::min(a, b));
      r.hi.push_back(std::max(a, b));
    }
    draws_ += r.lo.size();
    ranges_.push_back(std::move(r));
    scaled_.push_back(u.scaled);
    spec_.push_back({u.lo, u.hi});
  }
  if (draws_ > kMaxDrawsPerSample) {
    throw InputError("", "clear: " + std::to_string(draws_) + " draws per sample, more than MODEL.md's 65536");
  }
  // The nominal scenario's reference at its sample times, shared by every replay whose
  // reference, step and horizon the draws leave as they are (the others compute their own).
  try {
    const Problem nominal = problem_from_json(source_.problem);
    if (nominal.scenario) sample_reference_ = sample_reference(*nominal.scenario, source_.settings.arithmetic);
  } catch (const InputError&) {
    // Each sample reports what is wrong with its problem in its record.
  }
}

std::vector<json> CampaignPlan::values(std::size_t index) const {
  std::vector<json> out;
  std::uint64_t k = 0;
  for (const Range& r : ranges_) {
    std::vector<double> v;
    for (std::size_t e = 0; e < r.lo.size(); ++e) {
      v.push_back(campaign_value(r.lo[e], r.hi[e], campaign_uniform(options_.seed, index, k++)));
    }
    out.push_back(element_json(v, r.array));
  }
  return out;
}

json CampaignPlan::document_at(const std::vector<json>& values) const {
  json doc = source_.problem;
  // An array key's value is the array of its drawn elements (set_at would set every element
  // to one value).
  for (std::size_t a = 0; a < ranges_.size(); ++a) {
    if (ranges_[a].array) {
      doc.at(ranges_[a].pointer) = values[a];
    } else {
      set_at(doc, ranges_[a].pointer, values[a]);
    }
  }
  return doc;
}

json CampaignPlan::sample_document(std::size_t index) const { return document_at(values(index)); }

ClosedLoopSpec CampaignPlan::spec_of(const json& document) const {
  const Problem problem = problem_from_json(document);
  ClosedLoopSpec spec = make_closed_loop_spec(problem, source_.L1, source_.L2, source_.eps1, source_.eps2);
  spec.sample_reference = sample_reference_;
  return spec;
}

SimulationSettings CampaignPlan::settings_of(const ClosedLoopSpec& spec) const {
  SimulationSettings s = source_.settings;
  s.law = spec.controller.law;
  return s;
}

std::vector<std::size_t> CampaignPlan::indices() const {
  std::vector<std::size_t> out;
  for (std::size_t i = options_.shard_index; i < options_.samples; i += options_.shard_count) out.push_back(i);
  return out;
}

json CampaignPlan::header() const {
  json keys = json::array();
  for (std::size_t a = 0; a < ranges_.size(); ++a) {
    const Range& r = ranges_[a];
    keys.push_back({{"key", r.key}, {"scaled", static_cast<bool>(scaled_[a])}, {"spec", spec_[a]},
                    {"lo", element_json(r.lo, r.array)}, {"hi", element_json(r.hi, r.array)}});
  }
  const SimulationSettings& s = source_.settings;
  json integration = integration_identity(s);
  // Campaigns in libm's arithmetic (of a certificate that records none) have the header, and so
  // the digest, that they had before the setting existed.
  if (s.arithmetic == Arithmetic::Libm) integration.erase("arithmetic");
  const json probability = options_.probability ? json(*options_.probability) : json(nullptr);
  // Everything that changes a record goes into the digest: the nominal problem, the gains and
  // eps1, eps2, the keys and ranges, the seed, the sample count and the integration.
  const json identity = {{"problem", source_.problem}, {"source", source_.kind}, {"digest", source_.digest},
                         {"L1", source_.L1}, {"L2", source_.L2},
                         {"eps", {source_.eps1, source_.eps2}}, {"keys", keys}, {"seed", options_.seed},
                         {"points", options_.samples}, {"beta", options_.beta}, {"probability", probability},
                         {"integration", integration}};
  return {{"helisynth_campaign", 1},
          {"kind", "campaign"},
          {"campaign_sha256", sha256_hex(canonical_serialisation(identity))},
          {"problem_sha256", source_.digest},
          {"source", source_.kind},
          {"points", options_.samples},
          {"seed", options_.seed},
          {"beta", options_.beta},
          {"probability", probability},
          {"keys", keys},
          {"integration", integration},
          {"shard", {options_.shard_index, options_.shard_count}}};
}

double worst_ratio(const SimulationSummary& s) {
  if (s.failure && (s.failure->kind == FailureKind::Plant || s.failure->kind == FailureKind::NonFinite ||
                    s.failure->kind == FailureKind::Integration)) {
    return std::numeric_limits<double>::infinity();
  }
  double worst = std::max(s.max_e1_ratio.maxCoeff(), s.max_e2_ratio.maxCoeff());
  worst = std::max(worst, s.max_rate_ratio.maxCoeff());  // 0 without a rate box
  if (s.max_attitude_ratio) worst = std::max(worst, s.max_attitude_ratio->maxCoeff());
  if (s.max_actuator_ratio) {
    worst = std::max({worst, s.max_actuator_ratio->thrust, s.max_actuator_ratio->torque.maxCoeff()});
  }
  // A located crossing sits at the bound (ratio 1 up to the location's tolerance).
  return s.failure ? std::max(worst, 1.0) : worst;
}

json campaign_record(std::size_t index, const json& values, const SimulationSummary& s, bool off_nominal) {
  const json summary = to_json(s);
  const double worst = worst_ratio(s);
  json j = {{"index", index},
            {"values", values},
            {"constraints_held", s.constraints_held},
            {"decided", decided(s)},
            {"failure", summary.at("failure")},
            {"off_nominal", off_nominal},
            {"worst_ratio", std::isfinite(worst) ? json(worst) : json(nullptr)},
            {"steps", s.integration.steps},
            {"error", nullptr}};
  for (auto it = summary.begin(); it != summary.end(); ++it) {
    const std::string& key = it.key();
    if (key.rfind("max_", 0) == 0 && key.size() > 10 && key.compare(key.size() - 6, 6, "_ratio") == 0) {
      j[key] = it.value();
    }
  }
  return j;
}

json CampaignPlan::record(std::size_t index) const {
  const std::vector<json> drawn = values(index);
  json values_object = json::object();
  for (std::size_t a = 0; a < ranges_.size(); ++a) values_object[ranges_[a].key] = drawn[a];
  try {
    const ClosedLoopSpec spec = spec_of(document_at(drawn));
    return campaign_record(index, values_object, simulate(spec, settings_of(spec)), off_nominal(spec));
  } catch (const std::exception& e) {
    return failed_record(index, e.what());
  }
}

BatchRun CampaignPlan::run_point_record(std::size_t index, const Eigen::VectorXd&) const { return {record(index), {}}; }

json CampaignPlan::failed_record(std::size_t index, const std::string& error) const {
  const std::vector<json> drawn = values(index);
  json values_object = json::object();
  for (std::size_t a = 0; a < ranges_.size(); ++a) values_object[ranges_[a].key] = drawn[a];
  return {{"index", index},       {"values", values_object}, {"constraints_held", false}, {"decided", false},
          {"failure", nullptr},   {"off_nominal", nullptr},  {"worst_ratio", nullptr},    {"steps", nullptr},
          {"error", error}};
}

}  // namespace helisynth
