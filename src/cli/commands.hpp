#pragma once
// Subcommand wiring: each subcommand binds its options on `app` and sets `run`, which
// executes it and returns the process exit code. main() only wires them up.
#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "helisynth/json.hpp"

namespace helisynth::cli {

// Exit codes shared by every subcommand.
enum ExitCode : int {
  kExitOk = 0,          // feasible / valid / constraints held
  kExitNo = 1,          // the answer is no: infeasible / rejected / a constraint failed
  kExitBadInput = 2,    // bad input or usage
  kExitNumerical = 3,   // inaccurate or numerical failure
  kExitReplayFailed = 4,  // synth: the LMI is feasible, the replay of its gains failed
  kExitInternal = 5,    // an internal error (a std::exception that reached main)
};

using Runner = std::function<int()>;

/// Makes `option` (bound to an enum E) take exactly the names of E's table (helisynth/json.hpp).
/// CLI11's CheckedTransformer maps a name to the value and would also take the value's integer
/// code ("--law 1"); the IsMember transform, which CLI11 runs first, rejects those.
template <typename E>
CLI::Option* enum_option(CLI::Option* option) {
  std::vector<std::string> names;
  for (const auto& entry : EnumNames<E>::table) names.emplace_back(entry.second);
  return option->transform(CLI::CheckedTransformer(enum_name_map<E>()).description(""))
      ->transform(CLI::IsMember(names));
}

void setup_synth(CLI::App& app, Runner& run);
void setup_verify(CLI::App& app, Runner& run);
void setup_simulate(CLI::App& app, Runner& run);
void setup_export(CLI::App& app, Runner& run);
void setup_import(CLI::App& app, Runner& run);
void setup_frontier(CLI::App& app, Runner& run);
void setup_envelope(CLI::App& app, Runner& run);
void setup_tune(CLI::App& app, Runner& run);
void setup_sweep(CLI::App& app, Runner& run);
void setup_merge(CLI::App& app, Runner& run);
void setup_clear(CLI::App& app, Runner& run);

}  // namespace helisynth::cli
