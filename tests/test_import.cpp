// helisynth import: another SDP solver's point for the exported program back as a certificate,
// end to end with the real csdp (coinor-csdp) and sdpa binaries, then helisynth verify. The
// expected values are the solvers' own files (read here by the test), sha256sum, the problem
// file's bounds and synth's dual bound on t*; the readers are checked on hand-written text.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "helisynth/export.hpp"
#include "helisynth/error.hpp"
#include "support/cli.hpp"

namespace helisynth {
namespace {

using nlohmann::json;

using helisynth::test::slurp;
using Outcome = helisynth::test::CliRun;

// Runs a shell command in `dir`, stdout and stderr to files there.
Outcome shell(const std::string& dir, const std::string& cmd) {
  return helisynth::test::run_shell("cd '" + dir + "' && " + cmd, dir + "/.stdout", dir + "/.stderr");
}

// Line 1 of CSDP's solution file: y = (x, t).
std::vector<double> csdp_y(const std::string& file) {
  std::istringstream in(slurp(file));
  std::string line;
  std::getline(in, line);
  std::istringstream ls(line);
  std::vector<double> y;
  double v = 0;
  while (ls >> v) y.push_back(v);
  return y;
}

class ImportCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    char tmpl[] = "/tmp/helisynth-import-XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
    // SDPA prints 4 digits by default; its own parameter file with %+.17e for xVec and yMat.
    std::ofstream(path("param.sdpa")) << slurp("/usr/share/sdpa/param.sdpa");
    ASSERT_EQ(shell(dir_, "sed -i -e 's/^%+8.3e\\( *char\\*  xPrint\\)/%+.17e\\1/' -e "
                          "'s/^%+8.3e\\( *char\\*  YPrint\\)/%+.17e\\1/' param.sdpa && grep -c '^%+.17e' param.sdpa")
                  .out,
              "2\n");
    for (const char* p : {"certified", "aerospace2023"}) {
      const std::string name = p;
      ASSERT_EQ(helisynth("export -q " + problem(name) + " --format sdpa -o " + name + ".dat-s").code, 0);
      ASSERT_EQ(helisynth("export -q --radius " + problem(name) + " --format sdpa -o " + name + "-r.dat-s").code, 0);
      // CSDP's exit code 0 is "Success: SDP solved".
      ASSERT_EQ(shell(dir_, "csdp " + name + ".dat-s " + name + ".sol").code, 0) << name;
      ASSERT_EQ(shell(dir_, "csdp " + name + "-r.dat-s " + name + "-r.sol").code, 0) << name;
      ASSERT_EQ(shell(dir_, "sdpa -ds " + name + ".dat-s -o " + name + ".out -p param.sdpa -numThreads 1").code, 0);
      ASSERT_EQ(shell(dir_, "sdpa -ds " + name + ".dat-s -o " + name + "-4digits.out -numThreads 1").code, 0);
    }
    ASSERT_EQ(helisynth("synth -q " + problem("certified") + " -o synth.json").code, 0);
  }
  static void TearDownTestSuite() { std::filesystem::remove_all(dir_); }

  static std::string path(const std::string& name) { return dir_ + "/" + name; }
  static std::string problem(const std::string& name) {
    return std::string(HELISYNTH_SOURCE_DIR) + "/problems/" + name + ".json";
  }
  static Outcome helisynth(const std::string& args) { return shell(dir_, std::string(HELISYNTH_BINARY) + " " + args); }
  static std::string sha256sum(const std::string& file) { return shell(dir_, "sha256sum " + file).out.substr(0, 64); }
  // import, then verify: the two exit codes and the certificate.
  static std::pair<int, int> import_verify(const std::string& name, const std::string& solution, const std::string& from,
                                           const std::string& cert, json* out = nullptr) {
    const Outcome i = helisynth("import " + problem(name) + " " + solution + " --from " + from + " -o " + cert);
    const Outcome v = helisynth("verify " + cert);
    if (out && std::filesystem::exists(path(cert))) *out = json::parse(slurp(path(cert)));
    return {i.code, v.code};
  }

  static std::string dir_;
};
std::string ImportCli::dir_;

