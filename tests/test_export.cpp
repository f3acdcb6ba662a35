// The SDPA export (helisynth export): the file, read back by a parser written here from the
// SDPA format description, must give the builder's LMI: for random (x, t),
// sum_i y_i G_i - G_0 equals t I - F_k(x) (relaxed), -F_k(x) (hard) and the radius block.
#include <gtest/gtest.h>

#include <cstdlib>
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

TEST(ExportSdpa, RadiusBlockCanBeLeftOut) {
  LmiParams params;
  const Lmi lmi = build_lmi(params);
  SdpaOptions o;
  o.radius_block = false;
  const SdpaProblem p = parse(to_sdpa(lmi, o));
  EXPECT_EQ(p.block_struct, (std::vector<int>{40, 8, 4, 4, -1}));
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

}  // namespace
}  // namespace helisynth
