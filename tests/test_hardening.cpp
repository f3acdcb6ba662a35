// Hostile input and forged certificates (issue 9), end to end through the command line: every
// case asserts the exact exit code and the message. The hostile files are generated here
// (tests/hostile_inputs.hpp), never committed. What each forged certificate must trip is known
// in advance from how it was forged; the numbers it is compared with come from the honest
// certificate or from hand computation.
#include <gtest/gtest.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <signal.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "helisynth/error.hpp"
#include "helisynth/json_io.hpp"
#include "helisynth/problem.hpp"
#include "hostile_inputs.hpp"
#include "support/cli.hpp"
#include "formats/temp_file_guard.hpp"

namespace helisynth {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;
using test::CliRun;
using test::slurp;

json bundled(const std::string& name) {
  return json::parse(slurp(std::string(HELISYNTH_SOURCE_DIR) + "/problems/" + name));
}

class Hardening : public test::CliTest {
 protected:
  // synth of `problem` into `cert`; the exit code is the claim (0 feasible, 1 infeasible).
  int synth(const json& problem, const std::string& cert) const {
    write(cert + ".problem.json", problem);
    return run("synth -q " + path(cert + ".problem.json") + " -o " + path(cert)).code;
  }

  // The leftover files of the folder other than `keep`.
  std::vector<std::string> others(const std::vector<std::string>& keep) const {
    std::vector<std::string> out;
    for (const auto& entry : fs::directory_iterator(dir_)) {
      const std::string name = entry.path().filename().string();
      if (std::find(keep.begin(), keep.end(), name) == keep.end()) out.push_back(name);
    }
    return out;
  }
};

// One verify report line of a check: "  FAIL  NAME  DETAIL".
std::string line_of(const std::string& out, const std::string& prefix) {
  const std::size_t at = out.find(prefix);
  if (at == std::string::npos) return "";
  return out.substr(at, out.find('\n', at) - at);
}

std::string zeros(int count) {
  std::string s;
  for (int i = 0; i < count; ++i) s += "/0";
  return s;
}

void rehash(json& cert) { cert["problem_sha256"] = problem_digest(cert["problem"]); }

// ---------------------------------------------------------------------------------------------
// Item 1: nesting. 100000 nested arrays in the embedded problem's description; the root, the
// problem and the description are levels 1-3, so the first refused array (level 65) is the
// 62nd inside the description. The batch goes on to the next certificate.

TEST_F(Hardening, DeeplyNestedCertificateIsUnreadableAndTheBatchGoesOn) {
  ASSERT_EQ(synth(bundled("default.json"), "good.json"), 0);
  const json good = read("good.json");
  write_text("deep.json",
             hostile::with_raw_value(good, "/problem/description", hostile::nested_arrays(100000)));
  const CliRun r = run("verify -q " + path("deep.json") + " " + path("good.json"));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(r.err, "helisynth: error: " + path("deep.json") + ": /problem/description" +
                       zeros(62) + ": nested deeper than 64 levels\n");
  EXPECT_NE(r.out.find("UNREADABLE  " + path("deep.json") + "\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("VALID     " + path("good.json") + "\n"), std::string::npos) << r.out;
}

// The library entry (certificates built in memory, e.g. by a fuzzer) has the same cap.
TEST_F(Hardening, DeeplyNestedDocumentRefusedWithoutRecursion) {
  json deep = json::array();
  json* at = &deep;
  for (int i = 0; i < 100; ++i) {
    at->push_back(json::array());
    at = &(*at)[0];
  }
  try {
    require_nesting_depth(deep, kMaxNestingDepth);
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.path(), zeros(kMaxNestingDepth));
    EXPECT_EQ(e.reason(), "nested deeper than 64 levels");
  }
  EXPECT_NO_THROW(require_nesting_depth(json::parse(hostile::nested_arrays(64)), 64));
}

// ---------------------------------------------------------------------------------------------
// Item 2: every recorded replay field is compared. The true values come from the honest
// certificate's replay (verify prints max_lipschitz_ratio = 11.5099 for it).

TEST_F(Hardening, EveryRecordedReplayFieldIsCompared) {
  ASSERT_EQ(synth(bundled("default.json"), "good.json"), 0);
  const json good = read("good.json");
  ASSERT_GT(good["replay"]["max_lipschitz_ratio"].get<double>(), 11.0);
  struct Forgery {
    std::string name;
    void (*forge)(json&);
    std::string detail;
  };
  const std::vector<Forgery> forgeries = {
      {"lipschitz", [](json& r) { r["max_lipschitz_ratio"] = 0.1; },
       "/replay/max_lipschitz_ratio: recorded 1.000000e-01, replay gives "},
      {"max_abs_u", [](json& r) { r["max_abs_u"] = {0, 0, 0, 0}; },
       "/replay/max_abs_u/0: recorded 0.000000e+00, replay gives "},
      {"samples", [](json& r) { r["samples"] = r["samples"].get<int>() + 1; },
       "/replay/samples: recorded 40002, replay gives 40001"},
      {"unknown", [](json& r) { r["verified_by"] = "me"; },
       "/replay/verified_by: recorded, but the replay has no such field"},
      {"missing", [](json& r) { r.erase("final_abs_e1"); },
       "/replay/final_abs_e1: missing from the recorded summary"},
      {"failure", [](json& r) { r["failure"] = {{"time", 0}, {"channel", ""}, {"reason", "x"}}; },
       "/replay/failure: recorded {\"channel\":\"\",\"reason\":\"x\",\"time\":0}, replay gives "
       "null"},
  };
  for (const Forgery& f : forgeries) {
    json cert = good;
    f.forge(cert["replay"]);
    write(f.name + ".json", cert);
    const CliRun r = run("verify -q " + path(f.name + ".json"));
    EXPECT_EQ(r.code, 1) << f.name << r.out;
    EXPECT_NE(line_of(r.out, "  FAIL  replay       ").find(f.detail), std::string::npos)
        << f.name << "\n" << r.out;
    EXPECT_NE(r.out.find("REJECTED  " + path(f.name + ".json") + " (failed: replay)"),
              std::string::npos)
        << f.name << r.out;
  }
}

// ---------------------------------------------------------------------------------------------
// Item 3: radius. With lmi.radius 1 the LMI has no feasible point in the unit ball (synth says
// infeasible, the dual proves it); the feasible point synthesised for radius 1e9 has
// |x|_2 ~ 1.4e3, so the same point relabelled for radius 1 is rejected.

TEST_F(Hardening, FeasiblePointOutsideTheRadiusRejected) {
  json small = bundled("default.json");
  small["lmi"]["radius"] = 1;
  write("small.json", small);
  const CliRun s = run("synth " + path("small.json") + " -o " + path("small.cert.json"));
  EXPECT_EQ(s.code, 1) << s.err;
  EXPECT_NE(s.err.find("  infeasible within radius 1: no strictly feasible point with "
                       "|x|_2 <= 1 (t* > 0 there; the LMI may be feasible outside)"),
            std::string::npos)
      << s.err;
  CliRun v = run("verify " + path("small.cert.json"));
  EXPECT_EQ(v.code, 0) << v.out;
  EXPECT_NE(line_of(v.out, "  ok    dual").find(": infeasible within radius 1.000e+00 (no x with "
                                                 "|x|_2 <= 1.000e+00 satisfies LMI (31) strictly"),
            std::string::npos)
      << v.out;

  ASSERT_EQ(synth(bundled("default.json"), "wide.json"), 0);
  json forged = read("wide.json");
  forged["problem"]["lmi"]["radius"] = 1;
  rehash(forged);
  write("forged.json", forged);
  v = run("verify -q --no-replay " + path("forged.json"));
  EXPECT_EQ(v.code, 1) << v.out;
  const std::string line = line_of(v.out, "  FAIL  radius       ");
  EXPECT_EQ(line.rfind("  FAIL  radius       |x|_2 <= 1.4", 0), 0u) << v.out;
  EXPECT_NE(line.find("e+03 exceeds the problem's radius 1.000e+00"), std::string::npos) << v.out;
  EXPECT_NE(v.out.find("(failed: radius)"), std::string::npos) << v.out;
}

// ---------------------------------------------------------------------------------------------
// Item 4: gains on an infeasible certificate.

TEST_F(Hardening, InfeasibleCertificateWithGainsRejectedAndNotSimulated) {
  const std::string paper = std::string(HELISYNTH_SOURCE_DIR) + "/problems/paper-gains-replay.json";
  ASSERT_EQ(run("synth -q " + paper + " -o " + path("paper.cert.json")).code, 1);
  json cert = read("paper.cert.json");
  const json I = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}};
  cert["gains"] = {{"L1", I}, {"L2", I}};
  write("forged.json", cert);
  const CliRun v = run("verify -q " + path("forged.json"));
  EXPECT_EQ(v.code, 1) << v.out;
  EXPECT_EQ(line_of(v.out, "  FAIL  gains"),
            "  FAIL  gains        an infeasible certificate must not carry gains (gains must be "
            "null): no LMI solution certifies them");
  const CliRun s = run("simulate " + paper + " --cert " + path("forged.json"));
  EXPECT_EQ(s.code, 2);
  EXPECT_EQ(s.err, "helisynth: error: /status: the certificate claims \"infeasible\", not "
                   "\"feasible\": it certifies no gains to replay\n");
}

