// validate(SolverSettings): every range it states, checked through solve_lmi (which calls it
// first). Before it existed, mu_factor = 0 ran 214 Newton iterations to "inaccurate" and
// mu_factor = 1 reported "feasible" with "centring-step limit reached".
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>

#include "helisynth/error.hpp"
#include "helisynth/lmi.hpp"
#include "helisynth/problem.hpp"
#include "helisynth/solve.hpp"
#include "solver/newton_engine.hpp"

namespace {

using helisynth::InputError;
using helisynth::SolverSettings;

// The field named by the InputError that validate throws, or "" when it accepts.
std::string refused_field(const std::function<void(SolverSettings&)>& edit) {
  SolverSettings s;
  edit(s);
  try {
    helisynth::validate(s);
  } catch (const InputError& e) {
    return e.path();
  }
  return "";
}

TEST(SolverSettings, DefaultsAreValid) { EXPECT_EQ(refused_field([](SolverSettings&) {}), ""); }

TEST(SolverSettings, MuFactorMustLieStrictlyBetweenZeroAndOne) {
  EXPECT_EQ(refused_field([](SolverSettings& s) { s.mu_factor = 0.0; }), "mu_factor");
  EXPECT_EQ(refused_field([](SolverSettings& s) { s.mu_factor = 1.0; }), "mu_factor");
  EXPECT_EQ(refused_field([](SolverSettings& s) { s.mu_factor = -0.5; }), "mu_factor");
  EXPECT_EQ(refused_field([](SolverSettings& s) { s.mu_factor = std::nan(""); }), "mu_factor");
  EXPECT_EQ(refused_field([](SolverSettings& s) { s.mu_factor = 0.999; }), "");
  EXPECT_EQ(refused_field([](SolverSettings& s) { s.mu_factor = 1e-6; }), "");
}

TEST(SolverSettings, TolerancesMustBeFinitePositive) {
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(refused_field([](SolverSettings& s) { s.gap_tol = 0.0; }), "gap_tol");
  EXPECT_EQ(refused_field([&](SolverSettings& s) { s.gap_tol = inf; }), "gap_tol");
  EXPECT_EQ(refused_field([](SolverSettings& s) { s.mu_init = -1.0; }), "mu_init");
  EXPECT_EQ(refused_field([](SolverSettings& s) { s.newton.tol = 0.0; }), "newton.tol");
  EXPECT_EQ(refused_field([](SolverSettings& s) { s.newton.tol = std::nan(""); }), "newton.tol");
}

TEST(SolverSettings, IterationBudgetsMustBeAtLeastOne) {
  EXPECT_EQ(refused_field([](SolverSettings& s) { s.max_outer = 0; }), "max_outer");
  EXPECT_EQ(refused_field([](SolverSettings& s) { s.newton.max_iterations = 0; }), "newton.max_iterations");
  EXPECT_EQ(refused_field([](SolverSettings& s) { s.max_outer = 1; }), "");
}

// solve_lmi validates first: the two settings that used to give a verdict now give an
// InputError, on the paper's LMI.
TEST(SolverSettings, SolveLmiRefusesMuFactorZeroAndOne) {
  const helisynth::Problem p = helisynth::load_problem_file(std::string(HELISYNTH_SOURCE_DIR) + "/problems/aerospace2023.json");
  const helisynth::Lmi lmi = helisynth::build_lmi(p.lmi);
  for (const double factor : {0.0, 1.0}) {
    SolverSettings s;
    s.mu_factor = factor;
    EXPECT_THROW(helisynth::solve_lmi(lmi, helisynth::Objective::Feasibility, s), InputError) << factor;
  }
}

TEST(NewtonStop, ThreeStopsCountAsCentred) {
  using helisynth::detail::NewtonStop;
  int centred = 0;
  for (const NewtonStop s : {NewtonStop::Centred, NewtonStop::Acceptable, NewtonStop::TinyStep,
                             NewtonStop::IterationLimit, NewtonStop::Diverging, NewtonStop::StepFailure,
                             NewtonStop::LineSearchFailure, NewtonStop::NonFinite, NewtonStop::EngineFailure}) {
    centred += helisynth::detail::is_centred(s) ? 1 : 0;
    EXPECT_STRNE(helisynth::detail::to_string(s), "unknown");
  }
  EXPECT_EQ(centred, 3);
}

}  // namespace
