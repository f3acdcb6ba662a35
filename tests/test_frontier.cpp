// The feasibility frontier (frontier.hpp). The answers are derived here, not copied from a run:
// a closed-form frontier of an n = 1 problem with fixed eps, and the exact relation between
// the frontier in the body-rate box and the frontier in M2 (D(w) is linear in w).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <string>

#include <sys/wait.h>

#include "helisynth/error.hpp"
#include "helisynth/frontier.hpp"
#include "helisynth/lipschitz.hpp"
#include "helisynth/problem.hpp"
#include "helisynth/problem_edit.hpp"

using namespace helisynth;
using nlohmann::json;

namespace {

std::string path(const std::string& rel) { return std::string(HELISYNTH_SOURCE_DIR) + "/" + rel; }

// Observer-only problem with fixed eps = (8, 8, 10, 64, 1, 4), M1 = 0, M2 = m2.
//
// Closed form. Take the Schur complement of M with respect to its diagonal blocks 3..10
// (all -eps_j I < 0). For n = 1 (t* does not depend on n: README, isotropy), with
// c = eps3 + eps4:
//   S11 = -2x + c M1 + gamma + x^2/eps5 + p2^2/eps6 + y^2/eps6 + p2^2/eps3
//   S22 = 2 p2 + c M2 + gamma + p2^2/eps5 + p3^2/eps4 + 1/eps1 + 1/eps2
//   S12 = p1 - y
// Necessary: S22 < 0, and 2 p2 + p2^2/eps5 >= -eps5, p3 > eps6, gamma > 0 give
//   M2 < M2* = (eps5 - eps6^2/eps4 - 1/eps1 - 1/eps2) / c = (1 - 1/4 - 1/8 - 1/8) / 74 = 1/148.
// Sufficient for every M2 < M2*: x = eps5, p2 = -eps5, p3 = eps6 + d, p1 = y = eps5 + d,
// gamma = d with d > 0 small: S12 = 0, S22 = 74 M2 - 1/2 + O(d) < 0,
// S11 = -eps5 + eps5^2/eps3 + 2 eps5^2/eps6 + O(d) = -0.4 + O(d) < 0, and the side conditions
// p1 > eps5, p3 > eps6, p1 p3 > p2^2 = 1, gamma > 0 hold strictly. So the frontier along the
// ray M2 = s m2 is exactly s* = M2* / m2.
json closed_form_problem(double m2, int n) {
  return json{{"name", "closed-form frontier"},
              {"airframe", {{"mass", 1}, {"inertia", {1, 1, 1}}}},
              {"lmi", {{"M1", 0.0}, {"M2", m2}, {"epsilon", {8, 8, 10, 64, 1, 4}}, {"channels", n}}}};
}
constexpr double kM2Star = 1.0 / 148.0;

}  // namespace

TEST(Frontier, ClosedFormN1) {
  const double m2 = 0.005;
  const double s_star = kM2Star / m2;
  FrontierSettings settings;
  settings.tol = 1e-5;
  const FrontierResult r = find_frontier(closed_form_problem(m2, 1), {"lmi.M2"}, settings);
  EXPECT_TRUE(r.monotone);
  ASSERT_EQ(r.sign_changes.size(), 1u);
  EXPECT_LE(r.scale_lo, s_star);  // proven feasible: strictly below the frontier
  EXPECT_GE(r.scale_hi, s_star * (1 - 1e-7));  // not feasible (or |t*| inside the gap)
  EXPECT_LE(r.scale_hi - r.scale_lo, settings.tol * r.scale_hi);
  EXPECT_LT(r.t_lo, 0.0);
  EXPECT_GE(r.t_hi, -1e-7);
  EXPECT_DOUBLE_EQ(r.values["lmi.M2"].get<double>(), r.scale_lo * m2);
  EXPECT_EQ(r.solves, static_cast<int>(r.probes.size()));
}

TEST(Frontier, ClosedFormDoesNotDependOnN) {
  const double m2 = 0.004;
  const FrontierResult r = find_frontier(closed_form_problem(m2, 4), {"lmi.M2"});
  EXPECT_LE(r.scale_lo, kM2Star / m2);
  EXPECT_GE(r.scale_hi, kM2Star / m2 * (1 - 1e-7));
}

