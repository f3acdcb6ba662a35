// verify --campaign (campaign.hpp): a campaign file re-derived from its source and its header's
// options: the header, the draws of every record, K records (or all) replayed again and compared
// field by field, and the summary recomputed.
#include <algorithm>
#include <random>
#include <set>

#include "formats/format.hpp"
#include "helisynth/campaign.hpp"
#include "helisynth/error.hpp"
#include "helisynth/json_io.hpp"
#include "helisynth/sweep_file.hpp"

namespace helisynth {

using nlohmann::json;

namespace {

std::string shown(const json& v) {
  const std::string t = v.dump();
  return t.size() > 60 ? t.substr(0, 60) + "..." : t;
}

// The first field (by name) where two objects differ, or "".
std::string first_difference(const json& found, const json& expected) {
  std::set<std::string> keys;
  for (auto it = found.begin(); it != found.end(); ++it) keys.insert(it.key());
  for (auto it = expected.begin(); it != expected.end(); ++it) keys.insert(it.key());
  for (const std::string& k : keys) {
    const json a = found.value(k, json("(absent)")), b = expected.value(k, json("(absent)"));
    if (a != b) return "\"" + k + "\": recorded " + shown(a) + ", re-derived " + shown(b);
  }
  return "";
}

std::vector<Uncertain> uncertain_from_header(const json& header) {
  std::vector<Uncertain> out;
  for (const json& k : header.at("keys")) {
    Uncertain u;
    u.key = k.at("key").get<std::string>();
    u.scaled = k.at("scaled").get<bool>();
    u.lo = k.at("spec").at(0).get<double>();
    u.hi = k.at("spec").at(1).get<double>();
    out.push_back(u);
  }
  return out;
}

CampaignOptions options_from_header(const json& header, const SweepHeader& h) {
  CampaignOptions o;
  o.seed = header.at("seed").get<std::uint64_t>();
  o.samples = h.points;
  o.beta = header.at("beta").get<double>();
  if (!header.at("probability").is_null()) o.probability = header.at("probability").get<double>();
  o.shard_index = h.shard_index;
  o.shard_count = h.shard_count;
  return o;
}

// The records of the file, checked for index order within the shard and for their draws.
void check_records(const CampaignPlan& plan, const std::vector<json>& records, std::vector<Check>& out) {
  const std::vector<std::size_t> expected = plan.indices();
  std::string bad;
  if (records.size() != expected.size()) {
    bad = std::to_string(records.size()) + " records, the header's shard has " + std::to_string(expected.size());
  }
  for (std::size_t r = 0; r < records.size() && bad.empty(); ++r) {
    const json& rec = records[r];
    if (!rec.is_object() || !rec.contains("index") || rec["index"] != expected[r]) {
      bad = "record " + std::to_string(r) + " has index " + shown(rec.value("index", json())) + ", expected " +
            std::to_string(expected[r]) + " (index order)";
      break;
    }
    const std::vector<json> values = plan.values(expected[r]);
    for (std::size_t a = 0; a < values.size() && bad.empty(); ++a) {
      const json& found = rec.value("values", json::object()).value(plan.ranges()[a].key, json());
      if (found != values[a]) {
        bad = "sample " + std::to_string(expected[r]) + ": " + plan.ranges()[a].key + " = " + shown(found) +
              " is not the draw of MODEL.md section 8 (" + shown(values[a]) + ")";
      }
    }
  }
  out.push_back({"draws", bad.empty(),
                 bad.empty() ? "every record's values are the draws of MODEL.md section 8 for its index and the seed"
                             : bad});
}

void check_replays(const CampaignPlan& plan, const std::vector<json>& records, const CampaignCheckOptions& o,
                   std::vector<Check>& out) {
  std::vector<std::size_t> chosen(records.size());
  for (std::size_t r = 0; r < chosen.size(); ++r) chosen[r] = r;
  std::string which = "every record";
  if (o.recheck && *o.recheck < records.size()) {
    // A partial Fisher-Yates shuffle driven by the generator of MODEL.md section 8.
    for (std::size_t j = 0; j < *o.recheck; ++j) {
      const double U = campaign_uniform(o.recheck_seed, j, 0);
      const std::size_t pick = j + static_cast<std::size_t>(U * static_cast<double>(chosen.size() - j));
      std::swap(chosen[j], chosen[std::min(pick, chosen.size() - 1)]);
    }
    chosen.resize(*o.recheck);
    std::sort(chosen.begin(), chosen.end());
    which = std::to_string(*o.recheck) + " record(s) chosen by --recheck-seed " + std::to_string(o.recheck_seed);
  }
  std::string bad;
  for (const std::size_t r : chosen) {
    const std::size_t index = records[r].at("index").get<std::size_t>();
    const std::string diff = first_difference(records[r], plan.record(index));
    if (!diff.empty()) {
      bad = "sample " + std::to_string(index) + ": " + diff;
      break;
    }
  }
  out.push_back({"replays", bad.empty(), bad.empty() ? which + " replayed again: equal field by field" : bad});
}

}  // namespace

Verdict verify_campaign(const std::string& source, const std::string& campaign, const CampaignCheckOptions& o) {
  LineReader in = LineReader::open(campaign);
  std::string line;
  if (!in.next(line)) throw InputError("", campaign + ": empty (no campaign header)");
  const json header = parse_json_line(line, in);
  const SweepHeader h = read_sweep_header(header, campaign + ":1", SIZE_MAX);
  if (h.kind != "campaign") throw InputError("", campaign + ": a sweep's output, not a campaign's");
  std::vector<json> records;
  while (in.next(line)) {
    if (!line.empty()) records.push_back(parse_json_line(line, in));
  }
  CampaignSource src = load_campaign_source(source, o.limits);
  // A header without integration.arithmetic was written before the setting existed, in libm's
  // arithmetic: re-derived in it (the header comparison below still checks every other field).
  const json* integration = header.contains("integration") ? &header["integration"] : nullptr;
  if (integration && integration->is_object() && !integration->contains("arithmetic")) {
    src.settings.arithmetic = Arithmetic::Libm;
  }
  const CampaignPlan plan(std::move(src), uncertain_from_header(header), options_from_header(header, h));
  Verdict v;
  v.status = "campaign of " + std::to_string(h.points) + " samples";
  const std::string header_diff = first_difference(header, plan.header());
  v.checks.push_back({"header", header_diff.empty(),
                      header_diff.empty() ? "the header (campaign_sha256 " + h.sweep_sha256.substr(0, 12) +
                                                ") is the one " + source + " and its options give"
                                          : header_diff});
  if (header_diff.empty()) {
    check_records(plan, records, v.checks);
    if (v.checks.back().passed) check_replays(plan, records, o, v.checks);
  }
  const CampaignSummary s = summarise_campaign(header, records);
  v.checks.push_back({"bound", true,
                      "recomputed from the records: " + std::to_string(s.violations + s.undecided) + " of " +
                          std::to_string(s.samples) + " violated or undecided, p <= " + detail::num6(s.bound) +
                          " at confidence " + detail::num6(1.0 - s.beta) +
                          " (about the declared distribution, not a proof for every point of the box" +
                          (s.source_kind == "problem" || s.off_nominal > 0 ? "; empirical off nominal)" : ")")});
  if (!o.summary.empty()) {
    json expected = to_json(s);
    expected["campaign_sha256"] = header.at("campaign_sha256");
    expected["shard"] = header.at("shard");
    const std::string diff = first_difference(read_json_file(o.summary), expected);
    v.checks.push_back({"summary", diff.empty(),
                        diff.empty() ? o.summary + " is the summary of these records" : o.summary + ": " + diff});
  }
  v.valid = std::all_of(v.checks.begin(), v.checks.end(), [](const Check& c) { return c.passed; });
  return v;
}

}  // namespace helisynth
