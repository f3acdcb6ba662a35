// Parameter sweeps: the grid grammar against hand-listed values, dotted keys, records against
// direct synthesise() calls and the cvxopt reference table, -j 2 against -j 1, --resume,
// shards + merge against the single sweep, and the CLI's errors.
#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "helisynth/error.hpp"
#include "helisynth/json.hpp"
#include "helisynth/json_io.hpp"
#include "helisynth/problem.hpp"
#include "helisynth/problem_edit.hpp"
#include "helisynth/sweep.hpp"
#include "helisynth/synthesise.hpp"
#include "helisynth/worker_pool.hpp"
#include "formats/json_schema.hpp"
#include "support/cli.hpp"

namespace helisynth {
namespace {

using nlohmann::json;

std::string source(const std::string& relative) { return std::string(HELISYNTH_SOURCE_DIR) + "/" + relative; }

std::vector<double> numbers(const std::vector<json>& values) {
  std::vector<double> out;
  for (const json& v : values) out.push_back(v.get<double>());
  return out;
}

// ------------------------------------------------------------------------------------------
// Grammar

TEST(SweepGrammar, LinspaceIsInclusiveWithTheTypedDecimals) {
  EXPECT_EQ(numbers(parse_spec("0.05:0.3:6")), (std::vector<double>{0.05, 0.1, 0.15, 0.2, 0.25, 0.3}));
  EXPECT_EQ(numbers(parse_spec("0:1:5")), (std::vector<double>{0, 0.25, 0.5, 0.75, 1}));
  EXPECT_EQ(numbers(parse_spec("1:-1:3")), (std::vector<double>{1, 0, -1}));
  EXPECT_EQ(numbers(parse_spec("3:3:1")), (std::vector<double>{3}));
  EXPECT_EQ(numbers(parse_spec("0.1:0.2:3")), (std::vector<double>{0.1, 0.15, 0.2}));
}

TEST(SweepGrammar, IntegerEndsGiveIntegersWhereTheValuesAreWhole) {
  const std::vector<json> v = parse_spec("1:4:4");
  ASSERT_EQ(v.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_TRUE(v[i].is_number_integer()) << v[i];
    EXPECT_EQ(v[i].get<long long>(), static_cast<long long>(i + 1));
  }
  const std::vector<json> w = parse_spec("0:1:3");  // 0, 0.5, 1: not all whole
  EXPECT_TRUE(w[1].is_number_float());
  EXPECT_EQ(w[1].get<double>(), 0.5);
}

TEST(SweepGrammar, LogSpacingIsGeometric) {
  EXPECT_EQ(numbers(parse_spec("log:0.001:1:4")), (std::vector<double>{0.001, 0.01, 0.1, 1}));
  EXPECT_EQ(numbers(parse_spec("log:1:16:5")), (std::vector<double>{1, 2, 4, 8, 16}));
}

TEST(SweepGrammar, ListsKeepNumbersAndStrings) {
  const std::vector<json> v = parse_spec("1,2.5,-3e-2,blf");
  ASSERT_EQ(v.size(), 4u);
  EXPECT_TRUE(v[0].is_number_integer());
  EXPECT_EQ(v[1].get<double>(), 2.5);
  EXPECT_EQ(v[2].get<double>(), -0.03);
  EXPECT_EQ(v[3].get<std::string>(), "blf");
}

TEST(SweepGrammar, MalformedSpecsAreInputErrors) {
  for (const char* bad : {"", "1:2", "a:1:3", "0:1:0", "0:1:-2", "0:1:2.5", "0:1:1", "log:0:1:3", "log:-1:1:3",
                          "1,,2", "1:2:3:4", "log:1:inf:3", "nan:1:3"}) {
    EXPECT_THROW(parse_spec(bad), InputError) << bad;
  }
  EXPECT_THROW(parse_vary("lmi.M2"), InputError);
  EXPECT_THROW(parse_vary("lmi..M2=1"), InputError);
  const Axis axis = parse_vary("lmi.M2=0.1,0.2");
  EXPECT_EQ(axis.key, "lmi.M2");
  EXPECT_EQ(numbers(axis.values), (std::vector<double>{0.1, 0.2}));
}

TEST(SweepGrid, CartesianOrderIsNestedLoopsFirstAxisSlowest) {
  const Grid grid({{"a", {1, 2}}, {"b", {10, 20, 30}}}, false);
  ASSERT_EQ(grid.size(), 6u);
  const std::vector<std::pair<int, int>> expected{{1, 10}, {1, 20}, {1, 30}, {2, 10}, {2, 20}, {2, 30}};
  for (std::size_t i = 0; i < 6; ++i) {
    const std::vector<json> p = grid.point(i);
    EXPECT_EQ(p[0].get<int>(), expected[i].first) << i;
    EXPECT_EQ(p[1].get<int>(), expected[i].second) << i;
  }
}

TEST(SweepGrid, ZipPairsAndNeedsEqualLengths) {
  const Grid grid({{"a", {1, 2, 3}}, {"b", {10, 20, 30}}}, true);
  ASSERT_EQ(grid.size(), 3u);
  EXPECT_EQ(grid.point(2)[0].get<int>(), 3);
  EXPECT_EQ(grid.point(2)[1].get<int>(), 30);
  EXPECT_THROW(Grid({{"a", {1, 2}}, {"b", {1, 2, 3}}}, true), InputError);
  EXPECT_THROW(Grid({{"a", {1}}, {"a", {2}}}, false), InputError);
  EXPECT_THROW(Grid({}, false), InputError);
}

// ------------------------------------------------------------------------------------------
// Keys (problem_edit.hpp's resolver, as the sweep uses it: KeyValue::Scalar)

void apply_key(json& doc, const std::string& key, const json& value) { set_key(doc, key, value, KeyValue::Scalar); }

TEST(SweepKeys, SetsScalarsArrayElementsAndWholeArrays) {
  json doc = read_json_file(source("problems/certified.json"));
  apply_key(doc, "controller.k1", 3.5);
  EXPECT_EQ(doc["controller"]["k1"].get<double>(), 3.5);
  apply_key(doc, "airframe.inertia.1", 0.4);
  EXPECT_EQ(doc["airframe"]["inertia"], json({0.26, 0.4, 0.29}));
  apply_key(doc, "lmi.lipschitz.rates", 0.2);
  EXPECT_EQ(doc["lmi"]["lipschitz"]["rates"], json({0.2, 0.2, 0.2}));
  apply_key(doc, "lmi.lipschitz.rates.2", 0.7);
  EXPECT_EQ(doc["lmi"]["lipschitz"]["rates"], json({0.2, 0.2, 0.7}));
  apply_key(doc, "lmi.epsilon.2.max", 50);
  EXPECT_EQ(doc["lmi"]["epsilon"][2], json({{"min", 0.01}, {"max", 50}}));
  apply_key(doc, "controller.law", "quadratic");
  EXPECT_EQ(doc["controller"]["law"], "quadratic");
  EXPECT_NO_THROW(problem_from_json(doc));
}

TEST(SweepKeys, SchemaFieldsTheFileLeavesAtTheirDefaultAreCreated) {
  json doc = read_json_file(source("problems/certified.json"));
  ASSERT_FALSE(doc["lmi"].contains("radius"));
  apply_key(doc, "lmi.radius", 1e6);
  EXPECT_EQ(doc["lmi"]["radius"].get<double>(), 1e6);
  ASSERT_FALSE(doc["scenario"]["reference"][1].contains("phase"));
  apply_key(doc, "scenario.reference.1.phase", 0.5);
  EXPECT_EQ(doc["scenario"]["reference"][1]["phase"].get<double>(), 0.5);
  EXPECT_EQ(problem_from_json(doc).scenario->reference[1].phase, 0.5);
}

TEST(SweepKeys, KeysThatNameNothingAreErrorsNamingTheKey) {
  const json doc = read_json_file(source("problems/certified.json"));
  for (const char* bad : {"lmi.nope", "nope", "lmi.nope.deeper", "lmi.lipschitz.rates.3", "lmi.lipschitz.rates.x",
                          "airframe.mass.x", "lmi", "scenario.reference", "lmi.epsilon", "lmi.epsilon.1.min",
                          "scenario.reference.4.phase", "gains.L1"}) {
    try {
      resolve_key(doc, bad, KeyValue::Scalar);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("'") + bad + "'"), std::string::npos) << e.what();
    }
  }
}