// ---------------------------------------------------------------------------------------------
// Item 5: what the solver reported. t = -1e9 is far below lambda_max(M) ~ -0.95 (the proven
// margin of the honest certificate); a lambda_max of 0 is outside M's proven enclosure.

TEST_F(Hardening, ForgedReportedNumbersRejected) {
  ASSERT_EQ(synth(bundled("default.json"), "good.json"), 0);
  const json good = read("good.json");
  json cert = good;
  cert["t"] = -1e9;
  write("t.json", cert);
  CliRun r = run("verify -q --no-replay " + path("t.json"));
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(line_of(r.out, "  FAIL  t ").find("t = -1.000000e+09 is below the proven max_k "
                                              "lambda_max(F_k) >= -9.4975"),
            std::string::npos)
      << r.out;

  cert = good;
  cert["blocks"][0]["lambda_max"] = 0.0;
  write("lambda.json", cert);
  r = run("verify -q --no-replay " + path("lambda.json"));
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(line_of(r.out, "  FAIL  blocks").find("reported lambda_max(M) = 0.000000e+00 is "
                                                  "outside the proven [-9.4975"),
            std::string::npos)
      << r.out;

  cert = good;
  cert["t_lower"] = 1.0;
  write("t_lower.json", cert);
  r = run("verify -q --no-replay " + path("t_lower.json"));
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(line_of(r.out, "  FAIL  t ").find("t_lower = 1.000000e+00 exceeds t = -9.4975"),
            std::string::npos)
      << r.out;

  // Issue 19 item 5: the top-level objective is outside the digest. The review's forgery
  // relabelled it max-decay (whose t verify used not to check) with t = t_lower = -1e6: the
  // label must agree with the embedded problem's lmi.objective (feasibility), and t is checked
  // by the embedded problem's objective, so both fail; the numbers are the honest
  // certificate's proven margin -0.9497 of M (above).
  cert = good;
  cert["objective"] = "max-decay";
  cert["t"] = -1e6;
  cert["t_lower"] = -1e6;
  write("objective.json", cert);
  r = run("verify --no-replay " + path("objective.json"));
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(line_of(r.out, "  FAIL  objective").find("the certificate's objective 'max-decay' is not its embedded "
                                                     "problem's lmi.objective 'feasibility'"),
            std::string::npos)
      << r.out;
  EXPECT_NE(line_of(r.out, "  FAIL  t ").find("t = -1.000000e+06 is below the proven max_k "
                                              "lambda_max(F_k) >= -9.4975"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("(failed: t, objective)"), std::string::npos) << r.out;
  EXPECT_NE(line_of(r.out, "  ok    solver").find("informational: not checked"),
            std::string::npos);

  // An infeasible claim: t must be at least the dual's proven lower bound on t*.
  ASSERT_EQ(run("synth -q " + std::string(HELISYNTH_SOURCE_DIR) +
                "/problems/aerospace2023.json -o " + path("paper.json"))
                .code,
            1);
  cert = read("paper.json");
  cert["t"] = -1e9;
  write("paper_t.json", cert);
  r = run("verify -q " + path("paper_t.json"));
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(line_of(r.out, "  FAIL  t ").find("t = -1.000000e+09 is below the dual's proven "
                                              "t* >= "),
            std::string::npos)
      << r.out;
  r = run("verify " + path("paper.json"));
  EXPECT_EQ(r.code, 0) << r.out;
  // The printed problem's t* = 0.436655 (README, cvxopt): the proven bound must lie below it.
  const std::string t_line = line_of(r.out, "  ok    t ");
  const std::size_t at = t_line.find("t* >= ");
  ASSERT_NE(at, std::string::npos) << r.out;
  const double floor = std::strtod(t_line.c_str() + at + 6, nullptr);
  EXPECT_GT(floor, 0.0);
  EXPECT_LE(floor, 0.4366549668);
}

// The new checks reject nothing honest: certificates of every objective, with and without a
// scenario, feasible and infeasible, verify. synth --objective records the objective in the
// embedded problem (issue 19 item 5), so the certificate is pinned by the problem file with
// that lmi.objective: the bundled file itself for its own objective (feasibility).
TEST_F(Hardening, HonestCertificatesOfEveryObjectiveStillVerify) {
  const std::string dir = std::string(HELISYNTH_SOURCE_DIR) + "/problems/";
  for (const std::string objective : {"feasibility", "max-decay", "analytic-center"}) {
    const CliRun s = run("synth -q --objective " + objective + " " + dir + "default.json -o " +
                         path(objective + ".json"));
    ASSERT_EQ(s.code, 0) << objective << s.err;
    EXPECT_EQ(read(objective + ".json")["problem"]["lmi"]["objective"], objective);
    json pinned = bundled("default.json");
    pinned["lmi"]["objective"] = objective;
    write(objective + ".problem.json", pinned);
    const CliRun v = run("verify --require-replay --problem " + path(objective + ".problem.json") + " " +
                         path(objective + ".json"));
    EXPECT_EQ(v.code, 0) << objective << "\n" << v.out;
  }
  EXPECT_EQ(run("verify -q --problem " + dir + "default.json " + path("feasibility.json")).code, 0);
  // The bundled file (feasibility) does not pin a max-decay certificate: the digests differ at
  // /lmi/objective.
  const CliRun other = run("verify -q --problem " + dir + "default.json " + path("max-decay.json"));
  EXPECT_EQ(other.code, 1);
  EXPECT_NE(line_of(other.out, "  FAIL  digest").find("at /lmi/objective"), std::string::npos) << other.out;
  ASSERT_EQ(run("synth -q " + dir + "aerospace2023.json -o " + path("paper.json")).code, 1);
  EXPECT_EQ(run("verify --problem " + dir + "aerospace2023.json " + path("paper.json")).code, 0);
}

// Issue 19 item 5: the point of a max-decay certificate is phase 2's, and t is phase 1's value
// at a point the certificate does not carry; what holds for any objective is that this point
// (in the ball and the hard bounds) bounds t* from above, so a t_lower above its proven
// max_k lambda_max is no lower bound on t*. The reference is the honest certificate's own
// reported lambda_max of the relaxed blocks (eigenvalues by another route than the proof).
TEST_F(Hardening, MaxDecayTLowerCheckedAgainstThePoint) {
  const std::string dir = std::string(HELISYNTH_SOURCE_DIR) + "/problems/";
  ASSERT_EQ(run("synth -q --no-replay --objective max-decay " + dir + "default.json -o " + path("decay.json")).code, 0);
  const json good = read("decay.json");
  double reported = -1e300;
  for (const json& b : good["blocks"]) {
    const std::string name = b["name"];
    if (name == "M" || name == "P" || name == "P1-eps5" || name == "P3-eps6" || name == "gamma")
      reported = std::max(reported, b["lambda_max"].get<double>());
  }
  ASSERT_LT(reported, -0.9e-4);  // the margin phase 2 keeps: about -1e-4
  CliRun r = run("verify --no-replay " + path("decay.json"));
  EXPECT_EQ(r.code, 0) << r.out;
  const std::string t_line = line_of(r.out, "  ok    t ");
  const std::string lead = "<= proven max_k lambda_max(F_k) <= ";
  const std::size_t at = t_line.find(lead);
  ASSERT_NE(at, std::string::npos) << r.out;
  const double ceiling = std::strtod(t_line.c_str() + at + lead.size(), nullptr);
  EXPECT_NEAR(ceiling, reported, 1e-5 * std::fabs(reported)) << t_line;  // 7 digits printed
  EXPECT_NE(t_line.find("phase 1's value at a point the certificate does not carry"), std::string::npos) << t_line;

  json cert = good;
  cert["t"] = -1e-5;
  cert["t_lower"] = -1e-5;
  write("forged.json", cert);
  r = run("verify -q --no-replay " + path("forged.json"));
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(line_of(r.out, "  FAIL  t ").find("t_lower = -1.000000e-05 exceeds the proven max_k lambda_max(F_k) <= "
                                              "-1.0000"),
            std::string::npos)
      << r.out;
}

// Issue 19 item 4: "infeasible" is a claim about |x|_2 <= lmi.radius that the dual must prove.
// At radius 1e300 the printed problem's dual reaches about 1e15 only (its residuals sit at the
// rounding floor): synth says inaccurate (exit 3) with the radius it reaches, never
// "infeasible". The rigorous prover of verify, a second route, confirms that radius: with
// lmi.radius a tenth of it, synth decides, and verify's proven radius is at least the one synth
// printed (synth's estimate is the conservative one).
TEST_F(Hardening, InfeasibleOnlyWhenTheDualReachesTheRadius) {
  json p = bundled("aerospace2023.json");
  p["lmi"]["radius"] = 1e300;
  write("far.json", p);
  const CliRun s = run("synth " + path("far.json") + " -o " + path("far.cert.json"));
  EXPECT_EQ(s.code, 3) << s.err;
  EXPECT_EQ(s.err.find("infeasible"), std::string::npos) << s.err;
  EXPECT_NE(s.err.find("  status: inaccurate (numerical-failure)"), std::string::npos) << s.err;
  const std::string lead = "its dual proves infeasibility only within |x|_2 <= ";
  const std::size_t at = s.err.find(lead);
  ASSERT_NE(at, std::string::npos) << s.err;
  const double reach = std::strtod(s.err.c_str() + at + lead.size(), nullptr);
  EXPECT_NE(s.err.find("(estimated), short of lmi.radius 1.000e+300: undecided"), std::string::npos) << s.err;
  EXPECT_GT(reach, 1e12);
  EXPECT_LT(reach, 1e18);
  const json cert = read("far.cert.json");
  EXPECT_EQ(cert["status"], "inaccurate");
  EXPECT_TRUE(cert["dual"].is_null());
  EXPECT_EQ(run("verify -q " + path("far.cert.json")).code, 1);

  p["lmi"]["radius"] = reach / 10;
  write("near.json", p);
  ASSERT_EQ(run("synth -q " + path("near.json") + " -o " + path("near.cert.json")).code, 1);
  const CliRun v = run("verify " + path("near.cert.json"));
  EXPECT_EQ(v.code, 0) << v.out;
  const std::string dual = line_of(v.out, "  ok    dual");
  const std::size_t r_at = dual.find("proven radius ");
  ASSERT_NE(r_at, std::string::npos) << v.out;
  const double proven = std::strtod(dual.c_str() + r_at + 14, nullptr);
  EXPECT_GE(proven, reach);
  EXPECT_LE(proven, 100 * reach);
}

// ---------------------------------------------------------------------------------------------
// Item 6: --require-replay.

TEST_F(Hardening, RequireReplayRejectsWhatWasNotReplayed) {
  json bare = bundled("default.json");
  bare.erase("controller");
  bare.erase("scenario");
  ASSERT_EQ(synth(bare, "bare.json"), 0);
  ASSERT_EQ(synth(bundled("default.json"), "full.json"), 0);
  EXPECT_EQ(run("verify -q " + path("bare.json")).code, 0);
  CliRun r = run("verify -q --require-replay " + path("bare.json") + " " + path("full.json"));
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_EQ(line_of(r.out, "  FAIL  replay"),
            "  FAIL  replay       --require-replay: the embedded problem has no controller and "
            "scenario, so the gains were not replayed (pin the problem file with --problem)");
  EXPECT_NE(r.out.find("VALID     " + path("full.json")), std::string::npos) << r.out;

  // Pinned to the committed problem file, the stripped certificate fails the digest too.
  r = run("verify -q --require-replay --problem " + std::string(HELISYNTH_SOURCE_DIR) +
          "/problems/default.json " + path("bare.json"));
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("(failed: digest, replay)"), std::string::npos) << r.out;

  ASSERT_EQ(run("synth -q " + std::string(HELISYNTH_SOURCE_DIR) +
                "/problems/aerospace2023.json -o " + path("paper.json"))
                .code,
            1);
  r = run("verify -q --require-replay " + path("paper.json"));
  EXPECT_EQ(r.code, 1);
  // Issue 17 item 6: it fails as what it is, not as a replay failure.
  EXPECT_EQ(line_of(r.out, "  FAIL  replay"), "") << r.out;
  EXPECT_EQ(line_of(r.out, "  FAIL  feasible").rfind("  FAIL  feasible     LMI infeasible (t* = ", 0), 0u) << r.out;

  r = run("verify --require-replay --no-replay " + path("full.json"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--no-replay excludes --require-replay"), std::string::npos) << r.err;
}

// ---------------------------------------------------------------------------------------------
// Items 8, 9, 11: input that must end fast with exit 2. (How fast is measured in
// docs/RELIABILITY.md, not asserted here.)

TEST_F(Hardening, HugeArrayOfObjectsRefusedByLength) {
  write_text("p.json", hostile::with_raw_value(bundled("default.json"), "/scenario/reference",
                                               hostile::array_of_empty_objects(200000)));
  const CliRun r = run("synth " + path("p.json") + " -o " + path("c.json"));
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.err, "helisynth: error: /scenario/reference: expected 4 entries, got 200000\n");
  EXPECT_FALSE(fs::exists(path("c.json")));
}

TEST_F(Hardening, NonRegularFilesRefused) {
  ASSERT_EQ(mkfifo(path("fifo").c_str(), 0600), 0);
  CliRun r = run("synth " + path("fifo") + " -o " + path("c.json"));
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.err, "helisynth: error: cannot read " + path("fifo") +
                       ": not a regular file (a FIFO); give a file\n");
  r = run("synth /dev/zero -o " + path("c.json"));
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.err, "helisynth: error: cannot read /dev/zero: not a regular file (a character "
                   "device); give a file\n");
  r = run("verify " + path("fifo"));
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.err, "helisynth: error: cannot read " + path("fifo") +
                       ": not a regular file (a FIFO); give a file\n");
  EXPECT_EQ(others({"fifo", "stdout", "stderr"}), std::vector<std::string>{});
}

