// helisynth import: another SDP solver's point for the exported program (CSDP's solution file or
// SDPA's output file) -> a certificate that helisynth verify proves or rejects.
#include <iostream>
#include <memory>
#include <string>

#include "formats/temp_file_guard.hpp"
#include "cli/commands.hpp"
#include "helisynth/certificate.hpp"
#include "helisynth/error.hpp"
#include "helisynth/export.hpp"
#include "helisynth/json_io.hpp"
#include "helisynth/problem.hpp"
#include "helisynth/sha256.hpp"

namespace helisynth::cli {
namespace {

struct ImportOptions {
  std::string problem;
  std::string solution;
  std::string from;
  std::string output;
  bool quiet = false;
};

int run_import(const ImportOptions& o) {
  detail::check_outputs({{"-o", o.output}}, {{"problem", o.problem}, {"solution", o.solution}});
  const std::string bytes = read_file_bytes(o.problem, kDefaultMaxInputBytes);
  nlohmann::json doc;
  try {
    doc = parse_json_text(bytes);
  } catch (const InputError& e) {
    throw InputError(e.path(), o.problem + ": " + e.reason());
  }
  const Problem problem = problem_of_document(doc);
  const std::string text = read_file_bytes(o.solution);
  const Lmi lmi = build_lmi(problem.lmi);
  const SdpaStructure s = sdpa_structure(lmi, true);  // the radius block, if any, is the last
  const ExternalSolution sol =
      o.from == "csdp" ? read_csdp_solution(text, s, o.solution) : read_sdpa_output(text, s, o.solution);
  const ImportedCertificate imported = import_certificate(problem, sol, sha256_hex(text));
  write_file_atomically(o.output, imported.certificate.dump(2) + "\n");
  if (!o.quiet) {
    std::cerr << "helisynth import: " << o.from << " point for '" << (problem.name.empty() ? o.problem : problem.name)
              << "': " << imported.summary << " (t = " << imported.t << "); certificate " << o.output
              << " claims " << imported.status << ": run helisynth verify " << o.output << "\n";
  }
  return imported.status == "inaccurate" ? kExitNumerical : kExitOk;
}

}  // namespace

void setup_import(CLI::App& app, Runner& run) {
  auto o = std::make_shared<ImportOptions>();
  CLI::App* sub = app.add_subcommand(
      "import",
      "Bring another SDP solver's answer to `helisynth export PROBLEM --format sdpa` back as a certificate,\n"
      "which helisynth verify then proves or rejects: the primal point y = (x, t) of CSDP's solution file\n"
      "(csdp F.dat-s SOLUTION) or SDPA's output file (sdpa -ds F.dat-s -o SOLUTION) in the export's variable\n"
      "order, with solver {name: \"external\", file_sha256}. Every block's lambda_max is recomputed at x:\n"
      "the certificate claims feasible when t = max over the relaxed blocks < 0 and the eps bounds hold,\n"
      "infeasible when not and the file's dual matrices give sum_k <Z_k, F_k0> > 0, inaccurate otherwise.\n"
      "A free eps left outside its hard bounds by the solver's tolerance is put on the bound first.\n"
      "SDPA prints 4 digits unless its parameter file says %+.17e for xPrint and YPrint (docs/GUIDE.md).\n"
      "Exit 0 written (feasible or infeasible claim), 3 written but inaccurate, 2 bad input.");
  sub->add_option("problem", o->problem, "The problem file that was exported (or a certificate: its embedded problem)")
      ->required();
  sub->add_option("solution", o->solution, "CSDP's solution file or SDPA's output file")->required();
  sub->add_option("--from", o->from, "csdp | sdpa")->check(CLI::IsMember({"csdp", "sdpa"}))->required();
  sub->add_option("-o,--output", o->output, "Certificate to write (atomically)")->required();
  sub->add_flag("-q,--quiet", o->quiet, "No log line on stderr");
  sub->callback([o, &run]() { run = [o]() { return run_import(*o); }; });
}

}  // namespace helisynth::cli