TEST(SweepKeys, ErrorsCarryTheDeepestPointerThatExists) {
  const json doc = read_json_file(source("problems/certified.json"));
  const std::vector<std::pair<std::string, std::string>> cases{
      {"lmi.nope", "/lmi"},
      {"lmi.lipschitz.rates.3", "/lmi/lipschitz/rates"},
      {"lmi.epsilon.1.min", "/lmi/epsilon/1"},
      {"lmi.epsilon", "/lmi/epsilon"},
      {"gains.L1", ""}};
  for (const auto& [key, pointer] : cases) {
    try {
      resolve_key(doc, key, KeyValue::Scalar);
      ADD_FAILURE() << key;
    } catch (const InputError& e) {
      EXPECT_EQ(e.path(), pointer) << key;
    }
  }
  // The numeric form (frontier, tune) takes numbers only and does not create a default field,
  // but says how to get it.
  EXPECT_THROW(resolve_key(doc, "controller.law", KeyValue::Number), InputError);
  try {
    numeric_key(doc, "lmi.radius");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("written in the problem first"), std::string::npos) << e.what();
  }
  EXPECT_EQ(resolve_key(doc, "lmi.radius", KeyValue::Scalar).to_string(), "/lmi/radius");
}

// ------------------------------------------------------------------------------------------
// Records

std::vector<json> run_all(const SweepPlan& plan) {
  std::vector<json> records;
  run_sweep(plan, plan.indices(), [&](const json& r) { records.push_back(r); });
  return records;
}

json without_seconds(json record) {
  record.erase("seconds");
  return record;
}

TEST(SweepRecords, InvalidPointsAreRecordsAndTheSweepGoesOn) {
  const json base = read_json_file(source("problems/aerospace2023.json"));
  const SweepPlan plan(base, Grid({parse_vary("lmi.M2=-1,0.1,-2")}, false), {});
  const std::vector<json> records = run_all(plan);
  ASSERT_EQ(records.size(), 3u);
  EXPECT_EQ(records[0]["status"], "invalid");
  EXPECT_NE(records[0]["error"].get<std::string>().find("/lmi/M2"), std::string::npos) << records[0];
  EXPECT_TRUE(records[0]["t"].is_null());
  EXPECT_EQ(records[1]["status"], "infeasible");
  EXPECT_TRUE(records[1]["error"].is_null());
  EXPECT_EQ(records[2]["status"], "invalid");
  for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(records[i]["index"].get<std::size_t>(), i);
}

// Both solves stop at a duality gap m mu <= gap_tol max(1, |t|) and both t are upper bounds on
// t* within their gap (t - gap <= t* <= t), so a warm and a cold t differ by at most the larger
// gap.
double gap_bound(double t_a, double t_b) {
  return SolverSettings{}.gap_tol * std::max({1.0, std::abs(t_a), std::abs(t_b)});
}

TEST(SweepRecords, APointIsTheDirectSynthesisOfTheSubstitutedProblem) {
  const json base = read_json_file(source("problems/certified.json"));
  const SweepPlan plan(base, Grid({parse_vary("lmi.lipschitz.rates=0.2,0.4")}, false), {});
  const std::vector<json> records = run_all(plan);
  ASSERT_EQ(records.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    json doc = base;
    doc["lmi"]["lipschitz"]["rates"] = json({i ? 0.4 : 0.2, i ? 0.4 : 0.2, i ? 0.4 : 0.2});
    SynthesisOptions options;
    options.replay = false;
    const Synthesis direct = synthesise(problem_from_json(doc), options);
    const json& r = records[i];
    EXPECT_EQ(r["status"], "feasible") << r;
    EXPECT_EQ(r["M2"].get<double>(), direct.certificate.lmi_data.M2);
    EXPECT_EQ(r["M1"].get<double>(), 0.0);
    EXPECT_EQ(r["eps"][0].get<double>(), 1.0);  // fixed in the file
    if (i == 0) {
      // The block's anchor: solved cold, exactly the direct synthesis.
      EXPECT_EQ(r["warm"], false);
      EXPECT_EQ(r["newton"].get<int>(), direct.result.info.newton_iterations);
      EXPECT_EQ(r["t"].get<double>(), direct.certificate.t);
      EXPECT_EQ(r["gamma"].get<double>(), direct.certificate.decision.gamma);
      // The gains' 2-norms from their own SVD route: the largest singular value.
      Eigen::JacobiSVD<Eigen::MatrixXd> l1(direct.certificate.gains.L1);
      EXPECT_NEAR(r["L1_norm"].get<double>(), l1.singularValues().maxCoeff(), 1e-14);
    } else {
      // Started from point 0's solution (or cold, when that path failed: `warm` says which):
      // the same t* within the duality gap.
      EXPECT_NEAR(r["t"].get<double>(), direct.certificate.t, gap_bound(r["t"].get<double>(), direct.certificate.t));
    }
  }
  // M2 grows with the rate box (MODEL.md 4a), and so does t* (a harder LMI).
  EXPECT_LT(records[0]["M2"].get<double>(), records[1]["M2"].get<double>());
  EXPECT_LT(records[0]["t"].get<double>(), records[1]["t"].get<double>());
}