// The export's variable order (export.hpp / the file's comment): P1 upper triangle row by row
// (10 entries for n = 4), P2 row-major (16), P3 (10), X (16), Y (16), gamma, the free eps
// (eps3..eps6 in problems/certified.json), then t: y_1..y_74.
TEST_F(ImportCli, CsdpPointOfTheCertifiedProblemVerifies) {
  json cert;
  EXPECT_EQ(import_verify("certified", "certified.sol", "csdp", "c.json", &cert), std::make_pair(0, 0));
  const std::vector<double> y = csdp_y(path("certified.sol"));
  ASSERT_EQ(y.size(), 74u);
  EXPECT_EQ(cert.at("status"), "feasible");
  EXPECT_EQ(cert.at("solver").at("name"), "external");
  EXPECT_EQ(cert.at("solver").at("file_sha256"), sha256sum("certified.sol"));
  const json& P1 = cert.at("variables").at("P1");
  int k = 0;
  for (int i = 0; i < 4; ++i)
    for (int j = i; j < 4; ++j, ++k) {
      EXPECT_EQ(P1[i][j].get<double>(), y[k]) << i << "," << j;
      EXPECT_EQ(P1[j][i].get<double>(), y[k]);
    }
  const json& Y = cert.at("variables").at("Y");
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) EXPECT_EQ(Y[i][j].get<double>(), y[52 + 4 * i + j]);
  EXPECT_EQ(cert.at("variables").at("gamma").get<double>(), y[68]);
  // eps3..eps6 are free in [0.01, 1000] (the problem file): the point's values, put on the
  // bound where the solver's tolerance left them outside it.
  for (int e = 0; e < 4; ++e)
    EXPECT_EQ(cert.at("variables").at("epsilon").at(2 + e).get<double>(), std::min(std::max(y[69 + e], 0.01), 1000.0));
  // t is recomputed at x: a feasible point's t is at least t* >= synth's dual bound, and CSDP
  // (gap 1e-7 here) agrees with it.
  const double t = cert.at("t").get<double>();
  const json synth = json::parse(slurp(path("synth.json")));
  EXPECT_GE(t, synth.at("t_lower").get<double>());
  EXPECT_NEAR(t, y[73], 1e-6);
  EXPECT_TRUE(cert.at("gains").is_object());
  EXPECT_TRUE(cert.at("replay").is_object());  // the problem has a scenario: replayed like synth
  // A certificate as PROBLEM stands for its embedded problem.
  ASSERT_EQ(helisynth("import synth.json certified.sol --from csdp -o via-cert.json").code, 0);
  const json via = json::parse(slurp(path("via-cert.json")));
  EXPECT_EQ(via.at("problem_sha256"), cert.at("problem_sha256"));
  EXPECT_EQ(via.at("variables"), cert.at("variables"));
}

// The point CSDP returns with the radius block kept (R = 1e9) has its y_t far from the point's
// own t (the misleading "Success" of issue 17): the certificate records the recomputed t.
TEST_F(ImportCli, RadiusBlockKeptStillGivesAVerifiedPoint) {
  json cert;
  EXPECT_EQ(import_verify("certified", "certified-r.sol", "csdp", "r.json", &cert), std::make_pair(0, 0));
  EXPECT_EQ(cert.at("status"), "feasible");
  const json synth = json::parse(slurp(path("synth.json")));
  EXPECT_GE(cert.at("t").get<double>(), synth.at("t_lower").get<double>());
  EXPECT_NE(slurp(path("certified-r.dat-s")).find("* radius block [[R, x'], [x, R I]] >= 0"), std::string::npos);
}

// problems/aerospace2023.json (the paper's M1 = 0.2, M2 = 0.3) is infeasible: CSDP's X matrices
// are the dual point, which verify proves, with and without the radius block.
TEST_F(ImportCli, CsdpDualOfTheInfeasiblePaperProblemVerifies) {
  for (const char* sol : {"aerospace2023.sol", "aerospace2023-r.sol"}) {
    json cert;
    EXPECT_EQ(import_verify("aerospace2023", sol, "csdp", "a.json", &cert), std::make_pair(0, 0)) << sol;
    EXPECT_EQ(cert.at("status"), "infeasible") << sol;
    EXPECT_TRUE(cert.at("gains").is_null());
    EXPECT_GT(cert.at("t").get<double>(), 0.0);
  }
}