// A 2 MiB description (2097152 bytes of text plus the rest of the file) against a 1 MiB cap.
TEST_F(Hardening, SizeCapRefusesAndCanBeRaised) {
  json p = bundled("default.json");
  p["description"] = std::string(2u << 20, 'x');
  write("big.json", p);
  const auto size = fs::file_size(path("big.json"));
  CliRun r = run("synth --max-input-mb 1 " + path("big.json") + " -o " + path("c.json"));
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.err, "helisynth: error: cannot read " + path("big.json") + ": " +
                       std::to_string(size) +
                       " bytes, over the input limit of 1048576 bytes (raise it with "
                       "--max-input-mb)\n");
  EXPECT_FALSE(fs::exists(path("c.json")));
  r = run("synth -q --no-replay --max-input-mb 3 " + path("big.json") + " -o " + path("c.json"));
  EXPECT_EQ(r.code, 0) << r.err;
  r = run("verify -q --max-input-mb 1 " + path("c.json"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("over the input limit of 1048576 bytes"), std::string::npos) << r.err;
  r = run("simulate --max-input-mb 1 " + path("big.json") + " --cert " + path("c.json"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("over the input limit of 1048576 bytes"), std::string::npos) << r.err;
}

TEST_F(Hardening, DeeplyNestedProblemRefused) {
  write_text("p.json", hostile::with_raw_value(bundled("default.json"), "/description",
                                               hostile::nested_objects(100000)));
  const CliRun r = run("synth " + path("p.json") + " -o " + path("c.json"));
  EXPECT_EQ(r.code, 2);
  // The root is level 1 and the description's object level 2: the 65th is at 63 "a"s below.
  std::string where = "/description";
  for (int i = 0; i < 63; ++i) where += "/a";
  EXPECT_EQ(r.err, "helisynth: error: " + where + ": nested deeper than 64 levels\n");
}

// The file shows M1 = 0.2 first; nlohmann alone would keep the second, 0.01.
TEST_F(Hardening, DuplicateKeysRefused) {
  const json p = bundled("default.json");
  write_text("p.json", hostile::with_duplicate_key(p, "/lmi", "M1", "0.2"));
  ASSERT_LT(slurp(path("p.json")).find("\"M1\":0.2"), slurp(path("p.json")).find("\"M1\":0.01"));
  CliRun r = run("synth " + path("p.json") + " -o " + path("c.json"));
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.err, "helisynth: error: /lmi/M1: duplicate key \"M1\" (each key may appear once "
                   "per object)\n");
  // In a certificate too (here at the top level).
  ASSERT_EQ(synth(p, "good.json"), 0);
  std::string text = slurp(path("good.json"));
  text.insert(1, "\"status\": \"infeasible\",");
  write_text("dup.json", text);
  r = run("verify " + path("dup.json"));
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.err, "helisynth: error: " + path("dup.json") +
                       ": /status: duplicate key \"status\" (each key may appear once per "
                       "object)\n");
}

