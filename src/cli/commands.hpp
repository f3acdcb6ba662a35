#pragma once
// Subcommand wiring: each subcommand binds its options on `app` and sets `run`, which
// executes it and returns the process exit code. main() only wires them up.
#include <functional>

#include <CLI/CLI.hpp>

namespace helisynth::cli {

// Exit codes shared by every subcommand.
enum ExitCode : int {
  kExitOk = 0,          // feasible / valid / constraints held
  kExitNegative = 1,    // infeasible / rejected / a constraint failed
  kExitBadInput = 2,    // bad input or usage
  kExitNumerical = 3,   // inaccurate or numerical failure
};

using Runner = std::function<int()>;

void setup_synth(CLI::App& app, Runner& run);
void setup_verify(CLI::App& app, Runner& run);
void setup_simulate(CLI::App& app, Runner& run);
void setup_export(CLI::App& app, Runner& run);

}  // namespace helisynth::cli
