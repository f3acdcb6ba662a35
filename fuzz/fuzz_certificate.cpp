// libFuzzer target: reading a certificate as verify does (bytes -> JSON -> depth cap -> schema
// -> Certificate -> checks), without the closed-loop replay so that each input is fast. An
// unreadable certificate must end as an InputError, a wrong one as a rejected verdict.
#include <cstddef>
#include <cstdint>
#include <string>

#include "helisynth/error.hpp"
#include "helisynth/json_io.hpp"
#include "helisynth/verify.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    helisynth::VerifyOptions options;
    options.replay = false;
    const helisynth::Verdict v = helisynth::verify_certificate(helisynth::parse_json_text(text), options);
    (void)v;
  } catch (const helisynth::InputError&) {
  }
  return 0;
}