TEST_F(Hardening, BytesAfterNulRefused) {
  const std::string text = bundled("default.json").dump();
  write_text("p.json", text + std::string(1, '\0') + "{\"garbage\": true}");
  const CliRun r = run("synth " + path("p.json") + " -o " + path("c.json"));
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.err, "helisynth: error: NUL byte at byte " + std::to_string(text.size() + 1) +
                       " (a JSON text cannot contain one)\n");
}

TEST_F(Hardening, GainToleranceMustBeFinitePositive) {
  ASSERT_EQ(synth(bundled("default.json"), "good.json"), 0);
  for (const std::string bad : {"nan", "0", "-1", "inf", "1e400", "x"}) {
    const CliRun r = run("verify --gain-rtol " + bad + " " + path("good.json"));
    EXPECT_EQ(r.code, 2) << bad;
    EXPECT_NE(r.err.find("--gain-rtol must be a finite number > 0, got " + bad), std::string::npos)
        << bad << ": " << r.err;
    EXPECT_LT(r.err.size(), 200u) << r.err;
  }
  EXPECT_EQ(run("verify -q --gain-rtol 1e-6 " + path("good.json")).code, 0);
  // Issue 19 item 5: above 1e-6 (the recomputed gains are exact to about 1e-15) the tolerance
  // would let wrong gains through: 0.5 passed gains 20 % away from P1^-1 X.
  for (const std::string loose : {"0.5", "1e300", "1.1e-6"}) {
    const CliRun r = run("verify --gain-rtol " + loose + " " + path("good.json"));
    EXPECT_EQ(r.code, 2) << loose;
    EXPECT_NE(r.err.find("--gain-rtol must be at most 1e-6 (the recomputed gains are exact to about 1e-15"),
              std::string::npos)
        << loose << ": " << r.err;
    EXPECT_EQ(r.out, "") << loose;
  }
}

