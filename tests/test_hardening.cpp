// Hostile input and forged certificates (issue 9), end to end through the command line: every
// case asserts the exact exit code and the message. The hostile files are generated here
// (tests/hostile_inputs.hpp), never committed. What each forged certificate must trip is known
// in advance from how it was forged; the numbers it is compared with come from the honest
// certificate or from hand computation.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "helisynth/error.hpp"
#include "helisynth/json_io.hpp"
#include "helisynth/problem.hpp"
#include "hostile_inputs.hpp"
#include "temp_file_guard.hpp"

namespace helisynth {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

json bundled(const std::string& name) {
  return json::parse(slurp(std::string(HELISYNTH_SOURCE_DIR) + "/problems/" + name));
}

struct CliRun {
  int code = -1;
  std::string out, err;
};

class Hardening : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = ::testing::TempDir() + "helisynth_hardening_" + std::to_string(getpid()) + "_" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(dir_);
    ASSERT_TRUE(fs::create_directories(dir_));
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string path(const std::string& name) const { return dir_ + "/" + name; }
  void write(const std::string& name, const json& j) const {
    std::ofstream(path(name)) << j.dump(2) << "\n";
  }
  void write_text(const std::string& name, const std::string& text) const {
    std::ofstream(path(name), std::ios::binary) << text;
  }
  json read(const std::string& name) const { return json::parse(slurp(path(name))); }

  CliRun run(const std::string& args) const {
    CliRun r;
    const std::string cmd = std::string(HELISYNTH_BINARY) + " " + args + " >'" + path("stdout") +
                            "' 2>'" + path("stderr") + "'";
    const int status = std::system(cmd.c_str());
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = slurp(path("stdout"));
    r.err = slurp(path("stderr"));
    return r;
  }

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

  std::string dir_;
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

  // max-decay's optimality cannot be checked from one point: labelled, and t (phase 1's) is
  // then only required to be negative.
  cert = good;
  cert["objective"] = "max-decay";
  write("objective.json", cert);
  r = run("verify --no-replay " + path("objective.json"));
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(line_of(r.out, "  ok    objective").find("max-decay: optimality of gamma = 0.949756 "
                                                     "is not proven"),
            std::string::npos)
      << r.out;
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
// scenario, feasible and infeasible, verify.
TEST_F(Hardening, HonestCertificatesOfEveryObjectiveStillVerify) {
  const std::string dir = std::string(HELISYNTH_SOURCE_DIR) + "/problems/";
  for (const std::string objective : {"feasibility", "max-decay", "analytic-center"}) {
    const CliRun s = run("synth -q --objective " + objective + " " + dir + "default.json -o " +
                         path(objective + ".json"));
    ASSERT_EQ(s.code, 0) << objective << s.err;
    const CliRun v = run("verify --require-replay --problem " + dir + "default.json " +
                         path(objective + ".json"));
    EXPECT_EQ(v.code, 0) << objective << "\n" << v.out;
  }
  ASSERT_EQ(run("synth -q " + dir + "aerospace2023.json -o " + path("paper.json")).code, 1);
  EXPECT_EQ(run("verify --problem " + dir + "aerospace2023.json " + path("paper.json")).code, 0);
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
      started = started || e.path().filename().string().rfind("run.csv.tmp.", 0) == 0;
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

}  // namespace
}  // namespace helisynth
