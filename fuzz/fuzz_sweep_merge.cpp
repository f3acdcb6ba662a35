// libFuzzer target: merge's reader of shard outputs (bytes -> lines -> header check -> records
// -> merged, and its CSV). Bad input must end as an InputError; anything else (a crash, another
// exception, a sanitizer report) is a finding. The input is split at the first 0xFF byte into
// two shards, so that the cross-file checks (another sweep, duplicates) run too.
#include <cstddef>
#include <cstdint>
#include <string>

#include "helisynth/error.hpp"
#include "helisynth/json_io.hpp"
#include "helisynth/sweep.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::size_t cut = text.find('\xff');
  try {
    helisynth::ShardMerger merger(1000);
    helisynth::LineReader a = helisynth::LineReader::from_text(text.substr(0, cut), "a.jsonl");
    merger.add(a);
    if (cut != std::string::npos) {
      helisynth::LineReader b = helisynth::LineReader::from_text(text.substr(cut + 1), "b.jsonl");
      merger.add(b);
    }
    const helisynth::Merged merged = merger.finish();
    const std::vector<std::string> columns = helisynth::csv_columns(merged.header);
    for (const std::string& line : merged.records) (void)helisynth::csv_line(nlohmann::json::parse(line), columns);
  } catch (const helisynth::InputError&) {
  }
  return 0;
}