// Along eps4 the same closed form gives an interval: with M2 = m fixed, (31) is strictly
// feasible iff 1 - 16/eps4 - 1/4 > m (10 + eps4), i.e. m eps4^2 + (10 m - 3/4) eps4 + 16 < 0
// (S11 does not involve eps4). For m = 0.005 the roots are (0.7 -+ sqrt(0.17)) / 0.01, so from
// eps4 = 64 the feasible factors are (28.77/64, 111.23/64): the frontier is the upper root,
// and a bracket whose lower end lies below the lower root does not bracket.
TEST(Frontier, ClosedFormIntervalAlongEps4) {
  const double m = 0.005;
  const double b = 10 * m - 0.75;
  const double root_lo = (-b - std::sqrt(b * b - 64 * m)) / (2 * m);
  const double root_hi = (-b + std::sqrt(b * b - 64 * m)) / (2 * m);
  const json doc = closed_form_problem(m, 1);
  FrontierSettings settings;
  settings.lo = 0.5;
  settings.hi = 4;
  settings.tol = 1e-5;
  const FrontierResult r = find_frontier(doc, {"lmi.epsilon.3"}, settings);
  EXPECT_LE(r.scale_lo, root_hi / 64);
  EXPECT_GE(r.scale_hi, root_hi / 64 * (1 - 1e-7));
  EXPECT_LE(r.scale_hi - r.scale_lo, settings.tol * r.scale_hi);
  EXPECT_DOUBLE_EQ(r.values["lmi.epsilon.3"].get<double>(), 64 * r.scale_lo);
  settings.lo = 0.9 * root_lo / 64;
  EXPECT_THROW(find_frontier(doc, {"lmi.epsilon.3"}, settings), InputError);
}

TEST(Frontier, ToleranceIsHonouredAndBoundsTheSolveCount) {
  for (double tol : {1e-1, 1e-2, 1e-3, 1e-4}) {
    FrontierSettings settings;
    settings.tol = tol;
    const FrontierResult r = find_frontier(closed_form_problem(0.005, 1), {"lmi.M2"}, settings);
    EXPECT_LE(r.scale_hi - r.scale_lo, tol * r.scale_hi) << tol;
    EXPECT_LE(r.scale_lo, kM2Star / 0.005) << tol;
    // The default grid has ratio 2, so the first bracket [g, 2g] has width g <= hi; bisection
    // halves it until it is below tol * hi >= tol * g: at most ceil(log2(1/tol)) solves.
    const int bisections = r.solves - settings.grid;
    EXPECT_GE(bisections, 0);
    EXPECT_LE(bisections, static_cast<int>(std::ceil(std::log2(1 / tol)))) << tol;
  }
}

// M2 from the airframe over the box s * rates is s^2 M2(rates) (D(w) linear in w, MODEL.md
// 4a), so the frontier in the box factor is the square root of the frontier in M2.
TEST(Frontier, RateBoxFrontierIsSqrtOfM2Frontier) {
  const json certified = load_problem_file(path("problems/certified.json")).document;
  FrontierSettings settings;
  settings.tol = 1e-4;
  const FrontierResult by_rates = find_frontier(certified, {"lmi.lipschitz.rates"}, settings);

  const Problem p = problem_from_json(certified);
  json by_m2_doc = certified;
  by_m2_doc["lmi"].erase("lipschitz");
  by_m2_doc["lmi"]["M1"] = 0.0;
  by_m2_doc["lmi"]["M2"] = lipschitz_M2(p.airframe, *p.lmi.rate_box).M2;
  const FrontierResult by_m2 = find_frontier(by_m2_doc, {"lmi.M2"}, settings);

  EXPECT_TRUE(by_rates.monotone);
  EXPECT_TRUE(by_m2.monotone);
  // [lo_r^2, hi_r^2] and [lo_M, hi_M] each contain the same s*^2 (up to the rounding of M2).
  const double slack = 1e-9;
  EXPECT_LE(by_rates.scale_lo * by_rates.scale_lo, by_m2.scale_hi * (1 + slack));
  EXPECT_LE(by_m2.scale_lo, by_rates.scale_hi * by_rates.scale_hi * (1 + slack));
  // And the reported box is the scaled one, element by element.
  for (int i = 0; i < 3; ++i) {
    EXPECT_DOUBLE_EQ(by_rates.values["lmi.lipschitz.rates"][i].get<double>(),
                     by_rates.scale_lo * (*p.lmi.rate_box)(i));
  }
  // M2 at the probes grows as s^2, to the rounding of the bound.
  for (const FrontierProbe& probe : by_rates.probes) {
    EXPECT_NEAR(probe.M2, probe.scale * probe.scale * by_m2_doc["lmi"]["M2"].get<double>(), 1e-12);
  }
}

TEST(Frontier, PaperDataWithFixedEpsIsInfeasibleEverywhere) {
  // eps all 1: (31) is infeasible for every M1, M2 >= 0 (scripts/reference_lmi.py: the S22
  // bound 1/eps1 + 1/eps2 + (eps3 + eps4) M2 + eps6^2/eps4 >= eps5), so no bracket brackets.
  const json paper = load_problem_file(path("problems/aerospace2023.json")).document;
  FrontierSettings settings;
  settings.lo = 0.0;
  settings.hi = 1.0;
  settings.grid = 2;
  try {
    find_frontier(paper, {"lmi.M1", "lmi.M2"}, settings);
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not strictly feasible at --lo = 0"), std::string::npos) << e.what();
  }
}