// ---------------------------------------------------------------------------------------------
// Item 12 (epsilon part): a box with min = max is that fixed number. The same problem with
// eps3..eps6 written as fixed numbers gives the same claim and the same t*.

TEST_F(Hardening, EpsilonBoxOfOnePointIsFixed) {
  json boxed = bundled("default.json");
  json fixed = boxed;
  for (int i = 2; i < 6; ++i) {
    boxed["lmi"]["epsilon"][i] = {{"min", 100}, {"max", 100}};
    fixed["lmi"]["epsilon"][i] = 100;
  }
  write("boxed.json", boxed);
  write("fixed.json", fixed);
  const CliRun b = run("synth -q --json --no-replay " + path("boxed.json") + " -o " + path("b.cert"));
  const CliRun f = run("synth -q --json --no-replay " + path("fixed.json") + " -o " + path("f.cert"));
  ASSERT_NE(b.code, 3) << b.out << b.err;
  EXPECT_EQ(b.code, f.code);
  EXPECT_EQ(json::parse(b.out).at("t"), json::parse(f.out).at("t"));
  EXPECT_EQ(json::parse(b.out).at("status"), json::parse(f.out).at("status"));
}

// ---------------------------------------------------------------------------------------------
// Item 13: signals and temporary files.

// A child registers a guard for a file it created, then is killed by the signal: the file is
// gone and the child died of that signal.
TEST_F(Hardening, GuardedTemporaryFileRemovedOnSignal) {
  for (const int sig : {SIGINT, SIGTERM}) {
    const std::string tmp = path("guarded.tmp");
    const pid_t child = fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      const detail::TempFileGuard guard(tmp);
      std::ofstream(tmp) << "partial";
      raise(sig);
      _exit(0);  // not reached
    }
    int status = 0;
    ASSERT_EQ(waitpid(child, &status, 0), child);
    EXPECT_TRUE(WIFSIGNALED(status));
    if (WIFSIGNALED(status)) {
      EXPECT_EQ(WTERMSIG(status), sig);
    }
    EXPECT_FALSE(fs::exists(tmp)) << sig;
  }
}