TEST(SweepRecords, PointsOfTheReferenceTableMatchCvxopt) {
  const json table = read_json_file(source("tests/data/reference_tstar.json"));
  auto reference = [&](const std::string& name) {
    for (const json& c : table["cases"]) {
      if (c["name"] == name) return c["t_star"].get<double>();
    }
    ADD_FAILURE() << name << " not in the table";
    return 0.0;
  };
  json base = read_json_file(source("problems/aerospace2023.json"));
  base["lmi"]["epsilon"] = {{"min", 0.01}, {"max", 1000}};
  const SweepPlan plan(base, Grid({parse_vary("lmi.M1=0.2,0.01"), parse_vary("lmi.M2=0.3,0.01")}, true), {});
  const std::vector<json> records = run_all(plan);
  ASSERT_EQ(records.size(), 2u);
  const double t0 = reference("paper_eps_free_all_n4_as-printed");
  const double t1 = reference("small_M_0.01_eps_free_all_n4_as-printed");
  EXPECT_NEAR(records[0]["t"].get<double>(), t0, 1e-6 * std::max(1.0, std::abs(t0)));
  EXPECT_NEAR(records[1]["t"].get<double>(), t1, 1e-6 * std::max(1.0, std::abs(t1)));
  EXPECT_EQ(records[0]["status"], "infeasible");
  EXPECT_EQ(records[1]["status"], "feasible");
}

TEST(SweepRecords, TwoWorkersGiveTheSameRecordsAsOne) {
  const json base = read_json_file(source("problems/certified.json"));
  const Grid grid({parse_vary("lmi.lipschitz.rates=0.15:0.6:7"), parse_vary("controller.k1=2,-1")}, false);
  SweepOptions one;
  one.synthesis.replay = true;
  SweepOptions two = one;
  two.jobs = 2;
  const std::vector<json> a = run_all(SweepPlan(base, grid, one));
  const std::vector<json> b = run_all(SweepPlan(base, grid, two));
  ASSERT_EQ(a.size(), 14u);
  ASSERT_EQ(b.size(), 14u);
  std::size_t feasible = 0, invalid = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(b[i]["index"].get<std::size_t>(), i);
    // Bit-identical: the dumps round-trip every double.
    EXPECT_EQ(without_seconds(a[i]).dump(), without_seconds(b[i]).dump()) << i;
    feasible += a[i]["status"] == "feasible";
    invalid += a[i]["status"] == "invalid";
  }
  EXPECT_EQ(invalid, 7u);  // k1 = -1
  EXPECT_GT(feasible, 0u);
  EXPECT_FALSE(a[0]["replay"].is_null());
}

TEST(SweepWarm, AnchorsAreTheFirstPointOfEachBlockWithinARowOfTheLastAxis) {
  const json base = read_json_file(source("problems/aerospace2023.json"));
  SweepOptions options;
  options.warm_block = 4;
  // Rows of 6 along lmi.M2 cut into blocks of 4: [0-3] [4-5] | [6-9] [10-11].
  const SweepPlan grid(base, Grid({parse_vary("lmi.M1=0.1,0.2"), parse_vary("lmi.M2=0:0.5:6")}, false), options);
  const std::vector<std::size_t> expected{0, 0, 0, 0, 4, 4, 6, 6, 6, 6, 10, 10};
  for (std::size_t i = 0; i < expected.size(); ++i) EXPECT_EQ(grid.anchor(i), expected[i]) << i;
  // Zip: one row.
  options.warm_block = 2;
  const SweepPlan zip(base, Grid({parse_vary("lmi.M1=0:0.4:5"), parse_vary("lmi.M2=0:0.4:5")}, true), options);
  for (std::size_t i = 0; i < 5; ++i) EXPECT_EQ(zip.anchor(i), i - i % 2) << i;
  options.warm_block = 1;
  const SweepPlan cold(base, Grid({parse_vary("lmi.M2=0:0.5:6")}, false), options);
  for (std::size_t i = 0; i < 6; ++i) EXPECT_EQ(cold.anchor(i), i);
  options.warm_block = 0;
  EXPECT_THROW(SweepPlan(base, Grid({parse_vary("lmi.M2=0:0.5:6")}, false), options), InputError);
}

TEST(SweepWarm, WarmAndColdSweepsAgreeOnEveryStatusAndOnTWithinTheGap) {
  struct Case {
    const char* problem;
    const char* vary;
  };
  // The paper's data (infeasible at every M2: dual certificates) and the certified rate box
  // (feasible up to a uniform box of about 0.458 rad/s, then infeasible).
  for (const Case& c : {Case{"problems/aerospace2023.json", "lmi.M2=0.01:0.5:12"},
                        Case{"problems/certified.json", "lmi.lipschitz.rates=0.3:0.6:12"}}) {
    const json base = read_json_file(source(c.problem));
    const Grid grid({parse_vary(c.vary)}, false);
    SweepOptions cold_options;
    cold_options.warm_block = 1;
    SweepOptions warm_options;
    warm_options.warm_block = 4;  // the certified block [4-7] crosses the frontier (0.409 .. 0.491)
    const std::vector<json> cold = run_all(SweepPlan(base, grid, cold_options));
    const std::vector<json> warm = run_all(SweepPlan(base, grid, warm_options));
    ASSERT_EQ(cold.size(), 12u);
    ASSERT_EQ(warm.size(), 12u);
    std::size_t warm_points = 0;
    std::set<std::string> statuses;
    for (std::size_t i = 0; i < 12; ++i) {
      const json& a = cold[i];
      const json& b = warm[i];
      EXPECT_EQ(a["warm"], false) << c.vary << " " << i;
      statuses.insert(a["status"].get<std::string>());
      EXPECT_EQ(b["status"], a["status"]) << c.vary << " " << i;
      EXPECT_EQ(b["M2"], a["M2"]);
      if (i % 4 == 0) {
        // An anchor is solved cold: the same record bit for bit.
        EXPECT_EQ(b["warm"], false);
        EXPECT_EQ(without_seconds(b).dump(), without_seconds(a).dump()) << c.vary << " " << i;
        continue;
      }
      const double ta = a["t"].get<double>(), tb = b["t"].get<double>();
      EXPECT_NEAR(tb, ta, gap_bound(ta, tb)) << c.vary << " " << i;
      warm_points += b["warm"] == true;
    }
    // Otherwise the comparison above would be between two cold sweeps.
    EXPECT_GT(warm_points, 0u) << c.vary;
    if (std::string(c.problem) == "problems/certified.json") {
      EXPECT_EQ(statuses, (std::set<std::string>{"feasible", "infeasible"}));
    }
  }
}

