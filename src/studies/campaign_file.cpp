// A campaign's header line, checked (sweep_file.hpp's read_campaign_header): merge and --resume
// read it through read_sweep_header, which hands a "kind": "campaign" header here.
#include <cstdint>

#include "helisynth/campaign.hpp"
#include "helisynth/error.hpp"
#include "helisynth/sweep_file.hpp"

namespace helisynth {

using nlohmann::json;

namespace {

[[noreturn]] void bad_field(const std::string& where, const std::string& field, const std::string& what) {
  throw InputError("", where + ": campaign header field \"" + field + "\": " + what);
}

const json& field(const json& header, const std::string& name, const std::string& where) {
  const auto it = header.find(name);
  if (it == header.end()) bad_field(where, name, "missing");
  return *it;
}

}  // namespace

SweepHeader read_campaign_header(const json& header, const std::string& where, std::size_t max_points) {
  SweepHeader h;
  h.kind = "campaign";
  h.document = header;
  if (field(header, "helisynth_campaign", where) != 1) bad_field(where, "helisynth_campaign", "expected 1");
  const json& digest = field(header, "campaign_sha256", where);
  const bool hex = digest.is_string() && digest.get_ref<const std::string&>().size() == 64 &&
                   digest.get_ref<const std::string&>().find_first_not_of("0123456789abcdef") == std::string::npos;
  if (!hex) bad_field(where, "campaign_sha256", "expected 64 hex digits");
  h.sweep_sha256 = digest.get<std::string>();
  if (!field(header, "problem_sha256", where).is_string()) bad_field(where, "problem_sha256", "expected a string");
  const json& points = field(header, "points", where);
  if (!points.is_number_integer() || points.get<std::int64_t>() < 1 ||
      points.get<std::uint64_t>() > std::min<std::uint64_t>(max_points, kMaxCampaignSamples)) {
    bad_field(where, "points", "expected an integer in [1, " + std::to_string(max_points) + "] (--max-points)");
  }
  h.points = points.get<std::size_t>();
  if (!field(header, "seed", where).is_number_unsigned()) bad_field(where, "seed", "expected an integer >= 0");
  const json& keys = field(header, "keys", where);
  if (!keys.is_array() || keys.empty()) bad_field(where, "keys", "expected a non-empty array of {key, lo, hi}");
  read_shard_field(header, where, h);
  return h;
}

}  // namespace helisynth