// simulate --csv interrupted mid-run: neither the CSV nor its temporary file remains.
TEST_F(Hardening, InterruptedCsvLeavesNothing) {
  json p = bundled("paper-gains-replay.json");
  p["scenario"]["horizon"] = 800;  // 1.6e6 CSV rows (under the 2 GB estimate cap): seconds of work
  write("long.json", p);
  const std::string cmd = std::string(HELISYNTH_BINARY) + " simulate " + path("long.json") +
                          " --csv " + path("run.csv") + " >/dev/null 2>&1";
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    execl("/bin/sh", "sh", "-c", ("exec " + cmd).c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  // Wait until the temporary CSV exists (the run is under way), then interrupt it.
  bool started = false;
  for (int i = 0; i < 2000 && !started; ++i) {
    for (const auto& e : fs::directory_iterator(dir_))
      started = started || e.path().filename().string().rfind(".helisynth-", 0) == 0;
    if (!started) usleep(5000);
  }
  EXPECT_TRUE(started);
  kill(child, SIGINT);
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGINT) << status;
  EXPECT_EQ(others({"long.json"}), std::vector<std::string>{});
}

// A write error names the file (not the JSON pointer "/").
TEST_F(Hardening, WriteErrorNamesTheFile) {
  write("p.json", bundled("aerospace2023.json"));
  const CliRun r = run("synth -q " + path("p.json") + " -o " + path("no/such/dir/c.json"));
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.err, "helisynth: error: cannot write " + path("no/such/dir/c.json") +
                       ": No such file or directory\n");
}

// ---------------------------------------------------------------------------------------------
// verify --junit: the structure CI test reporters read, validated with xmllint against
// tests/data/junit.xsd (the required elements and attributes of Jenkins' junit-10.xsd).

TEST_F(Hardening, JunitReportOneCasePerCertificateOneFailurePerCheck) {
  ASSERT_EQ(synth(bundled("default.json"), "good.json"), 0);
  json bad = read("good.json");
  bad["t"] = -1e9;
  bad["gains"]["L1"][0][0] = 5.0;
  write("bad <&\">.json", bad);
  write_text("broken.json", "{");
  const std::string report = path("report.xml");
  // A file name that is not UTF-8 (byte 0xff) and does not exist: an <error>, the byte
  // replaced so that the report stays well-formed XML.
  const CliRun r = run("verify -q --no-replay --junit " + report + " " + path("good.json") + " '" +
                       path("bad <&\">.json") + "' " + path("broken.json") + " " +
                       path("missing\xff.json"));
  EXPECT_EQ(r.code, 2) << r.err;
  const std::string xml = slurp(report);
  ASSERT_FALSE(xml.empty());
  EXPECT_NE(xml.find("<testsuites name=\"helisynth verify\" tests=\"4\" failures=\"1\" "
                     "errors=\"2\">"),
            std::string::npos)
      << xml;
  EXPECT_NE(xml.find("<testcase classname=\"helisynth.verify\" name=\"" + path("good.json") +
                     "\"/>"),
            std::string::npos)
      << xml;
  EXPECT_NE(xml.find("name=\"" + path("bad &lt;&amp;&quot;&gt;.json") + "\">"), std::string::npos)
      << xml;
  // Two failed checks (t and gains), each its own <failure>.
  std::size_t failures = 0;
  for (std::size_t at = xml.find("<failure "); at != std::string::npos;
       at = xml.find("<failure ", at + 1))
    ++failures;
  EXPECT_EQ(failures, 2u) << xml;
  EXPECT_NE(xml.find("<failure type=\"t\" message=\"t: t = -1.000000e+09 is below"),
            std::string::npos)
      << xml;
  EXPECT_NE(xml.find("<failure type=\"gains\" message=\"gains: relative error"), std::string::npos)
      << xml;
  EXPECT_NE(xml.find("<error type=\"unreadable\" message=\"" + path("broken.json") +
                     ": malformed JSON at byte 2"),
            std::string::npos)
      << xml;
  EXPECT_NE(xml.find("name=\"" + path("missing?.json") + "\">\n      <error type=\"unreadable\" "
                     "message=\"cannot read " + path("missing?.json") + ": No such file"),
            std::string::npos)
      << xml;
  if (std::system("command -v xmllint >/dev/null 2>&1") == 0) {
    const std::string check = "xmllint --noout --schema '" + std::string(HELISYNTH_SOURCE_DIR) +
                              "/tests/data/junit.xsd' '" + report + "' >'" + path("xmllint") +
                              "' 2>&1";
    EXPECT_EQ(std::system(check.c_str()), 0) << slurp(path("xmllint"));
  } else {
    GTEST_SKIP() << "xmllint (libxml2-utils) not installed: schema validation skipped";
  }
}


// ---------------------------------------------------------------------------------------------
// Issue 19 item 1: one output policy for every writer (src/temp_file_guard.hpp). What is at
// the path decides: a regular file or a new path is written atomically, a symbolic link
// through to its target (the link kept), a character device or FIFO is streamed to and stays
// what it was, anything else is exit 2. The devices are made in the test's folder (mknod as
// root): the machine's own /dev/null is never an output here.

struct Writer {
  std::string name;
  std::string args;  // OUT stands for the output path
};

class Outputs : public Hardening {
 protected:
  void SetUp() override {
    Hardening::SetUp();
    write("p.json", bundled("default.json"));
    json shortrun = bundled("default.json");
    shortrun["scenario"]["horizon"] = 0.5;
    write("short.json", shortrun);
    ASSERT_EQ(run("synth -q --no-replay " + path("p.json") + " -o " + path("c.json")).code, 0);
    ASSERT_EQ(run("sweep " + path("p.json") + " --vary lmi.M2=0.01,0.02 -j 1 -o " + path("s.jsonl")).code, 0);
    ASSERT_EQ(run("export " + path("p.json") + " -o " + path("reference.dat-s")).code, 0);
    ASSERT_EQ(fs::create_directory(path("sub")), true);
  }