TEST(SweepWarm, AShardWithoutItsAnchorsGivesTheSingleSweepsRecords) {
  const json base = read_json_file(source("problems/aerospace2023.json"));
  const Grid grid({parse_vary("lmi.M2=0.01:0.5:12")}, false);
  SweepOptions options;
  options.warm_block = 4;
  const std::vector<json> all = run_all(SweepPlan(base, grid, options));
  ASSERT_EQ(all.size(), 12u);
  for (const unsigned jobs : {1u, 2u}) {
    options.jobs = jobs;
    options.shard_index = 1;
    options.shard_count = 3;  // points 1, 4, 7, 10: anchors 0 and 8 are not in the shard
    const SweepPlan shard(base, grid, options);
    const std::vector<json> mine = run_all(shard);
    ASSERT_EQ(mine.size(), 4u);
    for (const json& r : mine) {
      const std::size_t i = r["index"].get<std::size_t>();
      EXPECT_EQ(without_seconds(r).dump(), without_seconds(all[i]).dump()) << i;
    }
    // A resumed sweep that lacks the anchor (point 4 done, 5 and 6 to do) solves it again.
    options.shard_count = 1;
    options.shard_index = 0;
    const SweepPlan plan(base, grid, options);
    std::vector<json> rest;
    run_sweep(plan, {5, 6}, [&](const json& r) { rest.push_back(r); });
    ASSERT_EQ(rest.size(), 2u);
    EXPECT_EQ(without_seconds(rest[0]).dump(), without_seconds(all[5]).dump());
    EXPECT_EQ(without_seconds(rest[1]).dump(), without_seconds(all[6]).dump());
  }
}

// The children of this process (the sweep's workers), from /proc/<pid>/stat's ppid field.
std::vector<pid_t> child_processes() {
  std::vector<pid_t> children;
  for (const auto& entry : std::filesystem::directory_iterator("/proc")) {
    const std::string name = entry.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream stat(entry.path() / "stat");
    std::string text;
    std::getline(stat, text);
    const auto close = text.rfind(')');
    if (close == std::string::npos) continue;
    std::istringstream rest(text.substr(close + 2));
    char state = 0;
    long ppid = 0;
    rest >> state >> ppid;
    if (ppid == static_cast<long>(getpid())) children.push_back(static_cast<pid_t>(std::stol(name)));
  }
  return children;
}

TEST(SweepRecords, AWorkerThatDiesCostsOnlyItsPoint) {
  const json base = read_json_file(source("problems/aerospace2023.json"));
  SweepOptions options;
  options.jobs = 2;
  const SweepPlan plan(base, Grid({parse_vary("lmi.M2=0.01:0.5:16")}, false), options);
  std::vector<json> records;
  bool killed = false;
  run_sweep(plan, plan.indices(), [&](const json& r) {
    records.push_back(r);
    if (!killed) {
      const std::vector<pid_t> children = child_processes();
      ASSERT_FALSE(children.empty());
      killed = ::kill(children.front(), SIGKILL) == 0;
    }
  });
  EXPECT_TRUE(killed);
  ASSERT_EQ(records.size(), 16u);
  std::size_t died = 0;
  for (std::size_t i = 0; i < records.size(); ++i) {
    EXPECT_EQ(records[i]["index"].get<std::size_t>(), i);
    if (records[i]["status"] == "error") {
      ++died;
      EXPECT_NE(records[i]["error"].get<std::string>().find("died: signal 9"), std::string::npos) << records[i];
    } else {
      EXPECT_EQ(records[i]["status"], "infeasible") << records[i];
    }
  }
  // The killed worker was running a point of its block: exactly that one is lost (the rest of
  // its block went to its replacement).
  EXPECT_EQ(died, 1u);
}

TEST(SweepRecords, APointPastTheTimeoutIsAnErrorRecordAndAGenerousOneChangesNothing) {
  const json base = read_json_file(source("problems/certified.json"));
  const Grid grid({parse_vary("lmi.lipschitz.rates=0.3:0.4:3")}, false);
  SweepOptions options;  // jobs = 1: the timeout still runs the points in a worker process
  const std::vector<json> plain = run_all(SweepPlan(base, grid, options));
  // A certified point takes about 15-20 ms of Newton iterations: 1 us cannot be met.
  options.timeout = 1e-6;
  const std::vector<json> cut = run_all(SweepPlan(base, grid, options));
  ASSERT_EQ(cut.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(cut[i]["index"].get<std::size_t>(), i);
    EXPECT_EQ(cut[i]["status"], "error") << cut[i];
    EXPECT_EQ(cut[i]["error"].get<std::string>().rfind("timeout: ", 0), 0u) << cut[i];
  }
  options.timeout = 600;
  const std::vector<json> generous = run_all(SweepPlan(base, grid, options));
  ASSERT_EQ(generous.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(without_seconds(generous[i]).dump(), without_seconds(plain[i]).dump()) << i;
  }
}

TEST(SweepRecords, ShardsPartitionTheGrid) {
  const json base = read_json_file(source("problems/aerospace2023.json"));
  SweepOptions options;
  options.shard_index = 1;
  options.shard_count = 3;
  const SweepPlan plan(base, Grid({parse_vary("lmi.M2=0:0.7:8")}, false), options);
  EXPECT_EQ(plan.indices(), (std::vector<std::size_t>{1, 4, 7}));
  options.shard_index = 3;
  EXPECT_THROW(SweepPlan(base, Grid({parse_vary("lmi.M2=0:1:2")}, false), options), InputError);
}

TEST(SweepCsv, FieldsRoundTripAndQuote) {
  EXPECT_EQ(csv_field(json(nullptr)), "");
  EXPECT_EQ(csv_field(json(0.1)), "0.1");
  EXPECT_EQ(csv_field(json("a,b \"c\"")), "\"a,b \"\"c\"\"\"");
  EXPECT_EQ(parse_csv_line("1,\"a,b \"\"c\"\"\",,x"), (std::vector<std::string>{"1", "a,b \"c\"", "", "x"}));
}

TEST(SweepMerge, IndexListCompressesRuns) {
  EXPECT_EQ(index_list({9, 3, 7, 8, 12}), "3, 7-9, 12");
  EXPECT_EQ(index_list({1, 2, 3}, 1), "1-3");
  EXPECT_EQ(index_list({1, 3, 5}, 2), "1, 3, ...");
}

// ------------------------------------------------------------------------------------------
// The command line

using test::CliRun;
using test::slurp;

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) out.push_back(line);
  return out;
}

// Records of a JSON Lines output without their timing, so that two runs compare equal.
std::vector<std::string> stable_lines(const std::string& text) {
  std::vector<std::string> out;
  for (const std::string& line : lines(text)) out.push_back(without_seconds(json::parse(line)).dump());
  return out;
}

using SweepCli = test::CliTest;

const std::string kPaper = source("problems/aerospace2023.json");
const std::string kGrid = " --vary lmi.M1=0.05,0.2 --vary lmi.M2=0.1:0.4:4";

