// helisynth merge: shard outputs of one sweep joined into grid order.
#include <iostream>
#include <memory>

#include "cli/commands.hpp"
#include "helisynth/certificate.hpp"
#include "helisynth/error.hpp"
#include "helisynth/sweep.hpp"
#include "formats/temp_file_guard.hpp"

namespace helisynth::cli {
namespace {

struct MergeOptions {
  std::vector<std::string> shards;
  std::string output;
  std::size_t max_points = kDefaultMaxPoints;
  bool quiet = false;  // accepted like every subcommand's: merge writes no log
};

int run_merge(const MergeOptions& o) {
  std::vector<detail::NamedPath> inputs;
  for (const std::string& shard : o.shards) inputs.push_back({"shard", shard});
  detail::check_outputs({{"-o", o.output}}, inputs);
  const Merged merged = merge_shards(o.shards, o.max_points);
  const bool csv = o.output.size() >= 4 && o.output.compare(o.output.size() - 4, 4, ".csv") == 0;
  if (csv && merged.header.value("kind", "") == "campaign") {
    throw InputError("", "-o " + o.output + ": a campaign is written as JSON Lines only");
  }
  std::string text = file_head(merged.header, csv);
  if (csv) {
    const std::vector<std::string> columns = csv_columns(merged.header);
    for (const std::string& line : merged.records) text += csv_line(nlohmann::json::parse(line), columns);
  } else {
    for (const std::string& line : merged.records) text += line + "\n";
  }
  if (o.output.empty()) {
    std::cout << text << std::flush;
  } else {
    write_file_atomically(o.output, text);
  }
  return kExitOk;
}

}  // namespace

void setup_merge(CLI::App& app, Runner& run) {
  auto o = std::make_shared<MergeOptions>();
  CLI::App* sub = app.add_subcommand(
      "merge",
      "Join the JSON Lines outputs of the shards of one sweep (sweep --shard I/N) or one campaign (clear --shard\n"
      "I/K) into index order. They must be of the same sweep or campaign (never a mix) and hold every index\n"
      "exactly once; a gap or a duplicate is an error naming the indices.\n"
      "Exit: 0 merged, 2 a gap, a duplicate, another sweep's file, a malformed header, or bad usage.");
  sub->add_option("shards", o->shards, "Shard outputs (JSON Lines with their header line)")->required();
  sub->add_option("-o,--output", o->output,
                  "Merged file, written atomically (.csv: CSV; else JSON Lines); default stdout");
  sub->add_option("--max-points", o->max_points,
                  "Refuse a header claiming more points than this; raise it explicitly for a larger sweep")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  sub->add_flag("-q,--quiet", o->quiet, "Accepted for uniformity: merge writes no log on stderr (errors always print)");
  sub->callback([o, &run]() { run = [o]() { return run_merge(*o); }; });
}

}  // namespace helisynth::cli