  // Every writer of the tool, each with a small input made in SetUp.
  std::vector<Writer> writers() const {
    return {{"synth", "synth -q --no-replay " + path("p.json") + " -o OUT"},
            {"verify --junit", "verify -q --no-replay " + path("c.json") + " --junit OUT"},
            {"simulate --csv", "simulate " + path("short.json") + " --cert " + path("c.json") + " --csv OUT"},
            {"export", "export " + path("p.json") + " -o OUT"},
            {"sweep", "sweep " + path("p.json") + " --vary lmi.M2=0.01,0.02 -j 1 -o OUT"},
            {"merge", "merge " + path("s.jsonl") + " -o OUT"},
            {"tune", "tune -q " + path("short.json") +
                         " --params controller.k1 --bounds 1:2 --max-evals 2 -o OUT --cert " + path("tuned.cert.json")}};
  }

  static std::string with_output(std::string args, const std::string& out) {
    args.replace(args.find("OUT"), 3, "'" + out + "'");
    return args;
  }

  // Runs `args` with a reader on the FIFO `fifo` copying what it gets to `got` (timeout: a
  // writer that never opens the FIFO cannot hang the test).
  CliRun run_with_fifo_reader(const std::string& args, const std::string& fifo, const std::string& got) const {
    // The reader's own messages go to /dev/null: stdout and stderr are the binary's.
    return test::run_shell("{ timeout 60 cat '" + fifo + "' >'" + got + "' 2>/dev/null & r=$!; " + HELISYNTH_BINARY +
                               " " + args + "; c=$?; wait $r; exit $c; }",
                           path("stdout"), path("stderr"));
  }

  // The folder's entries whose names start with ".helisynth-" (temporary files left behind).
  static std::vector<std::string> temporaries(const std::string& folder) {
    std::vector<std::string> out;
    for (const auto& e : fs::directory_iterator(folder)) {
      const std::string name = e.path().filename().string();
      if (name.rfind(".helisynth-", 0) == 0) out.push_back(name);
    }
    return out;
  }
};

struct stat lstat_of(const std::string& p) {
  struct stat st {};
  EXPECT_EQ(::lstat(p.c_str(), &st), 0) << p;
  return st;
}

TEST_F(Outputs, CharacterDeviceIsStreamedToAndStaysADevice) {
  const std::string dev = path("null");
  if (::mknod(dev.c_str(), S_IFCHR | 0666, makedev(1, 3)) != 0) {
    GTEST_SKIP() << "mknod of a character device failed (not root?): " << std::strerror(errno);
  }
  for (const Writer& w : writers()) {
    const CliRun r = run(with_output(w.args, dev));
    EXPECT_EQ(r.code, 0) << w.name << ": " << r.err;
    const struct stat st = lstat_of(dev);
    EXPECT_TRUE(S_ISCHR(st.st_mode)) << w.name << ": the device was replaced";
    EXPECT_EQ(st.st_rdev, makedev(1, 3)) << w.name;
    EXPECT_EQ(temporaries(dir_), std::vector<std::string>{}) << w.name;
  }
}

TEST_F(Outputs, FifoIsStreamedToAndStaysAFifo) {
  const std::string fifo = path("fifo");
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  for (const Writer& w : writers()) {
    const std::string got = path("got");
    const CliRun r = run_with_fifo_reader(with_output(w.args, fifo), fifo, got);
    EXPECT_EQ(r.code, 0) << w.name << ": " << r.err;
    EXPECT_TRUE(S_ISFIFO(lstat_of(fifo).st_mode)) << w.name << ": the FIFO was replaced";
    const std::string text = slurp(got);
    EXPECT_FALSE(text.empty()) << w.name;
    EXPECT_EQ(text.back(), '\n') << w.name;
    EXPECT_EQ(temporaries(dir_), std::vector<std::string>{}) << w.name;
    if (w.name == "export") {
      // The same bytes as the export to a regular file (a deterministic writer).
      EXPECT_EQ(text, slurp(path("reference.dat-s")));
    } else if (w.name == "synth") {
      EXPECT_EQ(json::parse(text).at("status"), "feasible");
    } else if (w.name == "verify --junit") {
      EXPECT_EQ(text.rfind("<?xml", 0), 0u) << text;
    } else if (w.name == "simulate --csv") {
      EXPECT_EQ(text.rfind("t,h,phi,theta,psi,", 0), 0u) << text.substr(0, 80);
    }
  }
}

// A relative link to an existing file in another folder: the file there gets the new content
// (written atomically in its folder), the link stays a link with the same target.
TEST_F(Outputs, SymlinkIsWrittenThroughAndKept) {
  const std::string link = path("link");
  const std::string real = path("sub/real");
  ASSERT_EQ(::symlink("sub/real", link.c_str()), 0);
  for (const Writer& w : writers()) {
    write_text("sub/real", "old\n");
    const CliRun r = run(with_output(w.args, link));
    EXPECT_EQ(r.code, 0) << w.name << ": " << r.err;
    ASSERT_TRUE(S_ISLNK(lstat_of(link).st_mode)) << w.name << ": the link was replaced";
    EXPECT_EQ(fs::read_symlink(link).string(), "sub/real") << w.name;
    EXPECT_TRUE(S_ISREG(lstat_of(real).st_mode)) << w.name;
    const std::string text = slurp(real);
    EXPECT_NE(text, "old\n") << w.name;
    EXPECT_GT(text.size(), 20u) << w.name;
    EXPECT_EQ(temporaries(dir_), std::vector<std::string>{}) << w.name;
    EXPECT_EQ(temporaries(path("sub")), std::vector<std::string>{}) << w.name;
  }
  // A dangling link: its target is created, the link kept.
  ASSERT_EQ(::symlink("sub/new.json", path("dangling").c_str()), 0);
  EXPECT_EQ(run("export " + path("p.json") + " -o " + path("dangling")).code, 0);
  EXPECT_TRUE(S_ISLNK(lstat_of(path("dangling")).st_mode));
  EXPECT_EQ(slurp(path("sub/new.json")), slurp(path("reference.dat-s")));
}

