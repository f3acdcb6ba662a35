// The barrier solver against an independent implementation: scripts/reference_lmi.py builds
// LMI (31) from MODEL.md in Python and solves feasp's program with cvxopt's SDP solver; its
// t* values are stored in tests/data/reference_tstar.json (regenerate with
// `scripts/reference_lmi.py table`).
#include <gtest/gtest.h>

#include <fstream>

#include <nlohmann/json.hpp>

#include "helisynth/solve.hpp"

using namespace helisynth;

namespace {

nlohmann::json load_reference() {
  std::ifstream in(std::string(HELISYNTH_SOURCE_DIR) + "/tests/data/reference_tstar.json");
  return nlohmann::json::parse(in);
}

LmiParams params_of(const nlohmann::json& spec) {
  LmiParams p;
  p.M1 = spec.at("M1").get<double>();
  p.M2 = spec.at("M2").get<double>();
  p.channels = spec.at("n").get<int>();
  p.layout = spec.at("layout").get<std::string>() == "as-printed" ? LmiLayout::AsPrinted : LmiLayout::Corrected;
  for (std::size_t i = 0; i < 6; ++i) {
    const auto& e = spec.at("epsilon").at("eps" + std::to_string(i + 1));
    p.epsilon[i].free = e.at("free").get<bool>();
    if (p.epsilon[i].free) {
      p.epsilon[i].min = e.at("min").get<double>();
      p.epsilon[i].max = e.at("max").get<double>();
    } else {
      p.epsilon[i].value = e.at("value").get<double>();
    }
  }
  return p;
}

}  // namespace

TEST(ReferenceCvxopt, TStarAgreesOnEveryCase) {
  const nlohmann::json ref = load_reference();
  ASSERT_GE(ref.at("cases").size(), 10u);
  for (const auto& c : ref.at("cases")) {
    const std::string name = c.at("name").get<std::string>();
    const Lmi lmi = build_lmi(params_of(c.at("spec")));
    const SolveResult r = solve_lmi(lmi, Objective::Feasibility);
    const double t_ref = c.at("t_star").get<double>();
    // cvxopt's primal and dual agree to ~1e-9; our gap tolerance is 1e-8 * max(1, |t|).
    EXPECT_NEAR(r.t, t_ref, 1e-6 * std::max(1.0, std::abs(t_ref))) << name;
    EXPECT_EQ(r.status == SolveStatus::Feasible, c.at("feasible").get<bool>()) << name;
    EXPECT_NE(r.status, SolveStatus::Inaccurate) << name << ": " << r.info.message;
  }
}

// Inside the (M1, M2) frontier of the README's worked example the last centring used to sit at
// the rounding floor (gradient ~4e-5, Ipopt's line search cutting steps of ~1e-9 to 2e-3)
// until Ipopt's 200-iteration limit: 234 and 236 Newton iterations on these two cases, where
// the path needs ~42.
// The last centring is now capped like a loose one, and Newton directions below 1e-13
// relative count as rounding noise (Ipopt's tiny_step_tol). The Newton decrement decides
// (solve.cpp), and t* must still agree with cvxopt (the case above checks that).
TEST(ReferenceCvxopt, NearTheFrontierTheLastCentringDoesNotStall) {
  const nlohmann::json ref = load_reference();
  int cases = 0;
  for (const auto& c : ref.at("cases")) {
    const std::string name = c.at("name").get<std::string>();
    if (name.rfind("near_frontier_", 0) != 0) continue;
    ++cases;
    const SolveResult r = solve_lmi(build_lmi(params_of(c.at("spec"))), Objective::Feasibility);
    EXPECT_NEAR(r.t, c.at("t_star").get<double>(), 1e-6) << name;
    EXPECT_LE(r.info.newton_iterations, 100) << name;
    EXPECT_LT(r.info.newton_decrement, 0.5) << name;
  }
  EXPECT_EQ(cases, 2);
}