TEST(Frontier, BadKeysAndBracketsAreInputErrors) {
  const json doc = closed_form_problem(0.005, 1);
  try {
    find_frontier(doc, {"lmi.M3"});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.path(), "/lmi");
  }
  EXPECT_THROW(find_frontier(doc, {"name"}), InputError);              // not a number
  EXPECT_THROW(find_frontier(doc, {"airframe.inertia.3"}), InputError);  // past the end
  EXPECT_THROW(find_frontier(doc, {"lmi..M2"}), InputError);
  FrontierSettings feasible_at_hi;
  feasible_at_hi.hi = 1.3;  // below s* = 1.35
  EXPECT_THROW(find_frontier(doc, {"lmi.M2"}, feasible_at_hi), InputError);
  FrontierSettings reversed;
  reversed.lo = 2;
  reversed.hi = 1;
  EXPECT_THROW(find_frontier(doc, {"lmi.M2"}, reversed), InputError);
}

TEST(ProblemEdit, SetsAndScalesNumbersAndArrays) {
  json doc = load_problem_file(path("problems/certified.json")).document;
  EXPECT_EQ(numeric_key(doc, "lmi.lipschitz.rates.1").to_string(), "/lmi/lipschitz/rates/1");
  set_key(doc, "lmi.lipschitz.rates", 0.4);
  EXPECT_EQ(doc["lmi"]["lipschitz"]["rates"], json({0.4, 0.4, 0.4}));
  set_key(doc, "lmi.lipschitz.rates.2", 0.7);
  scale_key(doc, "lmi.lipschitz.rates", 0.5);
  EXPECT_EQ(doc["lmi"]["lipschitz"]["rates"], json({0.2, 0.2, 0.35}));
  scale_key(doc, "controller.k1", 3.0);
  EXPECT_EQ(doc["controller"]["k1"].get<double>(), 6.0);
  EXPECT_THROW(numeric_key(doc, "controller.kb1.01"), InputError);  // not a canonical index
  EXPECT_THROW(numeric_key(doc, "lmi.epsilon"), InputError);        // mixed numbers and objects
}

TEST(FrontierCli, JsonAndExitCodes) {
  const std::string file = testing::TempDir() + "frontier_closed_form.json";
  {
    FILE* f = std::fopen(file.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs(closed_form_problem(0.005, 1).dump().c_str(), f);
    std::fclose(f);
  }
  const std::string out = testing::TempDir() + "frontier_out.json";
  const std::string cmd = std::string(HELISYNTH_BINARY) + " frontier " + file + " --scale lmi.M2 --json > " + out;
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const json r = read_json_file(out);
  EXPECT_LE(r["scale"].get<double>(), kM2Star / 0.005);
  EXPECT_GE(r["scale_hi"].get<double>(), kM2Star / 0.005 * (1 - 1e-7));
  EXPECT_LT(r["t_lo"].get<double>(), 0);
  EXPECT_GT(r["solves"].get<int>(), 9);
  const std::string bad = std::string(HELISYNTH_BINARY) + " frontier " + file + " --scale lmi.M9 2> " + out;
  const int status = std::system(bad.c_str());
  EXPECT_EQ(WEXITSTATUS(status), 2);
}

TEST(FrontierCli, ATolBelowTheSpacingOfDoublesStopsAtOneUlpAndAHugeGridIsRefused) {
  const std::string file = testing::TempDir() + "frontier_ulp.json";
  {
    FILE* f = std::fopen(file.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs(closed_form_problem(0.005, 1).dump().c_str(), f);
    std::fclose(f);
  }
  const std::string out = testing::TempDir() + "frontier_ulp_out.json";
  const std::string cmd =
      std::string(HELISYNTH_BINARY) + " frontier " + file + " --scale lmi.M2 --tol 1e-17 --json > " + out;
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const json r = read_json_file(out);
  const double lo = r["scale"].get<double>();
  // No double lies between the ends: the tightest bracket there is.
  EXPECT_EQ(r["scale_hi"].get<double>(), std::nextafter(lo, std::numeric_limits<double>::infinity()));
  EXPECT_LE(lo, kM2Star / 0.005);
  EXPECT_GE(lo, kM2Star / 0.005 * (1 - 1e-7));
  // The grid's 9 solves and one per halving of the bracket: at most 64 halvings of a double.
  EXPECT_LT(r["solves"].get<int>(), 9 + 70);
  const std::string big =
      std::string(HELISYNTH_BINARY) + " frontier " + file + " --scale lmi.M2 --grid 100000000 2> " + out;
  EXPECT_EQ(WEXITSTATUS(std::system(big.c_str())), 2);
  std::ifstream err(out);
  std::string message;
  std::getline(err, message);
  EXPECT_NE(message.find("--max-points"), std::string::npos) << message;
}