// /dev/stdout is a link into /proc whose target has no name to rename over: written in place
// when the shell redirected stdout to a file, streamed when it is a pipe; the same bytes as
// the export to a regular file either way.
TEST_F(Outputs, DevStdoutOfARedirectionAndOfAPipe) {
  const CliRun r = run("export " + path("p.json") + " -o /dev/stdout");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out, slurp(path("reference.dat-s")));
  const std::string cmd = std::string(HELISYNTH_BINARY) + " export '" + path("p.json") + "' -o /dev/stdout | cat >'" +
                          path("piped") + "'";
  EXPECT_EQ(std::system(cmd.c_str()), 0);
  EXPECT_EQ(slurp(path("piped")), slurp(path("reference.dat-s")));
}

// A regular file is replaced by rename (a new inode: a reader of the old one never sees a
// partial file) and keeps its mode.
TEST_F(Outputs, RegularFileReplacedAtomicallyKeepingItsMode) {
  const std::string out = path("out.dat-s");
  write_text("out.dat-s", "old\n");
  ASSERT_EQ(::chmod(out.c_str(), 0640), 0);
  const ino_t before = lstat_of(out).st_ino;
  ASSERT_EQ(run("export " + path("p.json") + " -o " + out).code, 0);
  const struct stat st = lstat_of(out);
  EXPECT_NE(st.st_ino, before);
  EXPECT_EQ(st.st_mode & 0777, 0640u);
  EXPECT_EQ(slurp(out), slurp(path("reference.dat-s")));
}

// A directory, a block device and a socket are refused with exit 2 and left as they were;
// every writer names the path.
TEST_F(Outputs, DirectoryBlockDeviceAndSocketRefused) {
  struct Target {
    std::string name, what;
  };
  std::vector<Target> targets = {{"adir", "is a directory"}};
  ASSERT_TRUE(fs::create_directory(path("adir")));
  // Block major 240 is reserved for local use: no driver, so nothing behind it either way.
  if (::mknod(path("blk").c_str(), S_IFBLK | 0600, makedev(240, 0)) == 0) targets.push_back({"blk", "is a block device"});
  const int sock = ::socket(AF_UNIX, SOCK_STREAM, 0);
  ASSERT_GE(sock, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  const std::string sock_path = path("sock");
  if (sock_path.size() < sizeof addr.sun_path) {
    std::strcpy(addr.sun_path, sock_path.c_str());
    if (::bind(sock, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0) targets.push_back({"sock", "is a socket"});
  }
  ::close(sock);
  EXPECT_EQ(targets.size(), 3u) << "mknod or bind failed: fewer targets tested";
  for (const Target& t : targets) {
    const mode_t type = lstat_of(path(t.name)).st_mode & S_IFMT;
    for (const Writer& w : writers()) {
      const CliRun r = run(with_output(w.args, path(t.name)));
      EXPECT_EQ(r.code, 2) << w.name << " " << t.name << ": " << r.err;
      EXPECT_EQ(r.err, "helisynth: error: cannot write " + path(t.name) + ": " + t.what +
                           "; an output must be a regular file, a new path, a character device or a FIFO\n")
          << w.name;
      EXPECT_EQ(lstat_of(path(t.name)).st_mode & S_IFMT, type) << w.name << " " << t.name;
    }
  }
  EXPECT_TRUE(fs::is_empty(path("adir")));
}

// An output that is one of the command's inputs (the same inode, also through a symbolic or
// hard link) or another of its outputs: exit 2 before anything is written, the input intact.
TEST_F(Outputs, OutputThatIsAnInputRefused) {
  const std::string cert = path("c.json");
  const std::string problem = path("p.json");
  const std::string cert_text = slurp(cert);
  const std::string problem_text = slurp(problem);
  ASSERT_EQ(::symlink("p.json", path("p.link").c_str()), 0);
  ASSERT_EQ(::link(problem.c_str(), path("p.hard").c_str()), 0);
  const std::string tail = ": an output may not replace one of the command's inputs\n";
  struct Case {
    std::string args, err;
  };
  const std::vector<Case> cases = {
      {"verify " + cert + " --junit " + cert,
       "--junit " + cert + " is the same file as certificate " + cert + tail},
      {"synth " + problem + " -o " + problem, "-o " + problem + " is the same file as problem " + problem + tail},
      {"synth " + problem + " -o " + path("p.link"),
       "-o " + path("p.link") + " is the same file as problem " + problem + tail},
      {"synth " + problem + " -o " + path("p.hard"),
       "-o " + path("p.hard") + " is the same file as problem " + problem + tail},
      {"export " + problem + " -o " + problem, "-o " + problem + " is the same file as input " + problem + tail},
      {"simulate " + problem + " --cert " + cert + " --csv " + cert,
       "--csv " + cert + " is the same file as --cert " + cert + tail},
      {"sweep " + problem + " --vary lmi.M2=0.01 -o " + problem,
       "-o " + problem + " is the same file as problem " + problem + tail},
      {"merge " + path("s.jsonl") + " -o " + path("s.jsonl"),
       "-o " + path("s.jsonl") + " is the same file as shard " + path("s.jsonl") + tail},
  };
  const std::string sweep_text = slurp(path("s.jsonl"));
  for (const Case& c : cases) {
    const CliRun r = run(c.args);
    EXPECT_EQ(r.code, 2) << c.args;
    EXPECT_EQ(r.err, "helisynth: error: " + c.err) << c.args;
  }
  EXPECT_EQ(slurp(cert), cert_text);
  EXPECT_EQ(slurp(problem), problem_text);
  EXPECT_EQ(slurp(path("s.jsonl")), sweep_text);
  EXPECT_TRUE(S_ISLNK(lstat_of(path("p.link")).st_mode));

  // tune's two outputs, one file (a new path): refused, nothing written.
  const std::string x = path("x.json");
  CliRun r = run("tune -q " + problem + " --params controller.k1 --bounds 1:2 -o " + x + " --cert " + x);
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.err, "helisynth: error: --cert " + x + " is the same file as -o " + x +
                       ": two outputs may not be one file\n");
  EXPECT_FALSE(fs::exists(x));
  r = run("tune -q " + problem + " --params controller.k1 --bounds 1:2 -o " + problem);
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.err, "helisynth: error: -o " + problem + " is the same file as problem " + problem + tail);
  EXPECT_EQ(slurp(problem), problem_text);
}

}  // namespace
}  // namespace helisynth