TEST_F(ImportCli, SdpaOutputAtFullPrecisionVerifies) {
  json cert;
  EXPECT_EQ(import_verify("certified", "certified.out", "sdpa", "s.json", &cert), std::make_pair(0, 0));
  EXPECT_EQ(cert.at("status"), "feasible");
  EXPECT_EQ(cert.at("solver").at("file_sha256"), sha256sum("certified.out"));
  EXPECT_EQ(import_verify("aerospace2023", "aerospace2023.out", "sdpa", "sa.json", &cert), std::make_pair(0, 0));
  EXPECT_EQ(cert.at("status"), "infeasible");
}

// SDPA's default 4 printed digits: the rounded dual matrix of the paper problem is no longer
// positive semidefinite, so the infeasible claim is written and verify rejects it.
TEST_F(ImportCli, SdpaDefaultDigitsDualIsRejected) {
  json cert;
  EXPECT_EQ(import_verify("aerospace2023", "aerospace2023-4digits.out", "sdpa", "s4.json", &cert), std::make_pair(0, 1));
  EXPECT_EQ(cert.at("status"), "infeasible");
}

// Edited solutions: P1[0,0] negated makes the point infeasible (block P), the import writes an
// "inaccurate" certificate (exit 3) and verify rejects it (exit 1); an edited t alone changes
// nothing (the solver's t is not used).
TEST_F(ImportCli, EditedSolutionIsRejectedAndTheSolversTIsNotTrusted) {
  const std::string text = slurp(path("certified.sol"));
  const std::size_t first = text.find(' ');
  std::ofstream(path("edited.sol")) << "-" << text;  // y_1 -> -y_1 (y_1 = P1[0,0] > 0)
  json cert;
  EXPECT_EQ(import_verify("certified", "edited.sol", "csdp", "e.json", &cert), std::make_pair(3, 1));
  EXPECT_EQ(cert.at("status"), "inaccurate");
  ASSERT_NE(first, std::string::npos);

  const std::size_t eol = text.find('\n');
  const std::size_t last = text.rfind(' ', eol - 2);  // CSDP ends line 1 with "value \n"
  std::ofstream(path("t.sol")) << text.substr(0, last + 1) << "-5.0 " << text.substr(eol);
  ASSERT_EQ(csdp_y(path("t.sol")).back(), -5.0);
  json base;
  ASSERT_EQ(import_verify("certified", "certified.sol", "csdp", "base.json", &base).first, 0);
  EXPECT_EQ(import_verify("certified", "t.sol", "csdp", "t.json", &cert), std::make_pair(0, 0));
  EXPECT_EQ(cert.at("t"), base.at("t"));
  EXPECT_EQ(cert.at("variables"), base.at("variables"));
}

// Exit 2, one line on stderr, no certificate.
TEST_F(ImportCli, BadInputsAreExit2WithOneLineAndNoFile) {
  const std::string text = slurp(path("certified.sol"));
  std::ofstream(path("truncated.sol")) << text.substr(0, text.size() / 2);
  std::ofstream(path("short-y.sol")) << text.substr(0, text.find(' ')) << "\n";
  std::string nan = text;
  nan.replace(0, nan.find(' '), "nan");
  std::ofstream(path("nan.sol")) << nan;
  std::ofstream(path("bad-entry.sol")) << text.substr(0, text.find('\n') + 1) << "1 1 1\n";
  std::ofstream(path("bad-block.sol")) << text.substr(0, text.find('\n') + 1) << "2 9 1 1 1.0\n";
  std::ofstream(path("lower.sol")) << text.substr(0, text.find('\n') + 1) << "2 1 2 1 1.0\n";
  const std::string sdpa = slurp(path("certified.out"));
  std::ofstream(path("truncated.out")) << sdpa.substr(0, sdpa.find("yMat =") + 200);
  const struct {
    std::string args, says;
  } cases[] = {
      {problem("certified") + " " + problem("certified") + " --from csdp", "line 1 has"},   // a JSON file
      {problem("certified") + " truncated.sol --from csdp", "truncated?"},
      {problem("certified") + " short-y.sol --from csdp", "line 1 has 1 values, the exported program has 74"},
      {problem("certified") + " aerospace2023.sol --from csdp", "line 1 has 70 values, the exported program has 74"},
      {problem("certified") + " nan.sol --from csdp", "is not a finite number"},
      {problem("certified") + " bad-entry.sol --from csdp", "expected 'matno blkno i j value'"},
      {problem("certified") + " bad-block.sol --from csdp", "block 9"},
      {problem("certified") + " lower.sol --from csdp", "outside the upper triangle"},
      {problem("certified") + " certified.sol --from sdpa", "no 'xVec =' section"},
      {problem("certified") + " truncated.out --from sdpa", "truncated?"},
      {problem("certified") + " aerospace2023.out --from sdpa", "xVec has 70 values"},
      {problem("certified") + " missing.sol --from csdp", "cannot read missing.sol"},
      {problem("certified") + " . --from csdp", "cannot read .: is a folder"},
      {"certified.sol certified.sol --from csdp", "malformed JSON"},
      {std::string(HELISYNTH_SOURCE_DIR) + "/tests/data/bad/airframe_mass_zero.json certified.sol --from csdp", "/airframe/mass"},
  };
  for (const auto& c : cases) {
    const Outcome r = helisynth("import " + c.args + " -o out.json");
    EXPECT_EQ(r.code, 2) << c.args << ": " << r.err;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << c.args << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(std::filesystem::exists(path("out.json"))) << c.args;
  }
  EXPECT_EQ(helisynth("import " + problem("certified") + " certified.sol --from mosek -o out.json").code, 2);
  EXPECT_FALSE(std::filesystem::exists(path("out.json")));
}

