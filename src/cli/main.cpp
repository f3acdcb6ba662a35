// helisynth: synthesise and certify observer gains for helicopter output-feedback control.
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>

#include "cli/commands.hpp"
#include "helisynth/error.hpp"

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
  setup_synth(app, run);
  setup_verify(app, run);
  setup_simulate(app, run);
  setup_export(app, run);
  setup_import(app, run);
  setup_frontier(app, run);
  setup_envelope(app, run);
  setup_tune(app, run);
  setup_sweep(app, run);
  setup_merge(app, run);
  setup_clear(app, run);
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
