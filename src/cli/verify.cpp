// `helisynth verify CERT... [--problem PROBLEM] [--no-replay] [--json] [--gain-rtol X] [-q]`:
// re-proves each certificate independently of the solver that wrote it (issue 3).
#include <cstddef>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "helisynth/error.hpp"
#include "helisynth/problem.hpp"
#include "helisynth/verify.hpp"

namespace helisynth::cli {
namespace {

struct VerifyCliOptions {
  std::vector<std::string> certificates;
  std::string problem;
  bool no_replay = false;
  bool json = false;
  bool quiet = false;
  double gain_rtol = VerifyOptions{}.gain_rtol;
};

// Width of the check-name column: the longest name is "lmi-P1-eps5".
constexpr std::size_t kNameWidth = 12;

void print_report(const std::string& file, const Verdict& v, bool quiet) {
  std::string text;
  if (!quiet) text += file + ": claims " + v.status + "\n";
  std::string failed;
  for (const Check& c : v.checks) {
    if (!c.passed) failed += (failed.empty() ? "" : ", ") + c.name;
    if (quiet && c.passed) continue;
    std::string name = c.name;
    if (name.size() < kNameWidth) name.resize(kNameWidth, ' ');
    text += std::string(c.passed ? "  ok    " : "  FAIL  ") + name + " " + c.detail + "\n";
  }
  text +=
      v.valid ? "VALID     " + file + "\n" : "REJECTED  " + file + " (failed: " + failed + ")\n";
  std::cout << text << std::flush;
}

int run_verify(const VerifyCliOptions& o) {
  VerifyOptions options;
  options.replay = !o.no_replay;
  options.gain_rtol = o.gain_rtol;
  if (!o.problem.empty()) {
    try {
      options.problem = read_json_file(o.problem);
    } catch (const InputError& e) {
      std::cerr << "helisynth: error: " << o.problem << ": " << e.what() << "\n";
      return kExitBadInput;
    }
  }

  bool any_rejected = false;
  bool any_unreadable = false;
  for (const std::string& file : o.certificates) {
    try {
      const Verdict v = verify_certificate(read_json_file(file), options);
      any_rejected = any_rejected || !v.valid;
      if (o.json) {
        nlohmann::json j = to_json(v);
        j["file"] = file;
        std::cout << j.dump() << "\n" << std::flush;
      } else {
        print_report(file, v, o.quiet);
      }
    } catch (const InputError& e) {
      any_unreadable = true;
      std::cerr << "helisynth: error: " << file << ": " << e.what() << "\n" << std::flush;
      if (o.json) {
        const nlohmann::json j = {{"file", file},
                                  {"valid", false},
                                  {"status", nullptr},
                                  {"checks", nlohmann::json::array()},
                                  {"error", {{"path", e.path()}, {"reason", e.reason()}}}};
        std::cout << j.dump() << "\n" << std::flush;
      } else {
        std::cout << "UNREADABLE  " << file << "\n" << std::flush;
      }
    }
  }
  if (any_unreadable) return kExitBadInput;
  return any_rejected ? kExitNo : kExitOk;
}

}  // namespace

void setup_verify(CLI::App& app, Runner& run) {
  auto o = std::make_shared<VerifyCliOptions>();
  CLI::App* sub = app.add_subcommand(
      "verify",
      "Re-prove certificates written by synth, trusting nothing in them but their numbers:\n"
      "the digest of the embedded problem; for a feasible certificate, definiteness of every\n"
      "block of LMI (31) proven with floating-point error bounds (MODEL.md section 7; the\n"
      "report gives the proven margins), the eps against the problem, L1 = P1^-1 X and\n"
      "L2 = P3^-1 Y^T, and the closed-loop replay against its recorded summary; for an\n"
      "infeasible one, the dual matrices Z_k >= 0 and the radius within which infeasibility\n"
      "is proven. Each certificate is verified on its own.\n"
      "Report (stdout), per certificate: 'CERT: claims STATUS', one line per check\n"
      "('  ok    NAME  DETAIL' or '  FAIL  NAME  DETAIL'), then 'VALID     CERT' or\n"
      "'REJECTED  CERT (failed: NAMES)'. An unreadable certificate gives 'UNREADABLE  CERT'\n"
      "there and 'helisynth: error: CERT: PATH: REASON' on stderr.\n"
      "--json: JSON Lines, one object per certificate (also for a single one):\n"
      "{\"file\", \"valid\", \"status\", \"checks\": [{\"name\", \"passed\", \"detail\"}]}; an\n"
      "unreadable one has \"error\": {\"path\", \"reason\"}, status null and no checks.\n"
      "Exit: 0 every certificate valid, 1 any rejected, 2 any unreadable (the others are\n"
      "still verified) or bad usage.");
  sub->add_option("certificates", o->certificates,
                  "Certificate files (schemas/certificate.schema.json)")
      ->required()
      ->expected(1, -1);
  sub->add_option(
      "--problem", o->problem,
      "Problem file the certificates must be for (its digest must equal the embedded problem's)");
  sub->add_flag("--no-replay", o->no_replay, "Do not replay the closed loop");
  sub->add_flag("--json", o->json, "JSON Lines on stdout instead of the text report");
  sub->add_option(
         "--gain-rtol", o->gain_rtol,
         "Tolerance on the relative Frobenius error of L1 and L2 against P1^-1 X and P3^-1 Y^T")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  sub->add_flag("-q,--quiet", o->quiet, "Text report: only failed checks and the verdict lines");
  sub->callback([o, &run]() { run = [o]() { return run_verify(*o); }; });
}

}  // namespace helisynth::cli
