// helisynth export. SDPA: the file, read back by a parser written here from the SDPA format
// description, must give the builder's LMI: for random (x, t), sum_i y_i G_i - G_0 equals
// t I - F_k(x) (relaxed), -F_k(x) (hard) and the radius block (written below R = 1e6 only).
// Gains (c, yaml, matlab): compiled with cc / parsed with PyYAML / parsed here, every number
// compared bit for bit with the certificate file as nlohmann reads it, the digest with sha256sum.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "helisynth/export.hpp"
#include "helisynth/lmi.hpp"
#include "helisynth/problem.hpp"

namespace helisynth {
namespace {

struct SdpaProblem {
  int m = 0;
  std::vector<int> block_struct;
  Eigen::VectorXd c;
  // entries[(matno, blkno)] = list of (i, j, v), 1-based, upper triangle
  std::map<std::pair<int, int>, std::vector<std::tuple<int, int, double>>> entries;
};

SdpaProblem parse(const std::string& text) {
  std::istringstream in(text);
  std::string line;
  std::vector<std::string> lines;
  while (std::getline(in, line))
    if (!line.empty() && line[0] != '"' && line[0] != '*') lines.push_back(line);
  SdpaProblem p;
  std::size_t l = 0;
  p.m = std::stoi(lines[l++]);
  const int nblock = std::stoi(lines[l++]);
  std::istringstream bs(lines[l++]);
  for (int b = 0; b < nblock; ++b) {
    int s = 0;
    bs >> s;
    p.block_struct.push_back(s);
  }
  std::istringstream cs(lines[l++]);
  p.c.resize(p.m);
  for (int i = 0; i < p.m; ++i) cs >> p.c[i];
  for (; l < lines.size(); ++l) {
    std::istringstream es(lines[l]);
    int mat = 0, blk = 0, i = 0, j = 0;
    double v = 0;
    es >> mat >> blk >> i >> j >> v;
    EXPECT_FALSE(es.fail()) << lines[l];
    EXPECT_LE(i, j) << "upper triangle only: " << lines[l];
    p.entries[{mat, blk}].emplace_back(i, j, v);
  }
  return p;
}

// sum_i y_i G_i - G_0 of SDPA block `blk` (1-based), dense.
Eigen::MatrixXd slack(const SdpaProblem& p, int blk, const Eigen::VectorXd& y) {
  const int s = std::abs(p.block_struct[static_cast<std::size_t>(blk - 1)]);
  Eigen::MatrixXd S = Eigen::MatrixXd::Zero(s, s);
  for (int mat = 0; mat <= p.m; ++mat) {
    auto it = p.entries.find({mat, blk});
    if (it == p.entries.end()) continue;
    const double w = mat == 0 ? -1.0 : y[mat - 1];
    for (const auto& [i, j, v] : it->second) {
      S(i - 1, j - 1) += w * v;
      if (i != j) S(j - 1, i - 1) += w * v;
    }
  }
  return S;
}

TEST(ExportSdpa, ReadBackGivesTheBuildersLmi) {
  LmiParams params;
  params.M1 = 0.2;
  params.M2 = 0.3;
  params.channels = 2;
  params.layout = LmiLayout::AsPrinted;  // the transposed (1,5) block must survive too
  params.radius = 50.0;
  params.epsilon[2].free = params.epsilon[5].free = true;
  params.epsilon[2].min = params.epsilon[5].min = 0.1;
  params.epsilon[2].max = params.epsilon[5].max = 10.0;
  const Lmi lmi = build_lmi(params);
  const SdpaProblem p = parse(to_sdpa(lmi));
  const int nx = lmi.variables.count;
  ASSERT_EQ(p.m, nx + 1);
  // M, P, P1-eps5, P3-eps6 (n = 2: all matrix blocks), the diagonal block of gamma and the
  // four eps bounds, and the radius block.
  ASSERT_EQ(p.block_struct, (std::vector<int>{20, 4, 2, 2, -5, nx + 1}));
  EXPECT_EQ(p.c, Eigen::VectorXd::Unit(nx + 1, nx));
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (int trial = 0; trial < 3; ++trial) {
    Eigen::VectorXd y(nx + 1);
    for (int i = 0; i <= nx; ++i) y[i] = u(gen);
    const Eigen::VectorXd x = y.head(nx);
    const double t = y[nx];
    int blk = 1;
    std::vector<double> diagonal;
    for (const auto& b : lmi.blocks) {
      Eigen::MatrixXd expected = -b.evaluate(x);
      if (b.relaxed) expected.diagonal().array() += t;
      if (b.size == 1) {
        diagonal.push_back(expected(0, 0));
        continue;
      }
      EXPECT_LT((slack(p, blk, y) - expected).cwiseAbs().maxCoeff(), 1e-14) << b.name;
      ++blk;
    }
    const Eigen::MatrixXd D = slack(p, blk++, y);
    ASSERT_EQ(D.rows(), static_cast<Eigen::Index>(diagonal.size()));
    for (std::size_t k = 0; k < diagonal.size(); ++k) EXPECT_NEAR(D(k, k), diagonal[k], 1e-14);
    EXPECT_EQ(D, Eigen::MatrixXd(D.diagonal().asDiagonal()));
    Eigen::MatrixXd arrow = params.radius * Eigen::MatrixXd::Identity(nx + 1, nx + 1);
    arrow.block(1, 0, nx, 1) = x;
    arrow.block(0, 1, 1, nx) = x.transpose();
    EXPECT_LT((slack(p, blk, y) - arrow).cwiseAbs().maxCoeff(), 1e-14);
  }
}

// R >= 1e6 (the bundled default 1e9): no radius block unless kept; below: written unless omitted.
TEST(ExportSdpa, RadiusBlockOnlyBelowOneMillionByDefault) {
  LmiParams params;  // radius 1e9, n = 4: M 40, P 8, P1-eps5 4, P3-eps6 4, gamma
  const Lmi lmi = build_lmi(params);
  const int m = lmi.variables.count + 1;
  const std::string text = to_sdpa(lmi);
  EXPECT_EQ(parse(text).block_struct, (std::vector<int>{40, 8, 4, 4, -1}));
  EXPECT_NE(text.find("* no radius block: lmi.radius = 1000000000 >= 1e6 is left out"), std::string::npos) << text;
  EXPECT_NE(text.find("CSDP's \"Dual objective value\""), std::string::npos);
  SdpaOptions keep;
  keep.radius = SdpaOptions::Radius::Keep;
  EXPECT_EQ(parse(to_sdpa(lmi, keep)).block_struct, (std::vector<int>{40, 8, 4, 4, -1, m}));
  params.radius = 999999.0;
  const Lmi small = build_lmi(params);
  EXPECT_EQ(parse(to_sdpa(small)).block_struct, (std::vector<int>{40, 8, 4, 4, -1, m}));
  SdpaOptions omit;
  omit.radius = SdpaOptions::Radius::Omit;
  EXPECT_EQ(parse(to_sdpa(small, omit)).block_struct, (std::vector<int>{40, 8, 4, 4, -1}));
}

int run(const std::string& args) {
  const std::string cmd = std::string(HELISYNTH_BINARY) + " " + args + " >/dev/null 2>&1";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// The subcommand writes exactly to_sdpa of the problem's LMI; bad input is exit 2 with no file.
TEST(ExportCli, WritesTheProblemsProgramAndNothingOnBadInput) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("helisynth-export-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string problem = std::string(HELISYNTH_SOURCE_DIR) + "/problems/aerospace2023.json";
  const fs::path out = dir / "paper.dat-s";
  ASSERT_EQ(run("export " + problem + " --format sdpa -o " + out.string()), 0);
  std::ifstream in(out);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text, to_sdpa(build_lmi(load_problem_file(problem).lmi)));
  const fs::path bad_out = dir / "bad.dat-s";
  const std::string bad = std::string(HELISYNTH_SOURCE_DIR) + "/tests/data/bad/airframe_mass_zero.json";
  EXPECT_EQ(run("export " + bad + " -o " + bad_out.string()), 2);
  EXPECT_EQ(run("export " + problem + " --format lp -o " + bad_out.string()), 2);
  EXPECT_FALSE(fs::exists(bad_out));
  fs::remove_all(dir);
}

// ------------------------------------------------------------------ gains (c, yaml, matlab)

using test::slurp;
using Outcome = test::CliRun;

// Runs a shell command, stdout and stderr to files in `dir`.
Outcome shell(const std::string& dir, const std::string& cmd) { return test::run_shell(cmd, dir + "/.stdout", dir + "/.stderr"); }

using nlohmann::json;
using Numbers = std::map<std::string, double>;

// Every number a gain file must carry, from the certificate document as nlohmann reads it (the
// file's own decimal text, not the exporter's structures), named "L1/0/1", "kb2/3", "mass" ...
Numbers expected_numbers(const json& cert) {
  Numbers n;
  n["t"] = cert.at("t").get<double>();
  for (const char* g : {"L1", "L2"}) {
    const json& M = cert.at("gains").at(g);
    for (std::size_t i = 0; i < M.size(); ++i)
      for (std::size_t j = 0; j < M[i].size(); ++j)
        n[std::string(g) + "/" + std::to_string(i) + "/" + std::to_string(j)] = M[i][j].get<double>();
  }
  n["eps1"] = cert.at("variables").at("epsilon").at(0).get<double>();
  n["eps2"] = cert.at("variables").at("epsilon").at(1).get<double>();
  const json& p = cert.at("problem");
  if (p.contains("controller")) {
    const json& c = p.at("controller");
    n["k1"] = c.at("k1").get<double>();
    n["k2"] = c.at("k2").get<double>();
    for (int i = 0; i < 4; ++i) {
      n["kb1/" + std::to_string(i)] = c.at("kb1").at(i).get<double>();
      n["kb2/" + std::to_string(i)] = c.at("kb2").at(i).get<double>();
    }
  }
  const json& a = p.at("airframe");
  n["mass"] = a.at("mass").get<double>();
  n["gravity"] = a.value("gravity", 9.81);  // the schema's default
  for (int i = 0; i < 3; ++i) n["inertia/" + std::to_string(i)] = a.at("inertia").at(i).get<double>();
  const json& lip = p.at("lmi").value("lipschitz", json::object());
  if (lip.contains("rates"))
    for (std::size_t i = 0; i < lip["rates"].size(); ++i) n["rate_box/" + std::to_string(i)] = lip["rates"][i].get<double>();
  if (lip.contains("attitude"))
    for (std::size_t i = 0; i < lip["attitude"].size(); ++i)
      n["attitude_box/" + std::to_string(i)] = lip["attitude"][i].get<double>();
  return n;
}

// CONTRACT.md: lmi.form, else "sound" with an attitude box, "paper" without.
std::string expected_form(const json& cert) {
  const json& lmi = cert.at("problem").at("lmi");
  if (lmi.contains("form")) return lmi["form"].get<std::string>();
  return lmi.contains("lipschitz") && lmi["lipschitz"].contains("attitude") ? "sound" : "paper";
}

// Bit for bit, sign of zero included; and the same set of names.
void expect_same_numbers(const Numbers& got, const Numbers& want, const std::string& what) {
  for (const auto& [name, v] : want) {
    const auto it = got.find(name);
    if (it == got.end()) {
      ADD_FAILURE() << what << ": " << name << " missing";
      continue;
    }
    EXPECT_EQ(std::memcmp(&it->second, &v, sizeof v), 0) << what << ": " << name << " = " << it->second << ", certificate " << v;
  }
  for (const auto& [name, v] : got)
    if (!want.count(name)) ADD_FAILURE() << what << ": unexpected " << name << " = " << v;
}

std::string sha256sum(const std::string& dir, const std::string& file) {
  const Outcome r = shell(dir, "sha256sum '" + file + "'");
  return r.out.substr(0, 64);
}

class GainExport : public ::testing::Test {
 public:
  static void SetUpTestSuite() {
    char tmpl[] = "/tmp/helisynth-gains-XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
    const std::string src = HELISYNTH_SOURCE_DIR;
    const Outcome a = shell(dir_, std::string(HELISYNTH_BINARY) + " synth -q " + src + "/problems/certified.json -o " + dir_ + "/feasible.json");
    ASSERT_EQ(a.code, 0) << a.err;
    const Outcome b = shell(dir_, std::string(HELISYNTH_BINARY) + " synth -q " + src + "/problems/aerospace2023.json -o " + dir_ + "/infeasible.json");
    ASSERT_EQ(b.code, 1) << b.err;
    // No controller, no rate box, gravity left to its default, every eps free (eps1, eps2 solved).
    std::ofstream(dir_ + "/bare.json") << R"({"name": "no controller", "airframe": {"mass": 3.2, "inertia": [0.04, 0.16, 0.17]},
      "lmi": {"M1": 0.01, "M2": 0.01, "epsilon": {"min": 0.01, "max": 1000}}})";
    const Outcome c = shell(dir_, std::string(HELISYNTH_BINARY) + " synth -q " + dir_ + "/bare.json -o " + dir_ + "/bare.cert.json");
    ASSERT_EQ(c.code, 0) << c.err;
  }
  static void TearDownTestSuite() { std::filesystem::remove_all(dir_); }