// The readers on hand-written files: two variables, a 2 x 2 block and a diagonal block of 2.
SdpaStructure tiny() {
  SdpaStructure s;
  s.variables = 2;
  SdpaBlock a;
  a.lmi_block = 0;
  a.size = 2;
  SdpaBlock d;
  d.members = {1, 2};
  d.size = -2;
  s.blocks = {a, d};
  return s;
}

TEST(ImportReaders, CsdpSolutionFile) {
  const ExternalSolution sol = read_csdp_solution(
      "1.5e+00 -2.25 \n1 1 1 1 3.0\n1 2 2 2 4.0\n2 1 1 2 5.0e-01\n2 1 2 2 0.125\n2 2 2 2 7.0\n", tiny(), "f");
  EXPECT_EQ(sol.y, Eigen::Vector2d(1.5, -2.25));
  ASSERT_EQ(sol.dual.size(), 2u);
  EXPECT_EQ(sol.dual[0], (Eigen::Matrix2d() << 0.0, 0.5, 0.5, 0.125).finished());
  EXPECT_EQ(sol.dual[1], (Eigen::Matrix2d() << 0.0, 0.0, 0.0, 7.0).finished());
  EXPECT_THROW(read_csdp_solution("1 2 3\n", tiny(), "f"), InputError);
  EXPECT_THROW(read_csdp_solution("1 2\n2 2 1 2 1.0\n", tiny(), "f"), InputError);  // off-diagonal in a diagonal block
  EXPECT_THROW(read_csdp_solution("1 2", tiny(), "f"), InputError);                 // no final newline
  // Without X entries there is no dual.
  EXPECT_TRUE(read_csdp_solution("1 2\n1 1 1 1 3.0\n", tiny(), "f").dual.empty());
}

TEST(ImportReaders, SdpaOutputFile) {
  const std::string out =
      "phase.value  = pdOPT\nobjValPrimal = -2.25\nobjValDual   = -2.5\n"
      "xVec = \n{+1.5e+00,-2.25e+00}\nxMat = \n{\n{ {+1.0,+0.0}, {+0.0,+1.0} }\n{+1.0,+2.0}\n}\n"
      "yMat = \n{\n{ {+0.0,+5.0e-01}, {+5.0e-01,+1.25e-01} }\n{+0.0,+7.0e+00}\n}\n    main loop time = 0.1\n";
  const ExternalSolution sol = read_sdpa_output(out, tiny(), "f");
  EXPECT_EQ(sol.y, Eigen::Vector2d(1.5, -2.25));
  ASSERT_EQ(sol.dual.size(), 2u);
  EXPECT_EQ(sol.dual[0], (Eigen::Matrix2d() << 0.0, 0.5, 0.5, 0.125).finished());
  EXPECT_EQ(sol.dual[1], (Eigen::Matrix2d() << 0.0, 0.0, 0.0, 7.0).finished());
  EXPECT_NE(sol.note.find("pdOPT"), std::string::npos);
  EXPECT_THROW(read_sdpa_output(out.substr(0, out.find("yMat")), tiny(), "f"), InputError);
  EXPECT_THROW(read_sdpa_output("xVec = \n{+1.5e+00}\nyMat = \n{}\n", tiny(), "f"), InputError);
}

}  // namespace
}  // namespace helisynth
