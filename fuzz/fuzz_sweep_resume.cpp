// libFuzzer target: --resume's check of an existing output against a fixed two-axis plan: the
// JSON Lines reader, or the CSV reader ("# header" line, column names, rows) when the first
// byte is 'c' (the rest is the file). Bad input must end as an InputError; anything else is a
// finding. The corpus starts from real outputs of this plan (fuzz/corpus/sweep_resume).
#include <cstddef>
#include <cstdint>
#include <string>

#include "helisynth/error.hpp"
#include "helisynth/json_io.hpp"
#include "helisynth/sweep.hpp"

namespace {

const helisynth::SweepPlan& plan() {
  static const helisynth::SweepPlan p = [] {
    const nlohmann::json base = helisynth::read_json_file(HELISYNTH_SOURCE_DIR "/problems/aerospace2023.json");
    return helisynth::SweepPlan(base,
                                helisynth::Grid({helisynth::parse_vary("lmi.M1=0.05,0.2"),
                                                 helisynth::parse_vary("lmi.M2=0.1:0.4:4")},
                                                false),
                                {});
  }();
  return p;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const bool csv = data[0] == 'c';
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  try {
    helisynth::LineReader in = helisynth::LineReader::from_text(text, csv ? "out.csv" : "out.jsonl");
    const helisynth::ResumeScan scan = helisynth::scan_for_resume(in, plan(), csv);
    if (!scan.fresh && scan.keep_bytes > text.size()) __builtin_trap();  // it keeps only what is there
  } catch (const helisynth::InputError&) {
  }
  return 0;
}
