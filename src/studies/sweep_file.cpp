// A sweep's output file: the header check shared by --resume and merge, the merge of shard
// outputs, and the scan --resume makes before it changes anything (sweep_file.hpp).
#include "helisynth/sweep_file.hpp"

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <optional>
#include <utility>

#include "helisynth/error.hpp"

namespace helisynth {
namespace {

using nlohmann::json;

[[noreturn]] void bad_field(const std::string& where, const std::string& field, const std::string& what,
                            const char* kind = "sweep") {
  throw InputError("", where + ": " + kind + " header field \"" + field + "\": " + what);
}

const json& field(const json& header, const std::string& name, const std::string& where) {
  const auto it = header.find(name);
  if (it == header.end()) bad_field(where, name, "missing");
  return *it;
}

std::string shown(const json& value) {
  std::string text = value.dump(-1, ' ', false, json::error_handler_t::replace);
  return text.size() > 40 ? text.substr(0, 40) + "..." : text;
}

// A non-negative JSON integer (parsed ones are unsigned, built ones may be signed).
std::optional<std::uint64_t> count_of(const json& v) {
  if (v.is_number_unsigned()) return v.get<std::uint64_t>();
  if (v.is_number_integer() && v.get<std::int64_t>() >= 0) return static_cast<std::uint64_t>(v.get<std::int64_t>());
  return std::nullopt;
}

std::size_t integer_field(const json& header, const std::string& name, const std::string& where, std::size_t lo,
                          std::size_t hi) {
  const json& v = field(header, name, where);
  const std::optional<std::uint64_t> n = count_of(v);
  if (!n || *n < lo || *n > hi) {
    bad_field(where, name, "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                               "], got " + shown(v));
  }
  return static_cast<std::size_t>(*n);
}

bool is_hex_digest(const json& v) {
  if (!v.is_string()) return false;
  const std::string& s = v.get_ref<const std::string&>();
  return s.size() == 64 && s.find_first_not_of("0123456789abcdef") == std::string::npos;
}

// The points the header's axes span, saturated at max_points + 1 (more is over the cap anyway).
std::size_t axes_points(const json& header, const std::string& where, std::size_t max_points) {
  const std::size_t cap = max_points == SIZE_MAX ? SIZE_MAX : max_points + 1;
  const json& axes = field(header, "axes", where);
  if (!axes.is_array() || axes.empty()) bad_field(where, "axes", "expected a non-empty array of {key, values}");
  const json& zip = field(header, "zip", where);
  if (!zip.is_boolean()) bad_field(where, "zip", "expected true or false, got " + shown(zip));
  const bool zipped = zip.get<bool>();
  std::size_t points = 1;
  if (zipped) points = axes[0].is_object() && axes[0].contains("values") ? axes[0]["values"].size() : 0;
  for (std::size_t a = 0; a < axes.size(); ++a) {
    const json& axis = axes[a];
    const std::string name = "axes/" + std::to_string(a);
    if (!axis.is_object() || !axis.contains("key") || !axis["key"].is_string() || !axis.contains("values") ||
        !axis["values"].is_array()) {
      bad_field(where, name, "expected {\"key\": string, \"values\": array}");
    }
    const std::size_t n = axis["values"].size();
    if (zipped) {
      if (n != points) bad_field(where, name, "zip axes of different lengths");
    } else {
      points = (n != 0 && points > cap / n) ? cap : points * n;
    }
  }
  return points;
}

}  // namespace

SweepHeader read_sweep_header(const json& header, const std::string& where, std::size_t max_points) {
  if (header.is_object() && header.contains("kind") && header["kind"] == "campaign") {
    return read_campaign_header(header, where, max_points);
  }
  if (!header.is_object() || !header.contains("helisynth_sweep")) {
    throw InputError("", where + ": no sweep header (not a helisynth sweep file)");
  }
  integer_field(header, "helisynth_sweep", where, 1, 1);
  SweepHeader h;
  h.document = header;
  const json& digest = field(header, "sweep_sha256", where);
  if (!is_hex_digest(digest)) bad_field(where, "sweep_sha256", "expected 64 hex digits, got " + shown(digest));
  h.sweep_sha256 = digest.get<std::string>();
  if (!field(header, "problem_sha256", where).is_string()) bad_field(where, "problem_sha256", "expected a string");
  const std::optional<std::uint64_t> points = count_of(field(header, "points", where));
  if (points && *points > max_points) {
    bad_field(where, "points",
              over_max_points("a sweep", static_cast<std::size_t>(std::min<std::uint64_t>(*points, SIZE_MAX)), max_points));
  }
  h.points = integer_field(header, "points", where, 0, max_points);
  if (axes_points(header, where, max_points) != h.points) {
    bad_field(where, "points", std::to_string(h.points) + " is not the number of points its axes span");
  }
  if (!field(header, "replay", where).is_boolean()) bad_field(where, "replay", "expected true or false");
  integer_field(header, "warm_block", where, 1, SIZE_MAX);
  read_shard_field(header, where, h);
  return h;
}

SweepHeader read_campaign_header(const json& header, const std::string& where, std::size_t max_points) {
  SweepHeader h;
  h.kind = "campaign";
  h.document = header;
  if (field(header, "helisynth_campaign", where) != 1) bad_field(where, "helisynth_campaign", "expected 1", "campaign");
  const json& digest = field(header, "campaign_sha256", where);
  if (!is_hex_digest(digest)) bad_field(where, "campaign_sha256", "expected 64 hex digits, got " + shown(digest), "campaign");
  h.sweep_sha256 = digest.get<std::string>();
  if (!field(header, "problem_sha256", where).is_string()) bad_field(where, "problem_sha256", "expected a string", "campaign");
  h.points = integer_field(header, "points", where, 1, max_points);
  if (!count_of(field(header, "seed", where))) bad_field(where, "seed", "expected an integer >= 0", "campaign");
  const json& keys = field(header, "keys", where);
  if (!keys.is_array() || keys.empty()) bad_field(where, "keys", "expected a non-empty array of {key, lo, hi}", "campaign");
  read_shard_field(header, where, h);
  return h;
}

void read_shard_field(const json& header, const std::string& where, SweepHeader& h) {
  const json& shard = field(header, "shard", where);
  const bool pair = shard.is_array() && shard.size() == 2;
  const std::optional<std::uint64_t> i = pair ? count_of(shard[0]) : std::nullopt;
  const std::optional<std::uint64_t> n = pair ? count_of(shard[1]) : std::nullopt;
  if (!i || !n || *i >= *n) bad_field(where, "shard", "expected [I, N] with integers 0 <= I < N, got " + shown(shard));
  h.shard_index = static_cast<std::size_t>(*i);
  h.shard_count = static_cast<std::size_t>(*n);
}

void require_same_sweep(const SweepHeader& found, const SweepHeader& expected, bool same_shard,
                        const std::string& where, const std::string& other) {
  if (found.kind != expected.kind) {
    throw InputError("", where + ": a " + found.kind + "'s output, not a " + expected.kind + "'s like " + other +
                             " (a campaign and a sweep do not mix)");
  }
  if (found.sweep_sha256 != expected.sweep_sha256) {
    const bool sweep = found.kind == "sweep";
    throw InputError("", where + ": the output of another " + found.kind + " than " + other +
                             (sweep ? " (other problem, grid or options: sweep_sha256 "
                                    : " (other source, keys, seed, count or integration: campaign_sha256 ") +
                             found.sweep_sha256.substr(0, 12) + " vs " + expected.sweep_sha256.substr(0, 12) + ")");
  }
  if (same_shard && (found.shard_index != expected.shard_index || found.shard_count != expected.shard_count)) {
    throw InputError("", where + ": the output of another shard (" + std::to_string(found.shard_index) + "/" +
                             std::to_string(found.shard_count) + ") than " + other + " (" +
                             std::to_string(expected.shard_index) + "/" + std::to_string(expected.shard_count) + ")");
  }
}

// ------------------------------------------------------------------------------------------
// Merge

void ShardMerger::add(LineReader& in) {
  std::string line;
  bool has_header = false;
  while (in.next(line)) {
    const std::string where = in.name() + ":" + std::to_string(in.number());
    if (line.empty()) continue;
    if (in.number() == 1) {
      json j;
      try {
        j = parse_json_line(line, in);
      } catch (const InputError&) {
        throw InputError("", where + ": no sweep header (not a helisynth sweep JSON Lines file)");
      }
      const SweepHeader h = read_sweep_header(j, where, max_points_);
      if (!header_) {
        header_ = h;
        first_name_ = in.name();
      } else {
        require_same_sweep(h, *header_, false, where, first_name_);
      }
      has_header = true;
      continue;
    }
    if (!has_header) throw InputError("", in.name() + ": no sweep header on line 1 (not a helisynth sweep JSON Lines file)");
    const json j = parse_json_line(line, in);
    const auto index = j.is_object() ? j.find("index") : j.end();
    if (index == j.end() || !index->is_number_unsigned()) throw InputError("", where + ": a record without an index");
    const std::uint64_t i = index->get<std::uint64_t>();
    if (i >= header_->points) {
      throw InputError("", where + ": index " + std::to_string(i) + " outside the grid of " +
                               std::to_string(header_->points) + " points");
    }
    if (!records_.emplace(static_cast<std::size_t>(i), line).second) duplicates_.push_back(static_cast<std::size_t>(i));
  }
  if (in.number() == 0) throw InputError("", in.name() + ": empty (no sweep header)");
  if (!has_header) throw InputError("", in.name() + ": no sweep header on line 1 (not a helisynth sweep JSON Lines file)");
}

Merged ShardMerger::finish() {
  if (!header_) throw InputError("", "merge: no shard files given");
  if (!duplicates_.empty()) {
    throw InputError("", "merge: duplicate indices " + index_list(duplicates_) + " (a point in more than one file)");
  }
  std::vector<std::size_t> missing;
  for (std::size_t i = 0; i < header_->points; ++i) {
    if (!records_.count(i)) missing.push_back(i);
  }
  if (!missing.empty()) {
    throw InputError("", "merge: missing indices " + index_list(missing) + " of " + std::to_string(header_->points) +
                             " (a shard absent or unfinished)");
  }
  Merged merged;
  merged.header = header_->document;
  merged.header["shard"] = {0, 1};
  for (auto& r : records_) merged.records.push_back(std::move(r.second));
  records_.clear();
  return merged;
}

Merged merge_shards(const std::vector<std::string>& paths, std::size_t max_points) {
  if (paths.empty()) throw InputError("", "merge: no shard files given");
  ShardMerger merger(max_points);
  for (const std::string& path : paths) {
    LineReader in = LineReader::open(path);
    merger.add(in);
  }
  return merger.finish();
}

// ------------------------------------------------------------------------------------------
// --resume

namespace {

[[noreturn]] void refuse(const std::string& where, const std::string& why) {
  throw InputError("", where + ": " + why + "; the file is left as it is");
}

// The header line of a file, checked against the plan's.
void check_header_line(const std::string& line, bool csv, const SweepHeader& expected, const LineReader& in,
                       const std::string& where) {
  if (csv && line.rfind("# ", 0) != 0) {
    refuse(where, "no '# {sweep header}' line (not a CSV written by this sweep)");
  }
  json j;
  try {
    j = parse_json_line(csv ? line.substr(2) : line, in);
  } catch (const InputError&) {
    refuse(where, "no sweep header");
  }
  require_same_sweep(read_sweep_header(j, where, SIZE_MAX), expected, true, where, "this " + expected.kind);
}

void check_values(const std::vector<json>& expected, const std::vector<json>& found, std::size_t index,
                  const std::string& where) {
  for (std::size_t a = 0; a < expected.size(); ++a) {
    if (found[a] != expected[a]) refuse(where, "values differ from the grid's point " + std::to_string(index));
  }
}

std::size_t json_record_index(const std::string& line, const ResumeTarget& plan, const LineReader& in,
                              const std::string& where) {
  json j;
  try {
    j = parse_json_line(line, in);
  } catch (const InputError&) {
    refuse(where, "not a record");
  }
  if (!j.is_object() || !j.contains("index") || !j["index"].is_number_unsigned() || !j.contains("values") ||
      !j["values"].is_object()) {
    refuse(where, "not a record");
  }
  const std::uint64_t index = j["index"].get<std::uint64_t>();
  if (index >= plan.points) refuse(where, "index " + std::to_string(index) + " outside the grid");
  std::vector<json> found;
  for (const std::string& key : plan.keys) found.push_back(j["values"].value(key, json()));
  check_values(plan.point(index), found, index, where);
  return static_cast<std::size_t>(index);
}

std::size_t csv_record_index(const std::string& line, const ResumeTarget& plan, std::size_t columns,
                             const std::string& where) {
  const std::vector<std::string> fields = parse_csv_line(line);
  const std::string& first = fields[0];
  if (fields.size() != columns || first.empty() || first.find_first_not_of("0123456789") != std::string::npos) {
    refuse(where, "not a record of this sweep");
  }
  std::uint64_t index = 0;
  const auto [end, ec] = std::from_chars(first.data(), first.data() + first.size(), index);
  if (ec != std::errc() || end != first.data() + first.size() || index >= plan.points) {
    refuse(where, "index " + (first.size() > 24 ? first.substr(0, 24) + "..." : first) + " outside the grid");
  }
  std::vector<json> found;
  for (std::size_t a = 0; a < plan.keys.size(); ++a) found.emplace_back(fields[1 + a]);
  std::vector<json> expected;
  for (const json& v : plan.point(index)) expected.emplace_back(parse_csv_line(csv_field(v))[0]);
  check_values(expected, found, index, where);
  return static_cast<std::size_t>(index);
}

}  // namespace

ResumeScan scan_for_resume(LineReader& in, const SweepPlan& plan, bool csv) {
  ResumeTarget target;
  target.header = plan.header();
  target.points = plan.grid().size();
  target.shard_index = plan.options().shard_index;
  target.shard_count = plan.options().shard_count;
  for (const Axis& axis : plan.grid().axes()) target.keys.push_back(axis.key);
  target.point = [&plan](std::size_t index) { return plan.grid().point(index); };
  return scan_for_resume(in, target, csv);
}

ResumeScan scan_for_resume(LineReader& in, const ResumeTarget& plan, bool csv) {
  const json& header = plan.header;
  const SweepHeader expected = read_sweep_header(header, "this " + std::string(header.contains("kind") ? "campaign" : "sweep"), SIZE_MAX);
  const std::string head = file_head(header, csv);
  const std::size_t columns = csv ? csv_columns(header).size() : 0;
  const std::size_t head_lines = csv ? 2 : 1;
  auto where = [&]() { return "--resume: " + in.name() + ":" + std::to_string(in.number()); };
  ResumeScan scan;
  std::string seen, line;  // the head lines read
  while (in.number() < head_lines && in.next(line)) {
    seen += line;
    if (!in.complete()) break;
    seen += '\n';
    if (in.number() == 1) check_header_line(line, csv, expected, in, where());
    if (in.number() == 2 && seen != head) refuse(where(), "not the CSV column names of this sweep");
  }
  if (in.number() < head_lines || !in.complete()) {
    // Empty, or cut inside its head: this sweep's when what is there is the start of its head.
    if (head.compare(0, seen.size(), seen) == 0) return scan;
    refuse("--resume: " + in.name(), "not this sweep's output (no complete sweep header)");
  }
  scan.fresh = false;
  scan.keep_bytes = in.complete_bytes();
  while (in.next(line)) {
    if (!in.complete()) break;  // a torn last record: cut
    const std::size_t index =
        csv ? csv_record_index(line, plan, columns, where()) : json_record_index(line, plan, in, where());
    if (index % plan.shard_count != plan.shard_index) refuse(where(), "index " + std::to_string(index) + " is not in this shard");
    if (!scan.done.insert(index).second) refuse(where(), "index " + std::to_string(index) + " is recorded twice");
    scan.keep_bytes = in.complete_bytes();
  }
  return scan;
}

}  // namespace helisynth