TEST_F(SweepCli, AKeyThatDoesNotExistIsOneLineAndExitTwoBeforeAnySolve) {
  CliRun r = run("sweep " + kPaper + " --vary lmi.M3=1,2 -o " + path("out.jsonl"));
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(lines(r.err).size(), 1u) << r.err;
  EXPECT_NE(r.err.find("'lmi.M3'"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(path("out.jsonl")));
  r = run("sweep " + kPaper + " --vary lmi.M2=1:2");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("1:2"), std::string::npos) << r.err;
  // No point accepts the value: a usage error, not a file of invalid records.
  r = run("sweep " + kPaper + " --vary lmi.M2=-1,-2 -o " + path("out.jsonl"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("/lmi/M2"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(path("out.jsonl")));
}

TEST_F(SweepCli, ShardsMergeIntoTheSingleSweepAndGapsAndDuplicatesAreNamed) {
  ASSERT_EQ(run("sweep " + kPaper + kGrid + " -j 1 -o " + path("all.jsonl")).code, 0);
  for (int s = 0; s < 3; ++s) {
    const std::string shard = std::to_string(s);
    ASSERT_EQ(run("sweep " + kPaper + kGrid + " --shard " + shard + "/3 -o " + path("s" + shard + ".jsonl")).code, 0);
  }
  CliRun r = run("merge " + path("s2.jsonl") + " " + path("s0.jsonl") + " " + path("s1.jsonl") + " -o " +
                 path("merged.jsonl"));
  ASSERT_EQ(r.code, 0) << r.err;
  const std::vector<std::string> all = stable_lines(slurp(path("all.jsonl")));
  ASSERT_EQ(all.size(), 9u);  // header + 8 points
  EXPECT_EQ(stable_lines(slurp(path("merged.jsonl"))), all);

  r = run("merge " + path("s0.jsonl") + " " + path("s2.jsonl"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("missing indices 1, 4, 7 of 8"), std::string::npos) << r.err;
  r = run("merge " + path("s0.jsonl") + " " + path("s1.jsonl") + " " + path("s2.jsonl") + " " + path("s1.jsonl"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("duplicate indices 1, 4, 7"), std::string::npos) << r.err;

  ASSERT_EQ(run("sweep " + kPaper + " --vary lmi.M2=0.1,0.2 -o " + path("other.jsonl")).code, 0);
  r = run("merge " + path("s0.jsonl") + " " + path("other.jsonl"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("another sweep"), std::string::npos) << r.err;

  // CSV from the merge has the sweep's own CSV columns and rows.
  ASSERT_EQ(run("merge " + path("s0.jsonl") + " " + path("s1.jsonl") + " " + path("s2.jsonl") + " -o " +
                path("merged.csv")).code, 0);
  ASSERT_EQ(run("sweep " + kPaper + kGrid + " -o " + path("all.csv")).code, 0);
  const std::vector<std::string> a = lines(slurp(path("merged.csv")));
  const std::vector<std::string> b = lines(slurp(path("all.csv")));
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a[0], b[0]);  // "# {header}": the same sweep
  EXPECT_EQ(a[0], "# " + lines(slurp(path("all.jsonl")))[0]);
  EXPECT_EQ(a[1], b[1]);
  const std::vector<std::string> columns = parse_csv_line(a[1]);
  const auto seconds = std::find(columns.begin(), columns.end(), "seconds") - columns.begin();
  for (std::size_t i = 2; i < a.size(); ++i) {
    std::vector<std::string> x = parse_csv_line(a[i]), y = parse_csv_line(b[i]);
    x[static_cast<std::size_t>(seconds)] = y[static_cast<std::size_t>(seconds)] = "";
    EXPECT_EQ(x, y) << i;
  }
}

TEST_F(SweepCli, ResumeSkipsFinishedPointsDropsATornLineAndRefusesAnotherSweep) {
  for (const std::string ext : {".jsonl", ".csv"}) {
    const std::string out = path("s" + ext);
    ASSERT_EQ(run("sweep " + kPaper + kGrid + " -o " + out).code, 0);
    const std::vector<std::string> full = lines(slurp(out));
    // The head: the header line (JSON Lines), or "# {header}" and the column names (CSV).
    const std::size_t head = ext == ".csv" ? 2 : 1;
    ASSERT_EQ(full.size(), 8u + head);
    // Interrupted after three points, in the middle of the fourth line.
    {
      std::ofstream f(out, std::ios::binary | std::ios::trunc);
      for (std::size_t i = 0; i < head + 3; ++i) f << full[i] << "\n";
      f << full[head + 3].substr(0, 10);
    }
    CliRun r = run("sweep " + kPaper + kGrid + " --resume -o " + out);
    ASSERT_EQ(r.code, 0) << r.err;
    const std::vector<std::string> resumed = lines(slurp(out));
    ASSERT_EQ(resumed.size(), 8u + head) << ext;
    // The finished points were not run again: their lines (timings included) are unchanged.
    for (std::size_t i = 0; i < head + 3; ++i) EXPECT_EQ(resumed[i], full[i]);
    if (ext == ".jsonl") {
      std::string original;
      for (const std::string& l : full) original += l + "\n";
      EXPECT_EQ(stable_lines(slurp(out)), stable_lines(original));
    }
    // Nothing left to do: the file stays as it is.
    ASSERT_EQ(run("sweep " + kPaper + kGrid + " --resume -o " + out).code, 0);
    EXPECT_EQ(lines(slurp(out)), resumed);
    // Another grid: refused, file untouched.
    r = run("sweep " + kPaper + " --vary lmi.M1=0.05,0.2 --vary lmi.M2=0.1:0.5:4 --resume -o " + out);
    EXPECT_EQ(r.code, 2) << ext;
    EXPECT_NE(r.err.find("--resume"), std::string::npos) << r.err;
    EXPECT_EQ(lines(slurp(out)), resumed);
  }
}

TEST_F(SweepCli, CertificatesOfASweepVerifyAsTheRecordsSay) {
  // The file's box is (0.35, 0.3, 0.5) rad/s; its replay peaks at |r| = 0.300 (x2).
  CliRun r = run("sweep " + source("problems/certified.json") +
                 " --vary lmi.lipschitz.rates.2=0.25,0.5,1.5 --replay -j 2 --certs " + path("certs") + " -o " +
                 path("s.jsonl"));
  ASSERT_EQ(r.code, 0) << r.err;
  const std::vector<std::string> out = lines(slurp(path("s.jsonl")));
  ASSERT_EQ(out.size(), 4u);
  const json small = json::parse(out[1]), file = json::parse(out[2]), large = json::parse(out[3]);
  EXPECT_EQ(small["status"], "feasible");
  EXPECT_EQ(small["error"].get<std::string>().rfind("replay: domain", 0), 0u) << small;
  EXPECT_EQ(small["replay"]["failure"]["channel"], "r");
  EXPECT_EQ(file["status"], "feasible");
  EXPECT_TRUE(file["error"].is_null()) << file;
  EXPECT_TRUE(file["replay"]["constraints_held"].get<bool>());
  EXPECT_EQ(large["status"], "infeasible");  // M2 beyond the LMI's limit
  EXPECT_TRUE(large["replay"].is_null());
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(std::filesystem::exists(path("certs/point-" + std::to_string(i) + ".cert.json")));
  r = run("verify -q " + path("certs/point-1.cert.json") + " " + path("certs/point-2.cert.json"));
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  r = run("verify -q " + path("certs/point-0.cert.json"));
  EXPECT_EQ(r.code, 1) << r.out << r.err;
}


// ------------------------------------------------------------------------------------------
// The record's schema, the worker pool, the line reader

TEST(SweepRecordSchema, RealRecordsOfEveryKindValidateAndTheStatusNamesAreTheSchemas) {
  const std::string schema = slurp(source("schemas/sweep-record.schema.json"));
  // Feasible with a replay that held, feasible with a failed replay, infeasible, and invalid
  // (k1 = -1) points of problems/certified.json, and an error record.
  const json base = read_json_file(source("problems/certified.json"));
  SweepOptions options;
  options.synthesis.replay = true;
  const SweepPlan plan(base, Grid({parse_vary("lmi.lipschitz.rates.2=0.25,0.5,1.5"), parse_vary("controller.k1=2,-1")}, false),
                       options);
  std::vector<json> records = run_all(plan);
  records.push_back(plan.failed_record(0, "the worker process running this point died: signal 9 (Killed)"));
  std::set<std::string> statuses;
  for (const json& r : records) {
    valijson::ValidationResults results;
    EXPECT_TRUE(detail::validate_against_schema(schema.c_str(), r, results)) << r;
    statuses.insert(r["status"].get<std::string>());
  }
  EXPECT_EQ(statuses, (std::set<std::string>{"feasible", "infeasible", "invalid", "error"}));
  // The schema's status names are exactly the enum's table.
  const json names = json::parse(schema)["properties"]["status"]["enum"];
  std::vector<std::string> table;
  for (const auto& entry : EnumNames<PointStatus>::table) table.emplace_back(entry.second);
  EXPECT_EQ(names.get<std::vector<std::string>>(), table);
  // And it bites: an unknown status, a missing field, an extra field.
  json bad = records[0];
  bad["status"] = "maybe";
  valijson::ValidationResults results;
  EXPECT_FALSE(detail::validate_against_schema(schema.c_str(), bad, results));
  bad = records[0];
  bad.erase("newton");
  EXPECT_FALSE(detail::validate_against_schema(schema.c_str(), bad, results));
  bad = records[0];
  bad["extra"] = 1;
  EXPECT_FALSE(detail::validate_against_schema(schema.c_str(), bad, results));
}

TEST(SweepRecordSchema, ARecordIsTheSameObjectAsTheHandWrittenOne) {
  SweepRecord r;
  r.index = 3;
  r.values = {{"lmi.M2", 0.25}};
  r.status = PointStatus::Invalid;
  r.error = "/lmi/M2: must be >= 0";
  const json expected = {{"index", 3},      {"values", {{"lmi.M2", 0.25}}}, {"status", "invalid"}, {"t", nullptr},
                         {"gamma", nullptr}, {"eps", nullptr},     {"M1", nullptr},     {"M2", nullptr},
                         {"L1_norm", nullptr}, {"L2_norm", nullptr}, {"warm", nullptr}, {"newton", nullptr},
                         {"seconds", nullptr}, {"error", "/lmi/M2: must be >= 0"}};
  EXPECT_EQ(to_json(r).dump(), expected.dump());
  r.with_replay = true;
  EXPECT_TRUE(to_json(r).contains("replay"));
  EXPECT_TRUE(to_json(r)["replay"].is_null());
}

// A job "N" sends N lines "N.i"; "die" kills its own worker; "hang" sleeps past the timeout.
WorkerPool::Work test_work() {
  return [](const std::string& job, const WorkerPool::Send& send) {
    if (job == "die") ::raise(SIGKILL);
    if (job == "hang") ::sleep(30);
    for (int i = 0; i < std::stoi(job); ++i) send(job + "." + std::to_string(i));
  };
}

TEST(SweepWorkerPool, LinesOfEachJobArriveInOrderAndALostJobIsReportedWithItsCause) {
  for (const unsigned workers : {1u, 3u}) {
    std::map<std::size_t, std::vector<std::string>> got;
    std::map<std::size_t, std::string> lost;
    if (workers == 1) {
      // In this process, in order ("die" would kill the test: not submitted).
      WorkerPool in_process({1u, 0.0}, test_work());
      for (const std::string j : {"2", "0", "3", "1"}) in_process.submit(j);
      in_process.run({[&](std::size_t id, const std::string& l) { got[id].push_back(l); },
                      [&](std::size_t id, const WorkerLoss& loss) { lost[id] = loss.death_text(); }});
      EXPECT_EQ(got[0], (std::vector<std::string>{"2.0", "2.1"}));
      EXPECT_EQ(got[2], (std::vector<std::string>{"3.0", "3.1", "3.2"}));
      EXPECT_EQ(got[3], (std::vector<std::string>{"1.0"}));
      EXPECT_TRUE(lost.empty());
      continue;
    }
    WorkerPool pool({workers, 0.0}, test_work());
    for (const std::string j : {"2", "0", "3", "die", "1"}) pool.submit(j);
    pool.run({[&](std::size_t id, const std::string& l) { got[id].push_back(l); },
              [&](std::size_t id, const WorkerLoss& loss) {
                lost[id] = loss.death_text();
                EXPECT_FALSE(loss.timed_out);
              }});
    EXPECT_EQ(got[0], (std::vector<std::string>{"2.0", "2.1"}));
    EXPECT_EQ(got.count(1), 0u);
    EXPECT_EQ(got[2], (std::vector<std::string>{"3.0", "3.1", "3.2"}));
    EXPECT_EQ(got[4], (std::vector<std::string>{"1.0"}));
    ASSERT_EQ(lost.size(), 1u);
    EXPECT_EQ(lost[3], "signal 9 (Killed)");
  }
  EXPECT_TRUE(child_processes().empty());  // every worker reaped
}

TEST(SweepWorkerPool, AJobSilentPastTheTimeoutIsKilledAndAHugeTimeoutDoesNotOverflow) {
  WorkerPool pool({2u, 0.2}, test_work());
  pool.submit("hang");
  pool.submit("2");
  std::vector<std::string> lines;
  std::vector<bool> timed_out;
  const auto start = std::chrono::steady_clock::now();
  pool.run({[&](std::size_t, const std::string& l) { lines.push_back(l); },
            [&](std::size_t id, const WorkerLoss& loss) {
              EXPECT_EQ(id, 0u);
              timed_out.push_back(loss.timed_out);
            }});
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 10.0);
  EXPECT_EQ(lines, (std::vector<std::string>{"2.0", "2.1"}));
  EXPECT_EQ(timed_out, (std::vector<bool>{true}));
  // 1e10 s is 1e19 ns, beyond a 64-bit nanosecond clock: no deadline rather than one in the past.
  const auto now = std::chrono::steady_clock::now();
  EXPECT_EQ(deadline_after(now, 1e10), std::chrono::steady_clock::time_point::max());
  EXPECT_EQ(deadline_after(now, std::numeric_limits<double>::infinity()), std::chrono::steady_clock::time_point::max());
  EXPECT_EQ(deadline_after(now, 1.5) - now, std::chrono::milliseconds(1500));
}

TEST(SweepLineReader, LinesTheirEndsAndTheLimits) {
  LineReader in = LineReader::from_text("a\n\nbc\nd", "t");
  std::string line;
  std::vector<std::string> got;
  std::vector<bool> complete;
  std::vector<std::uintmax_t> bytes;
  while (in.next(line)) {
    got.push_back(line);
    complete.push_back(in.complete());
    bytes.push_back(in.complete_bytes());
  }
  EXPECT_EQ(got, (std::vector<std::string>{"a", "", "bc", "d"}));
  EXPECT_EQ(complete, (std::vector<bool>{true, true, true, false}));
  EXPECT_EQ(bytes, (std::vector<std::uintmax_t>{2, 3, 6, 6}));
  LineLimits tight;
  tight.max_line_bytes = 3;
  LineReader longer = LineReader::from_text("abc\nabcd\n", "t", tight);
  EXPECT_TRUE(longer.next(line));
  EXPECT_THROW(longer.next(line), InputError);
  tight.max_bytes = 4;
  EXPECT_THROW(LineReader::from_text("abcde", "t", tight), InputError);
  // Not a regular file: refused at open, before a read could block.
  const std::string dir = ::testing::TempDir() + "helisynth_lines_" + std::to_string(getpid());
  std::filesystem::create_directories(dir);
  ASSERT_EQ(::mkfifo((dir + "/fifo").c_str(), 0600), 0);
  EXPECT_THROW(LineReader::open(dir + "/fifo"), InputError);
  EXPECT_THROW(LineReader::open(dir), InputError);
  std::filesystem::remove_all(dir);
}

// ------------------------------------------------------------------------------------------
// The output file: --resume never changes a file that is not this sweep's, one writer at a
// time, limits on everything a user or a file can make large

// One file per case, each left byte-identical by a refused --resume.
TEST_F(SweepCli, ResumeLeavesAFileThatIsNotThisSweepsExactlyAsItWas) {
  ASSERT_EQ(run("sweep " + kPaper + kGrid + " -o " + path("mine.jsonl")).code, 0);
  ASSERT_EQ(run("sweep " + kPaper + kGrid + " -o " + path("mine.csv")).code, 0);
  const std::vector<std::string> jl = lines(slurp(path("mine.jsonl")));
  const std::vector<std::string> cl = lines(slurp(path("mine.csv")));
  ASSERT_EQ(jl.size(), 9u);
  ASSERT_EQ(cl.size(), 10u);  // "# header", column names, 8 rows
  // The same grid on another problem: the same CSV columns, another sweep.
  json other = read_json_file(kPaper);
  other["lmi"]["radius"] = 1e6;
  {
    std::ofstream f(path("other.json"));
    f << other.dump();
  }
  ASSERT_EQ(run("sweep " + path("other.json") + kGrid + " -o " + path("other.csv")).code, 0);
  ASSERT_EQ(run("sweep " + path("other.json") + kGrid + " -o " + path("other.jsonl")).code, 0);
  auto join = [](const std::vector<std::string>& v, std::size_t n) {
    std::string s;
    for (std::size_t i = 0; i < n; ++i) s += v[i] + "\n";
    return s;
  };
  std::string dup_csv = join(cl, 4) + cl[3] + "\n";
  std::string long_index = cl[2];
  long_index.replace(0, 1, "12345678901234567890123");
  struct Case {
    const char* name;
    std::string text;
    const char* ext;
    const char* why;
  };
  const std::vector<Case> cases{
      {"no newline", "a foreign file without a newline", ".jsonl", "no complete sweep header"},
      {"no newline csv", "x,y", ".csv", "no complete sweep header"},
      {"another sweep, torn", slurp(path("other.jsonl")).substr(0, 700), ".jsonl", "another sweep"},
      {"another problem's CSV", slurp(path("other.csv")), ".csv", "another sweep"},
      {"a CSV without the digest line", join(cl, 10).substr(cl[0].size() + 1), ".csv", "'# {sweep header}'"},
      {"a garbage record, then a torn one", join(jl, 3) + "{\"index\": \"x\"}\n" + jl[3].substr(0, 9), ".jsonl",
       ":4: not a record"},
      {"a duplicated record", join(jl, 4) + jl[2] + "\n", ".jsonl", ":5: index 1 is recorded twice"},
      {"a duplicated CSV row", dup_csv, ".csv", ":5: index 1 is recorded twice"},
      {"a 23-digit CSV index", join(cl, 2) + long_index + "\n", ".csv", "12345678901234567890123 outside the grid"},
  };
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const Case& c = cases[i];
    const std::string out = path("case" + std::to_string(i) + c.ext);
    {
      std::ofstream f(out, std::ios::binary);
      f << c.text;
    }
    const CliRun r = run("sweep " + kPaper + kGrid + " --resume -o " + out);
    EXPECT_EQ(r.code, 2) << c.name << ": " << r.err;
    EXPECT_EQ(lines(r.err).size(), 1u) << c.name << ": " << r.err;
    EXPECT_NE(r.err.find(c.why), std::string::npos) << c.name << ": " << r.err;
    EXPECT_EQ(r.err.find("internal error"), std::string::npos) << c.name << ": " << r.err;
    EXPECT_EQ(slurp(out), c.text) << c.name;
  }
  // A torn start of this sweep's own header starts over (what an interrupted first write leaves).
  const std::string torn = path("torn.csv");
  {
    std::ofstream f(torn, std::ios::binary);
    f << cl[0].substr(0, 30);
  }
  ASSERT_EQ(run("sweep " + kPaper + kGrid + " --resume -o " + torn).code, 0);
  EXPECT_EQ(lines(slurp(torn)).size(), 10u);
  EXPECT_EQ(lines(slurp(torn))[0], cl[0]);
}

TEST_F(SweepCli, ASecondWriterOfTheSameOutputIsRefusedAndTheFirstSweepIsWhole) {
  // Held by this process: refused before anything is written.
  const std::string out = path("held.jsonl");
  {
    std::ofstream f(out);
    f << "someone else's\n";
  }
  const int fd = ::open(out.c_str(), O_RDONLY);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX), 0);
  CliRun r = run("sweep " + kPaper + kGrid + " -o " + out);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("another process is writing it"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(out), "someone else's\n");
  ::close(fd);
  // Two sweeps at once: the second is refused, the first writes every record.
  const std::string both = path("both.jsonl");
  const std::string grid = " --vary lmi.M1=0.01:0.3:40 --vary lmi.M2=0.01:0.3:25 -j 1";
  const std::string first = std::string(HELISYNTH_BINARY) + " sweep " + kPaper + grid + " -o " + both +
                            " 2>" + path("first.err") + " & echo $! >" + path("first.pid");
  ASSERT_EQ(std::system(first.c_str()), 0);
  for (int i = 0; i < 200 && lines(slurp(both)).size() < 2; ++i) ::usleep(20000);
  ASSERT_GE(lines(slurp(both)).size(), 2u) << "the first sweep did not start";
  r = run("sweep " + kPaper + grid + " -o " + both);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("another process is writing it"), std::string::npos) << r.err;
  const pid_t pid = static_cast<pid_t>(std::stol(slurp(path("first.pid"))));
  while (::kill(pid, 0) == 0) ::usleep(50000);
  const std::vector<std::string> records = lines(slurp(both));
  ASSERT_EQ(records.size(), 1001u) << slurp(path("first.err"));
  for (std::size_t i = 1; i < records.size(); ++i) EXPECT_EQ(json::parse(records[i])["index"].get<std::size_t>(), i - 1);
}