  static std::string path(const std::string& name) { return dir_ + "/" + name; }
  static Outcome helisynth(const std::string& args) { return shell(dir_, std::string(HELISYNTH_BINARY) + " " + args); }
  static json certificate(const std::string& name = "feasible.json") { return json::parse(slurp(path(name))); }

  static std::string dir_;
};
std::string GainExport::dir_;

// The C header of certificate `name`: compiled, run, every number compared.
void check_c_header(const std::string& name);

TEST_F(GainExport, CHeaderCompilesAndCarriesEveryNumberExactly) {
  check_c_header("feasible.json");
  check_c_header("bare.cert.json");  // HELISYNTH_GAINS_HAS_CONTROLLER 0, no box arrays
  // Hexadecimal literals, not decimals, carry the numbers.
  EXPECT_NE(slurp(path("gains.h")).find("static const double helisynth_L1[4][4] = {\n  {0x1."), std::string::npos);
  EXPECT_NE(slurp(path("gains.h")).find("#define HELISYNTH_GAINS_HAS_CONTROLLER 0"), std::string::npos);
}

void check_c_header(const std::string& name) {
  SCOPED_TRACE(name);
  const std::string dir_ = GainExport::path("");
  const auto path = [](const std::string& f) { return GainExport::path(f); };
  const Outcome e = GainExport::helisynth("export " + path(name) + " --format c -o " + path("gains.h"));
  ASSERT_EQ(e.code, 0) << e.err;
  // A program printing every number with %a, and a second unit that includes the header and
  // uses nothing of it: both under -std=c99 -Wall -Wextra -Werror -pedantic.
  std::ofstream(path("print.c")) << R"(#include <stdio.h>
#include "gains.h"
#include "support/cli.hpp"
#include "gains.h" /* the include guard */
static void p(const char* name, double v) { printf("%s %a\n", name, v); }
static void m(const char* name, const double* a, int n) {
  char b[64];
  int i;
  for (i = 0; i < n; ++i) { sprintf(b, "%s/%d/%d", name, i / HELISYNTH_GAINS_N, i % HELISYNTH_GAINS_N); p(b, a[i]); }
}
static void v(const char* name, const double* a, int n) {
  char b[64];
  int i;
  for (i = 0; i < n; ++i) { sprintf(b, "%s/%d", name, i); p(b, a[i]); }
}
int main(void) {
  p("t", helisynth_t);
  m("L1", &helisynth_L1[0][0], HELISYNTH_GAINS_N * HELISYNTH_GAINS_N);
  m("L2", &helisynth_L2[0][0], HELISYNTH_GAINS_N * HELISYNTH_GAINS_N);
  p("eps1", helisynth_eps1);
  p("eps2", helisynth_eps2);
#if HELISYNTH_GAINS_HAS_CONTROLLER
  p("k1", helisynth_k1);
  p("k2", helisynth_k2);
  v("kb1", helisynth_kb1, 4);
  v("kb2", helisynth_kb2, 4);
#endif
  p("mass", helisynth_mass);
  p("gravity", helisynth_gravity);
  v("inertia", helisynth_inertia, 3);
#if HELISYNTH_GAINS_HAS_RATE_BOX
  v("rate_box", helisynth_rate_box, 3);
#endif
#if HELISYNTH_GAINS_HAS_ATTITUDE_BOX
  v("attitude_box", helisynth_attitude_box, 2);
#endif
  printf("@problem_sha256 %s\n@certificate_sha256 %s\n@form %s\n@tool %s\n", HELISYNTH_GAINS_PROBLEM_SHA256,
         HELISYNTH_GAINS_CERTIFICATE_SHA256, HELISYNTH_GAINS_FORM, HELISYNTH_GAINS_TOOL_VERSION);
  return 0;
}
)";
  std::ofstream(path("unused.c")) << "#include \"gains.h\"\nint unused_gains(void);\nint unused_gains(void) { return 0; }\n";
  const std::string cc = "cc -std=c99 -Wall -Wextra -Werror -pedantic -I'" + dir_ + "' ";
  const Outcome c1 = shell(dir_, cc + "-c '" + path("unused.c") + "' -o '" + path("unused.o") + "'");
  ASSERT_EQ(c1.code, 0) << c1.err;
  const Outcome c2 = shell(dir_, cc + "'" + path("print.c") + "' -o '" + path("print") + "'");
  ASSERT_EQ(c2.code, 0) << c2.err << slurp(path("gains.h"));
  const Outcome r = shell(dir_, "'" + path("print") + "'");
  ASSERT_EQ(r.code, 0);
  Numbers got;
  std::map<std::string, std::string> strings;
  std::istringstream in(r.out);
  std::string key, value;
  while (in >> key >> value) {
    if (key[0] == '@') {
      strings[key.substr(1)] = value;
      continue;
    }
    char* end = nullptr;
    got[key] = std::strtod(value.c_str(), &end);  // %a text, read exactly
    EXPECT_EQ(*end, '\0') << value;
  }
  const json cert = GainExport::certificate(name);
  expect_same_numbers(got, expected_numbers(cert), "C header");
  EXPECT_EQ(strings["problem_sha256"], cert.at("problem_sha256").get<std::string>());
  EXPECT_EQ(strings["certificate_sha256"], sha256sum(dir_, path(name)));
  EXPECT_EQ(strings["form"], expected_form(cert));
  EXPECT_EQ(strings["tool"], HELISYNTH_VERSION);
}

