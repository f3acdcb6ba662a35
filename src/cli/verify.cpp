// `helisynth verify CERT... [--problem PROBLEM] [--no-replay | --require-replay] [--json]
// [--junit FILE] [--gain-rtol X] [--max-input-mb N] [-q]`: re-proves each certificate
// independently of the solver that wrote it.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/common_options.hpp"
#include "helisynth/campaign.hpp"
#include "helisynth/certificate.hpp"
#include "helisynth/error.hpp"
#include "helisynth/json_io.hpp"
#include "helisynth/problem.hpp"
#include "helisynth/verify.hpp"
#include "formats/temp_file_guard.hpp"

namespace helisynth::cli {
namespace {

struct VerifyCliOptions {
  std::vector<std::string> certificates;
  std::string problem;
  bool no_replay = false;
  bool require_replay = false;
  bool json = false;
  bool quiet = false;
  std::string junit;
  double gain_rtol = VerifyOptions{}.gain_rtol;
  double max_input_mb = default_max_input_mb();
  std::string campaign;  // --campaign OUT.jsonl: check a clearance campaign instead
  std::optional<std::size_t> recheck;
  std::string recheck_seed;  // digits, parsed by parse_seed (CLI11 would wrap -1)
  std::string summary;
};

struct JunitCase {
  std::string file;
  Verdict verdict;
  std::optional<std::string> error;  // unreadable: the error line
};

// XML 1.0 text: the five entities escaped, control characters other than tab, newline and
// carriage return (not allowed in XML 1.0) and bytes that are not UTF-8 replaced by '?'.
std::string xml_escape(const std::string& text) {
  std::string out;
  const auto* p = reinterpret_cast<const unsigned char*>(text.data());
  const std::size_t n = text.size();
  for (std::size_t i = 0; i < n;) {
    const unsigned char c = p[i];
    if (c < 0x80) {
      switch (c) {
        case '&': out += "&amp;"; break;
        case '<': out += "&lt;"; break;
        case '>': out += "&gt;"; break;
        case '"': out += "&quot;"; break;
        case '\'': out += "&apos;"; break;
        default:
          out += (c < 0x20 && c != '\t' && c != '\n' && c != '\r') || c == 0x7f
                     ? '?' : static_cast<char>(c);
      }
      ++i;
      continue;
    }
    // A well-formed UTF-8 sequence (no overlong forms, no surrogates, at most U+10FFFF).
    std::size_t len = 0;
    unsigned lo = 0x80, hi = 0xbf;
    if (c >= 0xc2 && c <= 0xdf) len = 2;
    else if (c >= 0xe0 && c <= 0xef) { len = 3; if (c == 0xe0) lo = 0xa0; if (c == 0xed) hi = 0x9f; }
    else if (c >= 0xf0 && c <= 0xf4) { len = 4; if (c == 0xf0) lo = 0x90; if (c == 0xf4) hi = 0x8f; }
    bool ok = len > 0 && i + len <= n;
    for (std::size_t k = 1; ok && k < len; ++k) {
      const unsigned b = p[i + k];
      ok = k == 1 ? (b >= lo && b <= hi) : (b >= 0x80 && b <= 0xbf);
    }
    if (ok) {
      out.append(text, i, len);
      i += len;
    } else {
      out += '?';
      ++i;
    }
  }
  return out;
}

// JUnit XML as GitLab, Jenkins and GitHub's test reporters read it (the Jenkins junit-10.xsd
// structure: testsuites > testsuite > testcase > failure | error). No timestamps or durations,
// so the report of a run is reproducible.
std::string junit_report(const std::vector<JunitCase>& cases) {
  std::size_t failures = 0, errors = 0;
  for (const JunitCase& c : cases) {
    if (c.error) {
      ++errors;
    } else if (!c.verdict.valid) {
      ++failures;
    }
  }
  const std::string counts = " tests=\"" + std::to_string(cases.size()) + "\" failures=\"" +
                             std::to_string(failures) + "\" errors=\"" + std::to_string(errors) +
                             "\"";
  std::string x = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  x += "<testsuites name=\"helisynth verify\"" + counts + ">\n";
  x += "  <testsuite name=\"helisynth verify\"" + counts + " skipped=\"0\">\n";
  for (const JunitCase& c : cases) {
    const std::string name = xml_escape(c.file);
    x += "    <testcase classname=\"helisynth.verify\" name=\"" + name + "\"";
    if (c.error) {
      x += ">\n      <error type=\"unreadable\" message=\"" + xml_escape(*c.error) + "\"/>\n";
      x += "    </testcase>\n";
      continue;
    }
    if (c.verdict.valid) {
      x += "/>\n";
      continue;
    }
    x += ">\n";
    for (const Check& check : c.verdict.checks) {
      if (check.passed) continue;
      x += "      <failure type=\"" + xml_escape(check.name) + "\" message=\"" +
           xml_escape(check.name + ": " + check.detail) + "\">" + xml_escape(check.detail) +
           "</failure>\n";
    }
    x += "    </testcase>\n";
  }
  x += "  </testsuite>\n</testsuites>\n";
  return x;
}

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

// "FILE: PATH: REASON", "FILE: REASON" for a file-level error, or just the reason when it
// names the file itself ("cannot read FILE: ...").
std::string error_text(const std::string& file, const InputError& e) {
  if (!e.path().empty()) return file + ": " + e.what();
  return e.reason().find(file) != std::string::npos ? e.reason() : file + ": " + e.reason();
}

// verify --campaign: exactly one certificate, or --problem for a campaign of fixed gains.
int run_verify_campaign(const VerifyCliOptions& o) {
  if (o.certificates.size() + (o.problem.empty() ? 0 : 1) != 1) {
    throw InputError("", "--campaign: give exactly one certificate, or --problem P for a campaign of fixed gains");
  }
  const std::string source = o.problem.empty() ? o.certificates[0] : o.problem;
  CampaignCheckOptions options;
  options.recheck = o.recheck;
  options.recheck_seed = o.recheck_seed.empty() ? std::random_device{}() : parse_seed(o.recheck_seed, "--recheck-seed");
  options.limits = input_limits(o.max_input_mb);
  options.summary = o.summary;
  if (o.recheck && !o.quiet) {
    std::cerr << "verify --campaign: rechecking " << *o.recheck << " records chosen by --recheck-seed "
              << options.recheck_seed << "\n";
  }
  const Verdict v = verify_campaign(source, o.campaign, options);
  print_report(o.campaign, v, o.quiet);
  return v.valid ? kExitOk : kExitNo;
}

int run_verify(const VerifyCliOptions& o) {
  if (!o.campaign.empty()) return run_verify_campaign(o);
  if (o.certificates.empty()) throw InputError("", "verify: no certificate given");
  if (o.recheck || !o.recheck_seed.empty() || !o.summary.empty()) {
    throw InputError("", "--recheck, --recheck-seed and --summary belong to --campaign");
  }
  std::vector<detail::NamedPath> inputs{{"--problem", o.problem}};
  for (const std::string& file : o.certificates) inputs.push_back({"certificate", file});
  detail::check_outputs({{"--junit", o.junit}}, inputs);
  VerifyOptions options;
  options.replay = !o.no_replay;
  options.require_replay = o.require_replay;
  options.gain_rtol = o.gain_rtol;
  const ReadLimits limits = input_limits(o.max_input_mb);
  if (!o.problem.empty()) {
    try {
      options.problem = read_json_file(o.problem, limits);
    } catch (const InputError& e) {
      std::cerr << "helisynth: error: " << error_text(o.problem, e) << "\n";
      return kExitBadInput;
    }
  }

  bool any_rejected = false;
  bool any_unreadable = false;
  std::vector<JunitCase> junit_cases;
  for (const std::string& file : o.certificates) {
    try {
      const Verdict v = verify_certificate(read_json_file(file, limits), options);
      any_rejected = any_rejected || !v.valid;
      junit_cases.push_back({file, v, std::nullopt});
      if (o.json) {
        nlohmann::json j = to_json(v);
        j["file"] = file;
        std::cout << j.dump() << "\n" << std::flush;
      } else {
        print_report(file, v, o.quiet);
      }
    } catch (const InputError& e) {
      any_unreadable = true;
      junit_cases.push_back({file, Verdict{}, error_text(file, e)});
      std::cerr << "helisynth: error: " << error_text(file, e) << "\n" << std::flush;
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
  if (!o.junit.empty()) {
    try {
      write_file_atomically(o.junit, junit_report(junit_cases));
    } catch (const InputError& e) {
      std::cerr << "helisynth: error: " << error_text(o.junit, e) << "\n";
      return kExitBadInput;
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
      "--junit FILE: also a JUnit XML report (one testcase per certificate, one failure per\n"
      "failed check, an error for an unreadable one), written atomically, for CI test reporters.\n"
      "Checks of what the solver reported: 'radius' (|x|_2 of the point within lmi.radius),\n"
      "'blocks' (each lambda_max in its proven enclosure), 't' (feasp's t against the proven\n"
      "blocks or the dual); 'objective' and 'solver' say what is not proven.\n"
      "Exit: 0 every certificate valid, 1 any rejected, 2 any unreadable (the others are\n"
      "still verified) or bad usage.");
  sub->add_option("certificates", o->certificates,
                  "Certificate files (schemas/certificate.schema.json)")
      ->expected(0, -1);
  sub->add_option(
      "--problem", o->problem,
      "Problem file the certificates must be for (its digest must equal the embedded problem's)");
  CLI::Option* no_replay =
      sub->add_flag("--no-replay", o->no_replay, "Do not replay the closed loop");
  sub->add_flag("--require-replay", o->require_replay,
                "Reject a certificate whose closed loop was not replayed (no controller and "
                "scenario in its problem, or an infeasible claim): the CI gate for gains")
      ->excludes(no_replay);
  sub->add_option("--junit", o->junit, "Also write a JUnit XML report to FILE");
  add_input_limit_option(sub, o->max_input_mb, "input files");
  sub->add_flag("--json", o->json, "JSON Lines on stdout instead of the text report");
  sub->add_option(
         "--gain-rtol", o->gain_rtol,
         "Tolerance on the relative Frobenius error of L1 and L2 against P1^-1 X and P3^-1 Y^T\n"
         "(at most 1e-6)")
      ->capture_default_str()
      ->check(positive_finite("--gain-rtol", kMaxGainRtol,
                              "1e-6 (the recomputed gains are exact to about 1e-15; a looser "
                              "tolerance would pass gains that are not P1^-1 X, P3^-1 Y^T)"));
  sub->add_flag("-q,--quiet", o->quiet, "Text report: only failed checks and the verdict lines");
  sub->add_option("--campaign", o->campaign,
                  "OUT.jsonl: check a clearance campaign (helisynth clear) of the one certificate (or of --problem\n"
                  "with gains): its header re-derived, every record's draws, the records replayed again and\n"
                  "compared field by field, the bound recomputed");
  sub->add_option("--recheck", o->recheck, "--campaign: replay only K records, chosen by --recheck-seed (printed)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--recheck-seed", o->recheck_seed, "--campaign: the seed that chooses the --recheck records");
  sub->add_option("--summary", o->summary, "--campaign: also check this --summary FILE of clear against the records");
  sub->callback([o, &run]() { run = [o]() { return run_verify(*o); }; });
}

}  // namespace helisynth::cli