TEST_F(SweepCli, CertificatesIntoAnUnwritableFolderAreRefusedBeforeAnySolve) {
  const std::string certs = path("certs");
  ASSERT_TRUE(std::filesystem::create_directories(certs));
  std::filesystem::permissions(certs, std::filesystem::perms::owner_read | std::filesystem::perms::owner_exec |
                                          std::filesystem::perms::group_read | std::filesystem::perms::group_exec |
                                          std::filesystem::perms::others_read | std::filesystem::perms::others_exec);
  std::filesystem::permissions(dir_, std::filesystem::perms::all);  // stdout and stderr for nobody
  // root writes anywhere: then run as nobody, for whom the folder (root's, 0555) is read-only.
  const std::string as = ::geteuid() == 0 ? "setpriv --reuid=65534 --regid=65534 --clear-groups " : "";
  // nobody must reach the binary and the problem whatever the checkout's permissions (a clone
  // in a mktemp -d folder is 0700): run copies from the test's own world-readable folder.
  const std::string binary = path("helisynth"), problem = path("paper.json");
  std::filesystem::copy_file(HELISYNTH_BINARY, binary);
  std::filesystem::copy_file(kPaper, problem);
  std::filesystem::permissions(binary, std::filesystem::perms::all);
  std::filesystem::permissions(problem, std::filesystem::perms::all);
  const std::string cmd = as + binary + " sweep " + problem + kGrid + " --certs " + certs + " >" + path("o") +
                          " 2>" + path("e");
  const int status = std::system(cmd.c_str());
  EXPECT_EQ(WEXITSTATUS(status), 2) << slurp(path("e"));
  EXPECT_NE(slurp(path("e")).find("--certs: cannot write in " + certs), std::string::npos) << slurp(path("e"));
  EXPECT_EQ(slurp(path("o")), "");
  EXPECT_TRUE(std::filesystem::is_empty(certs));
}

