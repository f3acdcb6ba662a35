// helisynth export: feasp's program of LMI (31) for other solvers (a second opinion on t*), and a
// feasible certificate's gains for flight code (C99 header, YAML, MATLAB).
#include <iostream>
#include <memory>
#include <string>

#include "cli/commands.hpp"
#include "helisynth/certificate.hpp"
#include "helisynth/error.hpp"
#include "helisynth/export.hpp"
#include "helisynth/json_io.hpp"
#include "helisynth/problem.hpp"
#include "helisynth/sha256.hpp"
#include "formats/temp_file_guard.hpp"

namespace helisynth::cli {
namespace {

struct ExportOptions {
  std::string input;
  std::string output;
  std::string format = "sdpa";
  bool no_radius = false;
  bool radius = false;
  bool quiet = false;
};

bool is_certificate(const nlohmann::json& doc) {
  return doc.is_object() && doc.contains("format") && doc.at("format") == "helisynth-certificate";
}

int run_export(const ExportOptions& o) {
  detail::check_outputs({{"-o", o.output}}, {{"input", o.input}});
  const std::string bytes = read_file_bytes(o.input, kDefaultMaxInputBytes);
  nlohmann::json doc;
  try {
    doc = parse_json_text(bytes);
  } catch (const InputError& e) {
    throw InputError(e.path(), o.input + ": " + e.reason());
  }
  if (o.format == "sdpa") {
    const Problem problem = problem_of_document(doc);
    const Lmi lmi = build_lmi(problem.lmi);
    SdpaOptions s;
    if (o.radius) s.radius = SdpaOptions::Radius::Keep;
    if (o.no_radius) s.radius = SdpaOptions::Radius::Omit;
    write_file_atomically(o.output, to_sdpa(lmi, s));
    if (!o.quiet) {
      std::cerr << "helisynth export: " << o.output << ": feasp's program, " << lmi.variables.count + 1
                << " variables (x, t), " << (sdpa_radius_block(lmi, s) ? "with" : "without")
                << " the radius block; t* is CSDP's \"Dual objective value\", SDPA's objValPrimal\n";
    }
    return kExitOk;
  }
  if (!is_certificate(doc)) {
    throw InputError("/format", "--format " + o.format +
                                    " exports a certificate's gains: give a certificate (\"format\": "
                                    "\"helisynth-certificate\"), not a problem file");
  }
  if (o.radius || o.no_radius) throw InputError("", "--radius and --no-radius apply to --format sdpa only");
  const GainFormat f = o.format == "c" ? GainFormat::C : o.format == "yaml" ? GainFormat::Yaml : GainFormat::Matlab;
  const std::string text = gains_export(doc, f, sha256_hex(bytes));
  write_file_atomically(o.output, text);
  if (!o.quiet) std::cerr << "helisynth export: " << o.output << ": gains of " << o.input << " (" << o.format << ")\n";
  return kExitOk;
}

}  // namespace

void setup_export(CLI::App& app, Runner& run) {
  auto o = std::make_shared<ExportOptions>();
  CLI::App* sub = app.add_subcommand(
      "export",
      "sdpa: write feasp's program of LMI (31) for INPUT (a problem, or a certificate's embedded problem):\n"
      "minimise t s.t. every relaxed block <= t I and the eps bounds, in SDPA sparse format, which SDPA\n"
      "and CSDP read. Variables are the certificate's decision vector, then t; t* is CSDP's \"Dual\n"
      "objective value\" and SDPA's objValPrimal. The radius block |x|_2 <= lmi.radius is left out when\n"
      "the radius is >= 1e6 (it only spoils the solvers' scaling; helisynth verify still checks it).\n"
      "c | yaml | matlab: the gains of a feasible certificate INPUT for flight code (L1, L2, k1, k2, kb1,\n"
      "kb2, eps1, eps2, the airframe, the certified boxes and form, digests, versions; exact numbers).\n"
      "Exit 0 written, 2 bad input (an infeasible or inaccurate certificate for c | yaml | matlab).");
  sub->add_option("input", o->input, "Problem file or certificate (recognised by its \"format\" field)")->required();
  sub->add_option("-o,--output", o->output, "File to write (atomically), e.g. F.dat-s, gains.h, gains.yaml, gains.m")
      ->required();
  sub->add_option("--format", o->format, "sdpa | c | yaml | matlab")
      ->check(CLI::IsMember({"sdpa", "c", "yaml", "matlab"}))
      ->capture_default_str();
  CLI::Option* keep = sub->add_flag("--radius", o->radius,
                                    "sdpa: keep the radius block [[R, x^T], [x, R I]] >= 0 even for R >= 1e6");
  sub->add_flag("--no-radius", o->no_radius, "sdpa: leave out the radius block for any R")->excludes(keep);
  sub->add_flag("-q,--quiet", o->quiet, "No log line on stderr");
  sub->callback([o, &run]() { run = [o]() { return run_export(*o); }; });
}

}  // namespace helisynth::cli
