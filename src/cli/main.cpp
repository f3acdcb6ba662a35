// helisynth: synthesise and certify observer gains for helicopter output-feedback control.
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "cli/commands.hpp"
#include "helisynth/error.hpp"

namespace {

struct Command {
  const char* name;
  void (*setup)(CLI::App&, helisynth::cli::Runner&);
};

constexpr Command kCommands[] = {
    {"synth", helisynth::cli::setup_synth},       {"verify", helisynth::cli::setup_verify},
    {"simulate", helisynth::cli::setup_simulate}, {"export", helisynth::cli::setup_export},
    {"import", helisynth::cli::setup_import},     {"frontier", helisynth::cli::setup_frontier},
    {"envelope", helisynth::cli::setup_envelope}, {"tune", helisynth::cli::setup_tune},
    {"sweep", helisynth::cli::setup_sweep},       {"merge", helisynth::cli::setup_merge},
    {"clear", helisynth::cli::setup_clear},
};

// The subcommands this command line needs built. CLI11 constructs every option object of every
// subcommand it is given (and destroys them at exit), which was the largest part of the start-up
// CPU of a process that runs one: so only the subcommand named by the first argument that is not
// an option is built, none for a lone --version, and all of them otherwise (--help lists them,
// and a misspelt name gets CLI11's own message). Options precede no subcommand here: the top
// level has only --help and --version, so the first non-option argument is the subcommand.
std::vector<const Command*> commands_to_build(int argc, char** argv) {
  std::vector<const Command*> all;
  for (const Command& c : kCommands) all.push_back(&c);
  if (argc == 2 && std::string(argv[1]) == "--version") return {};
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (!arg.empty() && arg[0] == '-') continue;
    for (const Command& c : kCommands)
      if (arg == c.name) return {&c};
    return all;
  }
  return all;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace helisynth::cli;
  CLI::App app{
      "helisynth: observer-gain synthesis (LMI (31) of Li et al., Aerospace 10(8):696, 2023) for a helicopter\n"
      "attitude/altitude output-feedback controller under full state constraints, with certificates that a\n"
      "bundled verifier re-proves.\n\n"
      "  helisynth synth problems/certified.json -o cert.json   solve the LMI, write a certificate\n"
      "  helisynth verify cert.json                             re-prove it (CI: exit 0 valid, 1 rejected)\n"
      "  helisynth simulate problems/certified.json --cert cert.json --csv run.csv\n"
      "  helisynth frontier problems/certified.json --scale lmi.lipschitz.rates   the certified envelope\n"
      "  helisynth envelope problems/near-hover.json --rates 0.25:2:8             rate box vs attitude box\n"
      "  helisynth tune problems/certified.json --params controller.k1 --bounds 1:4 -o tuned.json\n"
      "  helisynth export problems/certified.json --format sdpa -o lmi.dat-s       for other SDP solvers\n"
      "  helisynth export cert.json --format c -o gains.h                          gains for flight code\n"
      "  helisynth import problems/certified.json lmi.sol --from csdp -o cert.json   another solver's point\n"
      "  helisynth clear cert.json --uncertain scenario.initial_state.1=-0.05:0.05 --samples 100 --seed 1   a campaign\n\n"
      "Exit codes: 0 feasible/valid/held, 1 infeasible/rejected/violated, 2 bad input or usage,\n"
      "3 inaccurate (synth) or no verdict (simulate), 4 synth: LMI feasible but the replay failed,\n"
      "5 internal error.",
      "helisynth"};
  app.set_version_flag("--version", std::string("helisynth ") + HELISYNTH_VERSION);
  app.require_subcommand(1);
  Runner run;
  for (const Command* c : commands_to_build(argc, argv)) c->setup(app, run);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitBadInput;
  }
  try {
    return run ? run() : kExitBadInput;
  } catch (const helisynth::InputError& e) {
    // A file-level error's reason names the file; "/" would suggest a place in a document.
    std::cerr << "helisynth: error: " << (e.path().empty() ? e.reason() : std::string(e.what()))
              << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "helisynth: internal error: " << e.what() << "\n";
    return kExitInternal;
  } catch (...) {
    std::cerr << "helisynth: internal error: an exception that is not a std::exception\n";
    return kExitInternal;
  }
}