void check_yaml(const std::string& name);

TEST_F(GainExport, YamlParsesWithPyYamlAndRoundTripsEveryNumber) {
  check_yaml("feasible.json");
  check_yaml("bare.cert.json");
}

void check_yaml(const std::string& name) {
  SCOPED_TRACE(name);
  const std::string dir_ = GainExport::path("");
  const auto path = [](const std::string& f) { return GainExport::path(f); };
  const Outcome e = GainExport::helisynth("export " + path(name) + " --format yaml -o " + path("gains.yaml"));
  ASSERT_EQ(e.code, 0) << e.err;
  // PyYAML's safe_load, then json.dumps (Python's float repr is the shortest round-trip text).
  const Outcome r = shell(dir_, "python3 -c 'import sys, json, yaml; print(json.dumps(yaml.safe_load(open(sys.argv[1]))))' '" +
                                path("gains.yaml") + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  const json y = json::parse(r.out);
  Numbers got;
  const auto num = [&](const std::string& name, const json& v) {
    EXPECT_TRUE(v.is_number_float()) << name << " is " << v.dump() << ": not a YAML float";
    if (v.is_number()) got[name] = v.get<double>();
  };
  const auto vec = [&](const std::string& name, const json& v) {
    for (std::size_t i = 0; i < v.size(); ++i) num(name + "/" + std::to_string(i), v[i]);
  };
  num("t", y.at("certificate").at("t"));
  for (const char* g : {"L1", "L2"})
    for (std::size_t i = 0; i < y.at(g).size(); ++i) vec(std::string(g) + "/" + std::to_string(i), y.at(g)[i]);
  num("eps1", y.at("eps1"));
  num("eps2", y.at("eps2"));
  const json cert = GainExport::certificate(name);
  const bool controller = cert.at("problem").contains("controller");
  EXPECT_EQ(y.at("controller").is_null(), !controller);
  if (controller) {
    num("k1", y.at("controller").at("k1"));
    num("k2", y.at("controller").at("k2"));
    vec("kb1", y.at("controller").at("kb1"));
    vec("kb2", y.at("controller").at("kb2"));
    EXPECT_EQ(y.at("controller").at("law"), cert.at("problem").at("controller").value("law", "blf"));
  }
  num("mass", y.at("airframe").at("mass"));
  num("gravity", y.at("airframe").at("gravity"));
  vec("inertia", y.at("airframe").at("inertia"));
  if (!y.at("certified_box").at("rates").is_null()) vec("rate_box", y["certified_box"]["rates"]);
  if (!y.at("certified_box").at("attitude").is_null()) vec("attitude_box", y["certified_box"]["attitude"]);
  expect_same_numbers(got, expected_numbers(cert), "YAML");
  EXPECT_EQ(y.at("certificate").at("problem_sha256"), cert.at("problem_sha256"));
  EXPECT_EQ(y.at("certificate").at("file_sha256"), sha256sum(dir_, path(name)));
  EXPECT_EQ(y.at("certificate").at("status"), "feasible");
  EXPECT_EQ(y.at("form"), expected_form(cert));
  EXPECT_EQ(y.at("tool_version"), HELISYNTH_VERSION);
}

// A parser for the .m file's plain assignments: name = number | 'text' | [a, b; c, d];
// with % comments.
std::map<std::string, std::vector<std::vector<double>>> parse_matlab(const std::string& text,
                                                                    std::map<std::string, std::string>& strings) {
  std::map<std::string, std::vector<std::vector<double>>> out;
  std::istringstream in(text);
  std::string line;
  const auto number = [](std::string t) {
    t.erase(0, t.find_first_not_of(' '));
    t.erase(t.find_last_not_of(' ') + 1);
    char* end = nullptr;
    const double v = std::strtod(t.c_str(), &end);
    EXPECT_TRUE(!t.empty() && *end == '\0') << "'" << t << "' is not a number";
    return v;
  };
  while (std::getline(in, line)) {
    bool quoted = false;
    std::size_t cut = line.size();
    for (std::size_t i = 0; i < line.size(); ++i) {
      if (line[i] == '\'') quoted = !quoted;
      if (line[i] == '%' && !quoted) {
        cut = i;
        break;
      }
    }
    line = line.substr(0, cut);
    if (line.find_first_not_of(' ') == std::string::npos) continue;
    const auto eq = line.find(" = ");
    const auto semi = line.rfind(';');
    EXPECT_NE(eq, std::string::npos) << line;
    EXPECT_NE(semi, std::string::npos) << "no ';' ending " << line;
    if (eq == std::string::npos || semi == std::string::npos) continue;
    const std::string name = line.substr(0, eq);
    const std::string value = line.substr(eq + 3, semi - eq - 3);
    if (value[0] == '\'') {
      strings[name] = value.substr(1, value.size() - 2);
    } else if (value[0] == '[') {
      std::vector<std::vector<double>> rows;
      const std::string body = value.substr(1, value.size() - 2);
      std::istringstream rs(body);
      std::string row;
      while (std::getline(rs, row, ';')) {
        std::vector<double> r;
        std::istringstream es(row);
        std::string entry;
        while (std::getline(es, entry, ',')) r.push_back(number(entry));
        rows.push_back(r);
      }
      out[name] = rows;
    } else {
      out[name] = {{number(value)}};
    }
  }
  return out;
}

void check_matlab(const std::string& name);

TEST_F(GainExport, MatlabIsPlainAssignmentsOfTheExactNumbers) {
  check_matlab("feasible.json");
  check_matlab("bare.cert.json");
}

void check_matlab(const std::string& name) {
  SCOPED_TRACE(name);
  const std::string dir_ = GainExport::path("");
  const auto path = [](const std::string& f) { return GainExport::path(f); };
  const Outcome e = GainExport::helisynth("export " + path(name) + " --format matlab -o " + path("gains.m"));
  ASSERT_EQ(e.code, 0) << e.err;
  std::map<std::string, std::string> strings;
  const auto m = parse_matlab(slurp(path("gains.m")), strings);
  Numbers got;
  for (const auto& [key, rows] : m) {
    if (key == "n" || key == "certificate_format_version") continue;  // integers, not certificate doubles
    const bool matrix = key == "L1" || key == "L2";
    const bool vector = rows.size() == 1 && rows[0].size() > 1;
    for (std::size_t i = 0; i < rows.size(); ++i)
      for (std::size_t j = 0; j < rows[i].size(); ++j)
        got[matrix   ? key + "/" + std::to_string(i) + "/" + std::to_string(j)
            : vector ? key + "/" + std::to_string(j)
                     : key] = rows[i][j];
  }
  const json cert = GainExport::certificate(name);
  expect_same_numbers(got, expected_numbers(cert), "MATLAB");
  EXPECT_EQ(m.at("n")[0][0], 4.0);
  EXPECT_EQ(strings["problem_sha256"], cert.at("problem_sha256").get<std::string>());
  EXPECT_EQ(strings["certificate_sha256"], sha256sum(dir_, path(name)));
  EXPECT_EQ(strings["form"], expected_form(cert));
}

// sdpa takes the certificate's embedded problem: the same file as from the problem itself.
TEST_F(GainExport, SdpaOfACertificateIsItsProblemsProgram) {
  const std::string problem = std::string(HELISYNTH_SOURCE_DIR) + "/problems/certified.json";
  ASSERT_EQ(helisynth("export " + problem + " --format sdpa -o " + path("p.dat-s")).code, 0);
  ASSERT_EQ(helisynth("export " + path("feasible.json") + " --format sdpa -o " + path("c.dat-s")).code, 0);
  EXPECT_EQ(slurp(path("p.dat-s")), slurp(path("c.dat-s")));
}

// Exit 2 with one line naming the problem, and no file: an infeasible or inaccurate
// certificate, a problem file where a certificate is needed, --radius with a gain format.
TEST_F(GainExport, RefusesWhatHasNoCertifiedGains) {
  json inaccurate = certificate();
  inaccurate["status"] = "inaccurate";
  std::ofstream(path("inaccurate.json")) << inaccurate.dump(2) << "\n";
  const std::string problem = std::string(HELISYNTH_SOURCE_DIR) + "/problems/certified.json";
  const struct {
    std::string args, says;
  } cases[] = {
      {"export " + path("infeasible.json") + " --format c", "the certificate is infeasible"},
      {"export " + path("inaccurate.json") + " --format yaml", "the certificate is inaccurate"},
      {"export " + problem + " --format matlab", "give a certificate"},
      {"export " + path("feasible.json") + " --format c --radius", "--format sdpa only"},
      {"export " + path("feasible.json") + " --format h", "h not in"},
  };
  for (const auto& c : cases) {
    const Outcome r = helisynth(c.args + " -o " + path("out.txt"));
    EXPECT_EQ(r.code, 2) << c.args;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << c.args << ": " << r.err;
    // CLI11's usage errors (every subcommand's) add "Run with --help for more information."
    if (c.says != "h not in") {
      EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    }
    EXPECT_FALSE(std::filesystem::exists(path("out.txt"))) << c.args;
  }
}

// Shortest round-trip decimals with a '.' (YAML 1.1 floats need one, and a signed exponent).
TEST(ShortestDecimal, ReadsBackExactlyAndIsAYamlFloat) {
  EXPECT_EQ(shortest_decimal(1.0), "1.0");
  EXPECT_EQ(shortest_decimal(0.1), "0.1");
  EXPECT_EQ(shortest_decimal(-2.5), "-2.5");
  EXPECT_EQ(shortest_decimal(1e-5), "1.0e-05");
  EXPECT_EQ(shortest_decimal(1.5e300), "1.5e+300");
  EXPECT_EQ(shortest_decimal(0.98891), "0.98891");
  EXPECT_EQ(shortest_decimal(-0.0), "-0.0");
  std::mt19937_64 gen(17);
  for (int k = 0; k < 20000; ++k) {
    std::uint64_t bits = gen();
    double v;
    std::memcpy(&v, &bits, sizeof v);
    if (!std::isfinite(v)) continue;
    const std::string s = shortest_decimal(v);
    const double back = std::strtod(s.c_str(), nullptr);
    ASSERT_EQ(std::memcmp(&back, &v, sizeof v), 0) << s;
    ASSERT_NE(s.find('.'), std::string::npos) << s;
  }
}

}  // namespace
}  // namespace helisynth
