// The default replay against an independent implementation of the closed loop:
// scripts/reference_closed_loop.py (plant, observer and controller written from MODEL.md
// alone, alpha's derivatives by sympy, scipy's DOP853 at rtol 1e-11 with events for the
// crossings, cross-checked with Radau), whose results are in tests/data/reference_closed_loop.json.
// The verdict and the peak ratios must not depend on scenario.step, which only sets where the
// samples fall.
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "helisynth/closed_loop.hpp"
#include "helisynth/problem.hpp"

namespace helisynth {
namespace {

using nlohmann::json;

const json& reference() {
  static const json j = [] {
    std::ifstream in(std::string(HELISYNTH_SOURCE_DIR) + "/tests/data/reference_closed_loop.json");
    return json::parse(in);
  }();
  return j;
}

class ReplayReference : public ::testing::TestWithParam<std::size_t> {};

TEST_P(ReplayReference, VerdictAndPeaksAgreeAtEverySamplingStep) {
  const json& c = reference()["cases"][GetParam()];
  const json& ref = c["result"];
  for (double step : {2e-3, 1e-3, 5e-4}) {
    json doc = c["problem"];
    doc["scenario"]["step"] = step;
    const Problem p = problem_from_json(doc);
    ASSERT_TRUE(p.gains.has_value());
    const ClosedLoopSpec spec = make_closed_loop_spec(p, p.gains->L1, p.gains->L2,
                                                      p.lmi.epsilon[0].value, p.lmi.epsilon[1].value);
    SimulationSettings set;
    set.law = p.controller->law;
    const SimulationSummary s = simulate(spec, set);
    const std::string where = c["name"].get<std::string>() + " at step " + std::to_string(step);
    ASSERT_TRUE(decided(s)) << where << ": " << to_json(s).dump();
    EXPECT_EQ(s.constraints_held, ref["constraints_held"].get<bool>()) << where;
    for (int i = 0; i < 4; ++i) {
      EXPECT_NEAR(s.max_e1_ratio(i), ref["max_e1_ratio"][i].get<double>(), 2e-3) << where << " e1 " << i;
      EXPECT_NEAR(s.max_e2_ratio(i), ref["max_e2_ratio"][i].get<double>(), 2e-3) << where << " e2 " << i;
    }
    EXPECT_NEAR(s.max_lipschitz_ratio, ref["max_lipschitz_ratio"].get<double>(),
                2e-3 * std::max(1.0, ref["max_lipschitz_ratio"].get<double>()))
        << where;
    if (ref["failure"].is_null()) {
      EXPECT_FALSE(s.failure.has_value()) << where << ": " << s.failure->reason;
    } else {
      ASSERT_TRUE(s.failure.has_value()) << where;
      EXPECT_EQ(s.failure->channel, ref["failure"]["channel"].get<std::string>()) << where;
      EXPECT_NEAR(s.failure->time, ref["failure"]["time"].get<double>(), 1e-6) << where;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Cases, ReplayReference, ::testing::Range<std::size_t>(0, 4),
                         [](const ::testing::TestParamInfo<std::size_t>& info) {
                           std::string name = reference()["cases"][info.param]["name"];
                           for (char& ch : name) {
                             if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
                           }
                           return name;
                         });

TEST(ReplayReference, HasTheFourCases) { EXPECT_EQ(reference()["cases"].size(), 4u); }

}  // namespace
}  // namespace helisynth
