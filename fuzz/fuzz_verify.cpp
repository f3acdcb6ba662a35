// libFuzzer target: verify end to end, replay included, started from real certificates
// (fuzz/corpus/verify) so that mutations reach the numeric checks: the definiteness proofs,
// the dual proof, the gains, the reported numbers and the replay comparison. The invariant
// checked besides "no crash": a verdict is valid only if every check passed.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "helisynth/error.hpp"
#include "helisynth/json_io.hpp"
#include "helisynth/verify.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const helisynth::Verdict v =
        helisynth::verify_certificate(helisynth::parse_json_text(text), helisynth::VerifyOptions{});
    const bool all = std::all_of(v.checks.begin(), v.checks.end(),
                                 [](const helisynth::Check& c) { return c.passed; });
    if (v.valid != all || v.checks.empty()) std::abort();
  } catch (const helisynth::InputError&) {
  }
  return 0;
}
