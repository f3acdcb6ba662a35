// libFuzzer target: the problem loader (bytes -> JSON -> validated Problem -> LMI). Bad input
// must end as an InputError; anything else (a crash, another exception, a sanitizer report) is
// a finding.
#include <cstddef>
#include <cstdint>
#include <string>

#include "helisynth/error.hpp"
#include "helisynth/json_io.hpp"
#include "helisynth/lmi.hpp"
#include "helisynth/problem.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const helisynth::Problem problem = helisynth::problem_from_json(helisynth::parse_json_text(text));
    // Building the LMI is cheap and reads every LMI parameter the loader let through.
    const helisynth::Lmi lmi = helisynth::build_lmi(problem.lmi);
    (void)lmi;
  } catch (const helisynth::InputError&) {
  }
  return 0;
}