TEST_F(SweepCli, GridsFrontierGridsAndMergeHeadersAreBoundedByMaxPoints) {
  CliRun r = run("sweep " + kPaper + " --vary lmi.M2=0:1:1000000000000 -o " + path("big.jsonl"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--max-points"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(path("big.jsonl")));
  // 4 x 3 = 12 points: over a cap of 11, within one of 12.
  r = run("sweep " + kPaper + " --vary lmi.M1=0:0.3:4 --vary lmi.M2=0.1,0.2,0.3 --check --max-points 11");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("the grid of 12 points is over the limit of 11"), std::string::npos) << r.err;
  r = run("sweep " + kPaper + " --vary lmi.M1=0:0.3:4 --vary lmi.M2=0.1,0.2,0.3 --check --max-points 12");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("12 points"), std::string::npos) << r.out;
  r = run("frontier " + kPaper + " --scale lmi.M2 --grid 100000000");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--max-points"), std::string::npos) << r.err;

  // Merge headers: every field checked for its type and range, named in a one-line exit 2.
  ASSERT_EQ(run("sweep " + kPaper + " --vary lmi.M2=0.1,0.2 -o " + path("s.jsonl")).code, 0);
  const std::vector<std::string> s = lines(slurp(path("s.jsonl")));
  const json header = json::parse(s[0]);
  const std::vector<std::pair<std::string, json>> edits{
      {"points", 1e10},  {"points", 10000000000ULL}, {"points", -1},   {"points", "2"},
      {"points", 3},     {"zip", "no"},              {"shard", "0/1"}, {"shard", json::array({1, 1})},
      {"axes", json::object()}, {"sweep_sha256", 7}, {"warm_block", 0}, {"helisynth_sweep", 2}};
  for (const auto& [field, value] : edits) {
    json h = header;
    h[field] = value;
    {
      std::ofstream f(path("bad.jsonl"));
      f << h.dump() << "\n" << s[1] << "\n" << s[2] << "\n";
    }
    r = run("merge " + path("bad.jsonl"));
    EXPECT_EQ(r.code, 2) << field << " = " << value << ": " << r.err;
    EXPECT_NE(r.err.find("field \"" + field + "\""), std::string::npos) << field << " = " << value << ": " << r.err;
    EXPECT_EQ(lines(r.err).size(), 1u) << r.err;
  }
  r = run("merge " + path("s.jsonl") + " --max-points 1");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--max-points"), std::string::npos) << r.err;
  EXPECT_EQ(run("merge " + path("s.jsonl") + " --max-points 2").code, 0);
}

TEST_F(SweepCli, AHugeTimeoutChangesNoRecord) {
  ASSERT_EQ(run("sweep " + kPaper + kGrid + " -o " + path("plain.jsonl")).code, 0);
  const CliRun r = run("sweep " + kPaper + kGrid + " --timeout 1e10 -o " + path("long.jsonl"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(stable_lines(slurp(path("long.jsonl"))).size(), 9u);
  // The timeout is part of the sweep's identity (header), the records are the same.
  std::vector<std::string> a = stable_lines(slurp(path("plain.jsonl"))), b = stable_lines(slurp(path("long.jsonl")));
  a.erase(a.begin());
  b.erase(b.begin());
  EXPECT_EQ(a, b);
}

}  // namespace
}  // namespace helisynth
