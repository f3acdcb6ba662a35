#pragma once
// A sweep's output file: the header line that identifies the sweep, the CSV form, the merge of
// shard outputs, and the check --resume makes before it appends.
//
// JSON Lines: line 1 the header (SweepPlan::header()), then one record per line
// (schemas/sweep-record.schema.json). CSV: line 1 "# " and the same header as JSON (a comment
// line for CSV readers: pandas' comment="#", R's comment.char), line 2 the column names, then
// one row per record.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "helisynth/json_io.hpp"
#include "helisynth/sweep_grid.hpp"
#include "helisynth/sweep_plan.hpp"

namespace helisynth {

/// A header line, checked: every field of the right type and range. A sweep's (kind "sweep")
/// or a clearance campaign's (kind "campaign": campaign.hpp; its campaign_sha256 is held in
/// sweep_sha256): merge and --resume read both and never mix them.
struct SweepHeader {
  std::string kind = "sweep";
  nlohmann::json document;
  std::string sweep_sha256;
  std::size_t points = 0;
  std::size_t shard_index = 0, shard_count = 1;
};

/// Checks a header read from `where` ("FILE:LINE"): an object with "helisynth_sweep" 1, a
/// "sweep_sha256" of 64 hex digits, "problem_sha256" a string, "points" an integer in
/// [0, max_points] equal to the grid the "axes" ([{key, values}]) and "zip" span, "replay" a
/// bool, "warm_block" an integer >= 1, "shard" [I, N] with I < N. InputError naming the field.
/// A header with "kind": "campaign" is read by read_campaign_header instead.
SweepHeader read_sweep_header(const nlohmann::json& header, const std::string& where,
                              std::size_t max_points = kDefaultMaxPoints);
/// A campaign's header (campaign.hpp): "helisynth_campaign" 1, "kind" "campaign", a
/// "campaign_sha256" of 64 hex digits, "problem_sha256" a string, "points" in [0, max_points],
/// "keys" a non-empty array, "shard" [I, N] with I < N.
SweepHeader read_campaign_header(const nlohmann::json& header, const std::string& where,
                                 std::size_t max_points = kDefaultMaxPoints);
/// The shard [I, N] field of a header (shared by both readers).
void read_shard_field(const nlohmann::json& header, const std::string& where, SweepHeader& h);

/// The one comparison of two sweep headers (resume: the file's against the plan's; merge: each
/// shard's against the first): the same sweep (sweep_sha256), and with `same_shard` the same
/// shard. InputError "WHERE: ..." naming `other` (what `found` should have matched).
void require_same_sweep(const SweepHeader& found, const SweepHeader& expected, bool same_shard,
                        const std::string& where, const std::string& other);

/// The CSV columns of a sweep with these header facts: index, the keys, status, t, gamma,
/// eps.0..eps.5, M1, M2, L1_norm, L2_norm, warm, newton, seconds, error, and with replay
/// replay.* (the flattened replay summary).
std::vector<std::string> csv_columns(const nlohmann::json& header);
/// The first lines of a file: JSON Lines, the header; CSV, "# HEADER" and the column names.
std::string file_head(const nlohmann::json& header, bool csv);
/// One CSV line (with its newline) of `record` in `columns`; null and absent are empty fields.
std::string csv_line(const nlohmann::json& record, const std::vector<std::string>& columns);
/// Splits one CSV line (RFC 4180 quoting; no embedded newlines) into fields.
std::vector<std::string> parse_csv_line(const std::string& line);
/// How a JSON value is written in a CSV field (numbers in their shortest round-trip form).
std::string csv_field(const nlohmann::json& value);

/// Shard outputs (JSON Lines, each with its header) joined into grid order: every file must be
/// of the same sweep (sweep_sha256) and together they must hold each index exactly once.
/// InputError naming the file, or the missing or duplicated indices.
struct Merged {
  nlohmann::json header;             // shard [0, 1]
  std::vector<std::string> records;  // record lines (no newline), index order
};

/// Merging one file at a time (the fuzz target feeds it texts).
class ShardMerger {
 public:
  explicit ShardMerger(std::size_t max_points = kDefaultMaxPoints) : max_points_(max_points) {}
  void add(LineReader& in);
  Merged finish();

 private:
  std::size_t max_points_;
  std::string first_name_;
  std::optional<SweepHeader> header_;
  std::map<std::size_t, std::string> records_;
  std::vector<std::size_t> duplicates_;
};
Merged merge_shards(const std::vector<std::string>& paths, std::size_t max_points = kDefaultMaxPoints);

/// What --resume found in this sweep's output: fresh (empty, or a torn first line of this
/// sweep's header: start over), or the indices done and the bytes to keep (through the last
/// complete line: a torn last record is cut).
struct ResumeScan {
  bool fresh = true;
  std::uintmax_t keep_bytes = 0;
  std::set<std::size_t> done;
};

/// What --resume checks an output against: the run's header, and the values each record of it
/// must carry (`keys`, in order, and `point(index)`, one value per key).
struct ResumeTarget {
  nlohmann::json header;
  std::size_t points = 0, shard_index = 0, shard_count = 1;
  std::vector<std::string> keys;
  std::function<std::vector<nlohmann::json>(std::size_t)> point;
};

/// Reads the whole file and checks it is this plan's output (its header's sweep_sha256 and
/// shard, then every record: an index of this shard, at most once, with the grid's values)
/// before anything is changed; InputError "--resume: FILE:LINE: ..." otherwise.
ResumeScan scan_for_resume(LineReader& in, const SweepPlan& plan, bool csv);
/// The same against any target (a campaign's: JSON Lines only).
ResumeScan scan_for_resume(LineReader& in, const ResumeTarget& target, bool csv);

/// "3, 7-9, 12": ascending indices with runs compressed, at most `limit` items then "...".
std::string index_list(std::vector<std::size_t> indices, std::size_t limit = 20);

}  // namespace helisynth
