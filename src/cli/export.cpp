// helisynth export: feasp's program of LMI (31) for other solvers (a second opinion on t*).
#include <memory>
#include <string>

#include "commands.hpp"
#include "helisynth/certificate.hpp"
#include "helisynth/export.hpp"
#include "helisynth/problem.hpp"
#include "../temp_file_guard.hpp"

namespace helisynth::cli {
namespace {

struct ExportOptions {
  std::string problem;
  std::string output;
  std::string format = "sdpa";
  bool no_radius = false;
};

int run_export(const ExportOptions& o) {
  detail::check_outputs({{"-o", o.output}}, {{"problem", o.problem}});
  const Problem problem = load_problem_file(o.problem);
  const Lmi lmi = build_lmi(problem.lmi);
  SdpaOptions s;
  s.radius_block = !o.no_radius;
  write_file_atomically(o.output, to_sdpa(lmi, s));
  return kExitOk;
}

}  // namespace

void setup_export(CLI::App& app, Runner& run) {
  auto o = std::make_shared<ExportOptions>();
  CLI::App* sub = app.add_subcommand(
      "export",
      "Write feasp's program of LMI (31) for PROBLEM (minimise t s.t. every relaxed block <= t I, the eps\n"
      "bounds, |x|_2 <= radius) in SDPA sparse format, which SDPA and CSDP read. Variables are the\n"
      "certificate's decision vector, then t; the optimum is t*.");
  sub->add_option("problem", o->problem, "Problem file (schemas/problem.schema.json)")->required();
  sub->add_option("-o,--output", o->output, "File to write (atomically), e.g. F.dat-s")->required();
  sub->add_option("--format", o->format, "Output format")->check(CLI::IsMember({"sdpa"}))->capture_default_str();
  sub->add_flag("--no-radius", o->no_radius,
                "Leave out the radius block [[R, x^T], [x, R I]] >= 0 (inactive at the optimum for large R)");
  sub->callback([o, &run]() { run = [o]() { return run_export(*o); }; });
}

}  // namespace helisynth::cli
