// Consistency a user notices (issue 17 item 6), through the binary: -q on every subcommand, the
// schema's scenario.step, 6 significant digits in human text, the units table of the docs, "did
// you mean", the digest mismatch's values, --require-replay on an infeasible certificate, and the
// note of a sweep that cannot change t*.
#include <sys/wait.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "formats/format.hpp"
#include "support/cli.hpp"

namespace {

using nlohmann::json;

using helisynth::test::source_path;

using helisynth::test::slurp;

json read_json(const std::string& path) { return json::parse(slurp(path)); }

void write(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

// A fresh folder under the test temp dir for each test.
std::string temp_dir() {
  std::string tmpl = ::testing::TempDir() + "/consistency-XXXXXX";
  std::vector<char> buf(tmpl.begin(), tmpl.end());
  buf.push_back('\0');
  const char* made = ::mkdtemp(buf.data());
  EXPECT_NE(made, nullptr);
  return made ? std::string(made) : ::testing::TempDir();
}

using helisynth::test::CliRun;

// Runs `helisynth ARGS` with stdout and stderr captured in files of `dir`.
CliRun run(const std::string& dir, const std::string& args) { return helisynth::test::run_cli(args, dir); }

bool has(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// --- c: the helper ----------------------------------------------------------------------------

TEST(Distinct, SixDigitsUnlessTheyWouldPrintAlike) {
  using helisynth::detail::distinct;
  // Hand-derived: 0.123456789 at 6 significant digits is 0.123457; 0.25 needs no more.
  EXPECT_EQ(distinct(0.123456789, 0.25), std::make_pair(std::string("0.123457"), std::string("0.25")));
  // 0.5000001 and 0.5 both print "0.5" at 6 digits; at 7 they are 0.5000001 and 0.5.
  EXPECT_EQ(distinct(0.5000001, 0.5), std::make_pair(std::string("0.5000001"), std::string("0.5")));
  // 2.00000049 and 2.0000001: 6 digits "2" and "2", 7 digits "2" and "2", 8 digits "2.0000005", "2.0000001".
  EXPECT_EQ(distinct(2.00000049, 2.0000001), std::make_pair(std::string("2.0000005"), std::string("2.0000001")));
  // Neighbouring doubles need all 17: 1 + 2^-52 = 1.0000000000000002220446...
  EXPECT_EQ(distinct(std::nextafter(1.0, 2.0), 1.0),
            std::make_pair(std::string("1.0000000000000002"), std::string("1")));
  // Equal values: 6 digits.
  EXPECT_EQ(distinct(M_PI, M_PI), std::make_pair(std::string("3.14159"), std::string("3.14159")));
}

// --- a: -q on every subcommand ------------------------------------------------------------------

// Every subcommand takes -q, and -q never silences an error: a missing input is exit 2 with
// helisynth's own one-line error (a refused -q would be CLI11's "not expected" message).
TEST(Quiet, EverySubcommandAcceptsItAndStillPrintsErrors) {
  const std::string dir = temp_dir();
  const std::string missing = dir + "/missing.json";
  const std::vector<std::string> commands = {
      "synth " + missing + " -o " + dir + "/c.json -q",
      "verify " + missing + " -q",
      "simulate " + missing + " -q",
      "sweep " + missing + " --vary controller.k1=1,2 -q",
      "merge " + missing + " -q -o " + dir + "/m.jsonl",
      "frontier " + missing + " --scale lmi.M2 -q",
      "envelope " + missing + " --rates 0.25:2:3 -q",
      "tune " + missing + " --params controller.k1 --bounds 1:4 -o " + dir + "/t.json -q",
      "export " + missing + " --format sdpa -o " + dir + "/x.dat-s -q",
      "import " + missing + " " + missing + " --from csdp -o " + dir + "/i.json -q",
  };
  for (const std::string& c : commands) {
    const CliRun r = run(dir, c);
    EXPECT_EQ(r.code, 2) << c << "\n" << r.err;
    EXPECT_FALSE(has(r.err, "not expected")) << c << ": " << r.err;
    EXPECT_TRUE(has(r.err + r.out, "missing.json")) << c << ": the error must still print: " << r.err;
  }
}

// On success, -q leaves stderr empty where the same run without it logs.
TEST(Quiet, SilencesTheLogsOfSynthSimulateSweepAndMerge) {
  const std::string dir = temp_dir();
  const std::string problem = source_path("problems/default.json");
  const std::string cert = dir + "/cert.json";
  CliRun r = run(dir, "synth " + problem + " -o " + cert + " -q");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err, "");

  r = run(dir, "simulate " + problem + " --cert " + cert);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(has(r.err, "constraints held"));
  r = run(dir, "simulate " + problem + " --cert " + cert + " -q");
  EXPECT_EQ(r.code, 0);
  EXPECT_EQ(r.err, "");

  const std::string sweep = "sweep " + problem + " --vary controller.k1=1,2 -j 1 -o " + dir + "/s.jsonl";
  r = run(dir, sweep);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(has(r.err, "outside LMI (31)"));
  r = run(dir, sweep + " -q");
  EXPECT_EQ(r.code, 0);
  EXPECT_EQ(r.err, "");

  r = run(dir, "merge " + dir + "/s.jsonl -q -o " + dir + "/m.jsonl");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  // The merge of one complete shard is that shard.
  EXPECT_EQ(slurp(dir + "/m.jsonl").substr(0, 40), slurp(dir + "/s.jsonl").substr(0, 40));

  r = run(dir, "verify " + cert + " -q");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(r.err, "");
}

// --- b: the schema says what scenario.step is ---------------------------------------------------

TEST(Schema, ScenarioStepIsTheSamplingInterval) {
  const json schema = read_json(source_path("schemas/problem.schema.json"));
  const std::string d = schema.at("properties").at("scenario").at("properties").at("step").at("description");
  EXPECT_TRUE(has(d, "Sampling interval")) << d;
  EXPECT_TRUE(has(d, "rk4")) << d;
  EXPECT_FALSE(has(d, "Integration step")) << d;
}

// --- c: the replay's failure reason at 6 digits ----------------------------------------------------

// docs/GUIDE.md's failed replay: k1 = 3.75 on problems/certified.json takes phat out of the rate box.
TEST(Digits, ReplayFailureReasonPrintsSixSignificantDigits) {
  const std::string dir = temp_dir();
  json p = read_json(source_path("problems/certified.json"));
  p["controller"]["k1"] = 3.75;
  write(dir + "/stiff.json", p.dump());
  const CliRun r = run(dir, "synth " + dir + "/stiff.json -o " + dir + "/stiff.cert.json --json");
  ASSERT_EQ(r.code, 4) << r.err;
  const json summary = json::parse(r.out);
  const std::string reason = summary.at("replay").at("failure").at("reason");
  const std::regex pattern(R"(\|phat\| = ([0-9.e+-]+) > ([0-9.e+-]+))");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(reason, m, pattern)) << reason;
  const double box = p.at("lmi").at("lipschitz").at("rates").at(0).get<double>();
  const double value = std::stod(m[1].str());
  EXPECT_GT(value, box) << reason;
  // The fewest significant digits, at least 6, at which value and box print differently: the
  // crossing is located on the dense output, so the value may sit just above the box.
  int k = 6;
  char a[48], b[48];
  for (;; ++k) {
    std::snprintf(a, sizeof a, "%.*g", k, value);
    std::snprintf(b, sizeof b, "%.*g", k, box);
    if (std::string(a) != b || k == 17) break;
  }
  EXPECT_EQ(m[1].str(), a) << reason;
  EXPECT_EQ(m[2].str(), b) << reason;
  EXPECT_LT(k, 17) << reason;
  // The human log says the same.
  EXPECT_TRUE(has(r.err, reason)) << r.err;
}

// --- d: the units table ---------------------------------------------------------------------------

// Every column of simulate --csv and of sweep's CSV (with --replay) has a row in the table.
TEST(Docs, UnitsTableCoversEveryColumnOfTheRealOutput) {
  const std::string dir = temp_dir();
  const std::string guide = slurp(source_path("docs/GUIDE.md"));
  const std::size_t start = guide.find("## Units of the outputs");
  ASSERT_NE(start, std::string::npos);
  const std::size_t end = guide.find("\n## ", start + 5);
  const std::string section = guide.substr(start, end - start);
  std::set<std::string> documented;
  const std::regex row(R"(^\| *`([^`]+)`)");
  std::istringstream lines(section);
  for (std::string line; std::getline(lines, line);) {
    std::smatch m;
    if (std::regex_search(line, m, row)) documented.insert(m[1].str());
  }
  auto header_of = [](const std::string& text, bool skip_comment) {
    std::istringstream in(text);
    std::string line;
    std::getline(in, line);
    if (skip_comment && line.rfind("# ", 0) == 0) std::getline(in, line);
    std::vector<std::string> cols;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cols.push_back(c);
    return cols;
  };
  const std::string problem = source_path("problems/default.json");
  CliRun r = run(dir, "synth " + problem + " -o " + dir + "/c.json -q");
  ASSERT_EQ(r.code, 0);
  r = run(dir, "simulate " + problem + " --cert " + dir + "/c.json -q --csv " + dir + "/run.csv");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::vector<std::string> sim = header_of(slurp(dir + "/run.csv"), false);
  ASSERT_GT(sim.size(), 40u);
  for (const std::string& c : sim) EXPECT_TRUE(documented.count(c)) << "simulate --csv column " << c;
  r = run(dir, "sweep " + problem + " --vary controller.k1=1 --replay -j 1 -q -o " + dir + "/s.csv");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::vector<std::string> sw = header_of(slurp(dir + "/s.csv"), true);
  ASSERT_GT(sw.size(), 20u);
  for (std::string c : sw) {
    if (c == "controller.k1") continue;  // a --vary key: its unit is the key's
    // replay.<field>[.<i>] is the replay table's <field>; eps.<i> is eps.
    if (c.rfind("replay.", 0) == 0) c = c.substr(7);
    const std::size_t dot = c.rfind('.');
    if (dot != std::string::npos && std::isdigit(static_cast<unsigned char>(c[dot + 1]))) c.resize(dot);
    EXPECT_TRUE(documented.count(c)) << "sweep CSV column " << c;
  }
  // Every key of synth --json and simulate --json.
  r = run(dir, "synth " + problem + " -o " + dir + "/c2.json -q --json");
  ASSERT_EQ(r.code, 0);
  const json synth_json = json::parse(r.out);
  for (const auto& [key, unused] : synth_json.items()) EXPECT_TRUE(documented.count(key)) << "synth --json " << key;
  r = run(dir, "simulate " + problem + " --cert " + dir + "/c.json -q --json");
  ASSERT_EQ(r.code, 0);
  const json sj = json::parse(r.out);
  for (const auto& [key, value] : sj.items()) {
    if (value.is_object()) {
      for (const auto& [sub, unused] : value.items()) EXPECT_TRUE(documented.count(key + "." + sub)) << key << "." << sub;
    } else {
      EXPECT_TRUE(documented.count(key)) << "simulate --json " << key;
    }
  }
}

// --- e: did you mean ------------------------------------------------------------------------------

TEST(Messages, MisspelledKeyGetsTheNearestAllowedOne) {
  const std::string dir = temp_dir();
  json p = read_json(source_path("problems/default.json"));
  p["airframe"]["intertia"] = p["airframe"]["inertia"];
  p["airframe"].erase("inertia");
  write(dir + "/typo.json", p.dump());
  CliRun r = run(dir, "synth " + dir + "/typo.json -o " + dir + "/c.json");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(has(r.err, "/airframe/intertia")) << r.err;
  EXPECT_TRUE(has(r.err, "did you mean \"inertia\"?")) << r.err;
  // Nothing near: no suggestion, still the allowed list.
  json q = read_json(source_path("problems/default.json"));
  q["airframe"]["colour"] = 1;
  write(dir + "/far.json", q.dump());
  r = run(dir, "synth " + dir + "/far.json -o " + dir + "/c.json");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(has(r.err, "unknown key \"colour\"")) << r.err;
  EXPECT_FALSE(has(r.err, "did you mean")) << r.err;
  EXPECT_TRUE(has(r.err, "allowed:")) << r.err;
}

// --- f: digest mismatch ---------------------------------------------------------------------------

TEST(Verify, DigestMismatchShowsBothValuesAndWhatToDo) {
  const std::string dir = temp_dir();
  const std::string problem = source_path("problems/default.json");
  CliRun r = run(dir, "synth " + problem + " -o " + dir + "/c.json -q --no-replay");
  ASSERT_EQ(r.code, 0) << r.err;
  json p = read_json(problem);
  const json old_mass = p["airframe"]["mass"];
  p["airframe"]["mass"] = 3.2;
  write(dir + "/changed.json", p.dump());
  r = run(dir, "verify " + dir + "/c.json --problem " + dir + "/changed.json --no-replay");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_TRUE(has(r.out, "/airframe/mass: " + old_mass.dump() + " in the certificate, 3.2 in --problem")) << r.out;
  EXPECT_TRUE(has(r.out, "re-run synth and commit the new certificate")) << r.out;
}

// --- g: --require-replay on an infeasible certificate --------------------------------------------

TEST(Verify, RequireReplayRejectsAnInfeasibleCertificateAsInfeasible) {
  const std::string dir = temp_dir();
  CliRun r = run(dir, "synth " + source_path("problems/aerospace2023.json") + " -o " + dir + "/inf.json -q");
  ASSERT_EQ(r.code, 1) << r.err;
  const double t = read_json(dir + "/inf.json").at("t").get<double>();
  ASSERT_GT(t, 0.0);
  char expected[64];
  std::snprintf(expected, sizeof expected, "LMI infeasible (t* = %.6e)", t);
  r = run(dir, "verify " + dir + "/inf.json --require-replay");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_TRUE(has(r.out, expected)) << r.out;
  EXPECT_TRUE(has(r.out, "FAIL  feasible")) << r.out;
  EXPECT_FALSE(has(r.out, "FAIL  replay")) << r.out;
  // Without the flag the same certificate is a valid proof of infeasibility.
  r = run(dir, "verify " + dir + "/inf.json");
  EXPECT_EQ(r.code, 0) << r.out;
}

// --- h: a sweep that cannot change t* -----------------------------------------------------------

TEST(Sweep, KeysOutsideTheLmiAreNamedAndReplaySuggested) {
  const std::string dir = temp_dir();
  const std::string problem = source_path("problems/default.json");
  CliRun r = run(dir, "sweep " + problem + " --vary controller.k1=1,2 --vary scenario.horizon=1,2 --check");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(has(r.err, "every varied key (controller.k1, scenario.horizon) is outside LMI (31)")) << r.err;
  EXPECT_TRUE(has(r.err, "t* cannot change")) << r.err;
  EXPECT_TRUE(has(r.err, "add --replay")) << r.err;
  r = run(dir, "sweep " + problem + " --vary controller.k1=1,2 --replay --check");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(has(r.err, "outside LMI (31)")) << r.err;
  EXPECT_FALSE(has(r.err, "add --replay")) << r.err;
  // One key inside the LMI: no note.
  r = run(dir, "sweep " + problem + " --vary controller.k1=1,2 --vary lmi.M2=0.1,0.2 --check");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_FALSE(has(r.err, "outside LMI")) << r.err;
}

}  // namespace
