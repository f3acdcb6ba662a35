// The JSON layer: certificates survive a save and reload in every field, the one certificate
// reader rejects what the schema or the shapes forbid, the Eigen serializer writes the schemas'
// forms, every enum name table matches the schemas' enum lists, and the CLI's certificate
// reading and `synth --json` summary.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>
#include <string>

#include <sys/wait.h>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "helisynth/certificate.hpp"
#include "helisynth/closed_loop.hpp"
#include "helisynth/error.hpp"
#include "helisynth/json.hpp"
#include "helisynth/lmi.hpp"
#include "helisynth/problem.hpp"
#include "helisynth/solve.hpp"
#include "support/cli.hpp"

namespace helisynth {
namespace {

using nlohmann::json;

std::string source_path(const std::string& rel) { return std::string(HELISYNTH_SOURCE_DIR) + "/" + rel; }

json read_json(const std::string& file) {
  std::ifstream in(file);
  return json::parse(in);
}

// Through text, as a file would be.
Certificate reload(const Certificate& c) { return certificate_from_json(json::parse(to_json(c).dump(2))); }

void expect_same(const SimulationSummary& a, const SimulationSummary& b) {
  EXPECT_EQ(a.constraints_held, b.constraints_held);
  EXPECT_EQ(a.max_e1_ratio, b.max_e1_ratio);
  EXPECT_EQ(a.max_e2_ratio, b.max_e2_ratio);
  EXPECT_EQ(a.max_abs_u, b.max_abs_u);
  EXPECT_EQ(a.final_abs_e1, b.final_abs_e1);
  EXPECT_EQ(a.final_abs_x2til, b.final_abs_x2til);
  EXPECT_EQ(a.max_lipschitz_ratio, b.max_lipschitz_ratio);
  EXPECT_EQ(a.max_rate_ratio, b.max_rate_ratio);
  EXPECT_EQ(a.t_end, b.t_end);
  EXPECT_EQ(a.samples, b.samples);
  EXPECT_EQ(a.integration.method, b.integration.method);
  EXPECT_EQ(a.integration.rtol, b.integration.rtol);
  EXPECT_EQ(a.integration.atol, b.integration.atol);
  EXPECT_EQ(a.integration.step, b.integration.step);
  EXPECT_EQ(a.integration.steps, b.integration.steps);
  EXPECT_EQ(a.integration.rejected_steps, b.integration.rejected_steps);
  EXPECT_EQ(a.integration.max_error_estimate, b.integration.max_error_estimate);
  ASSERT_EQ(a.failure.has_value(), b.failure.has_value());
  if (a.failure) {
    EXPECT_EQ(a.failure->time, b.failure->time);
    EXPECT_EQ(a.failure->channel, b.failure->channel);
    EXPECT_EQ(a.failure->kind, b.failure->kind);
    EXPECT_EQ(a.failure->reason, b.failure->reason);
  }
}

// Every member of Certificate, Decision, Gains, SolveInfo and DualBlock, compared exactly.
void expect_same(const Certificate& a, const Certificate& b) {
  EXPECT_EQ(a.format_version, b.format_version);
  EXPECT_EQ(a.tool_version, b.tool_version);
  EXPECT_EQ(a.problem, b.problem);
  EXPECT_EQ(a.problem_sha256, b.problem_sha256);
  EXPECT_EQ(a.status, b.status);
  EXPECT_EQ(a.objective, b.objective);
  EXPECT_EQ(a.t, b.t);
  EXPECT_EQ(a.t_lower, b.t_lower);
  EXPECT_EQ(a.lmi_data.M1, b.lmi_data.M1);
  EXPECT_EQ(a.lmi_data.M2, b.lmi_data.M2);
  EXPECT_EQ(a.lmi_data.rates, b.lmi_data.rates);
  EXPECT_EQ(a.decision.P1, b.decision.P1);
  EXPECT_EQ(a.decision.P2, b.decision.P2);
  EXPECT_EQ(a.decision.P3, b.decision.P3);
  EXPECT_EQ(a.decision.X, b.decision.X);
  EXPECT_EQ(a.decision.Y, b.decision.Y);
  EXPECT_EQ(a.decision.gamma, b.decision.gamma);
  EXPECT_EQ(a.epsilon_count, b.epsilon_count);
  for (int i = 0; i < a.epsilon_count; ++i) EXPECT_EQ(a.decision.epsilon[static_cast<std::size_t>(i)], b.decision.epsilon[static_cast<std::size_t>(i)]);
  EXPECT_EQ(a.lmi_data.form, b.lmi_data.form);
  EXPECT_EQ(a.lmi_data.delta, b.lmi_data.delta);
  EXPECT_EQ(a.lmi_data.attitude, b.lmi_data.attitude);
  EXPECT_EQ(a.gains.L1, b.gains.L1);
  EXPECT_EQ(a.gains.L2, b.gains.L2);
  EXPECT_EQ(a.block_names, b.block_names);
  EXPECT_EQ(a.lambda_max, b.lambda_max);
  EXPECT_EQ(a.solver.outer_iterations, b.solver.outer_iterations);
  EXPECT_EQ(a.solver.newton_iterations, b.solver.newton_iterations);
  EXPECT_EQ(a.solver.mu, b.solver.mu);
  EXPECT_EQ(a.solver.gap, b.solver.gap);
  EXPECT_EQ(a.solver.newton_decrement, b.solver.newton_decrement);
  EXPECT_EQ(a.solver.reason, b.solver.reason);
  EXPECT_EQ(a.solver.reduced, b.solver.reduced);
  EXPECT_EQ(a.solver.seconds, b.solver.seconds);
  EXPECT_EQ(a.solver.engine, b.solver.engine);
  EXPECT_EQ(a.solver.message, b.solver.message);
  ASSERT_EQ(a.dual.size(), b.dual.size());
  for (std::size_t k = 0; k < a.dual.size(); ++k) {
    EXPECT_EQ(a.dual[k].name, b.dual[k].name);
    EXPECT_EQ(a.dual[k].Z, b.dual[k].Z);
  }
  ASSERT_EQ(a.replay.has_value(), b.replay.has_value());
  if (a.replay) expect_same(*a.replay, *b.replay);
}

// A certificate with every field set to a value distinct from its default and from the others
// (random matrices, awkward doubles), so that a field dropped by the writer or the reader shows.
Certificate synthetic_certificate(SolveStatus status) {
  std::srand(7);  // Eigen's Random() draws from rand(); seeded for a reproducible test
  const int n = 3;
  Certificate c;
  c.tool_version = "9.8.7-test";
  c.problem = {{"name", "synthetic"}, {"lmi", {{"M1", 0.1}}}};
  c.problem_sha256 = std::string(64, 'a');
  c.status = status;
  c.objective = Objective::AnalyticCenter;
  c.t = -0.1 / 3.0;
  c.t_lower = -1.0 / 7.0;
  c.lmi_data.M1 = 0.0;
  c.lmi_data.M2 = 0.032511472184533;
  if (status == SolveStatus::Feasible) c.lmi_data.rates = Eigen::Vector3d(0.35, 0.3, 0.5);
  c.decision.P1 = Eigen::MatrixXd::Random(n, n);
  c.decision.P2 = Eigen::MatrixXd::Random(n, n);
  c.decision.P3 = Eigen::MatrixXd::Random(n, n);
  c.decision.X = Eigen::MatrixXd::Random(n, n);
  c.decision.Y = Eigen::MatrixXd::Random(n, n);
  c.decision.gamma = 0.7071067811865476;
  c.decision.epsilon = {1.5, 2.25e-3, 3.0e5, 4.1, 5.0 / 3.0, 6.02e23};
  if (status == SolveStatus::Feasible) {
    c.gains.L1 = Eigen::MatrixXd::Random(n, n);
    c.gains.L2 = Eigen::MatrixXd::Random(n, n);
  }
  c.block_names = {"M", "P", "eps3-min"};
  c.lambda_max = {-1e-300, 2.5, -0.125};
  c.solver.outer_iterations = 17;
  c.solver.newton_iterations = 463;
  c.solver.mu = 1.25e-11;
  c.solver.gap = 3.75e-9;
  c.solver.newton_decrement = 8.998e-06;
  c.solver.reason = status == SolveStatus::Inaccurate ? SolveReason::GapTooWide : SolveReason::Decided;
  c.solver.reduced = true;
  c.solver.seconds = 0.0123;
  c.solver.engine = "Ipopt 3.14.test";
  c.solver.message = "duality gap below tolerance";
  if (status == SolveStatus::Infeasible) {
    c.dual.push_back({"M", Eigen::MatrixXd::Random(2, 2)});
    c.dual.push_back({"gamma", Eigen::MatrixXd::Constant(1, 1, 0.375)});
  }
  if (status == SolveStatus::Feasible) {
    SimulationSummary s;
    s.constraints_held = false;
    s.max_e1_ratio = Eigen::Vector4d(0.1, 0.2, 0.3, 1.0000000000000002);
    s.max_e2_ratio = Eigen::Vector4d(0.5, 0.6, 0.7, 0.8);
    s.max_abs_u = Eigen::Vector4d(9.81, 1e-3, 2e-3, 3e-3);
    s.final_abs_e1 = Eigen::Vector4d(1e-9, 2e-9, 3e-9, 4e-9);
    s.final_abs_x2til = Eigen::Vector4d(5e-9, 6e-9, 7e-9, 8e-9);
    s.max_lipschitz_ratio = 11.5;
    s.max_rate_ratio = Eigen::Vector3d(0.25, 0.5, 0.75);
    s.t_end = 3.25;
    s.samples = 6501;
    s.integration.method = Integrator::Rk4;
    s.integration.rtol = 1e-6;
    s.integration.atol = 1e-8;
    s.integration.step = 5e-4;
    s.integration.steps = 6500;
    s.integration.rejected_steps = 0;
    s.integration.max_error_estimate = 0.125;
    s.failure = Failure{3.25, "psi", FailureKind::Constraint, "|e1| = 1.0000000000000002 >= kb1 = 1"};
    c.replay = s;
  }
  return c;
}

TEST(CertificateRoundTrip, SyntheticFeasibleWithReplaySurvivesEveryField) {
  const Certificate c = synthetic_certificate(SolveStatus::Feasible);
  const Certificate back = reload(c);
  expect_same(c, back);
  EXPECT_EQ(back.solver.newton_decrement, 8.998e-06);  // was lost (read back as 0)
}

TEST(CertificateRoundTrip, SyntheticInfeasibleWithDualBlocksSurvivesEveryField) {
  const Certificate c = synthetic_certificate(SolveStatus::Infeasible);
  expect_same(c, reload(c));
}

TEST(CertificateRoundTrip, SavedTwiceGivesTheSameText) {
  for (SolveStatus s : {SolveStatus::Feasible, SolveStatus::Infeasible, SolveStatus::Inaccurate}) {
    const json once = to_json(synthetic_certificate(s));
    EXPECT_EQ(to_json(certificate_from_json(once)), once) << to_string(s);
  }
}

TEST(CertificateRoundTrip, SolvedDefaultProblemWithReplay) {
  const Problem p = load_problem_file(source_path("problems/default.json"));
  const Lmi lmi = build_lmi(p.lmi);
  const Certificate c = make_certificate(p, lmi, p.lmi.objective, solve_lmi(lmi, p.lmi.objective));
  ASSERT_EQ(c.status, SolveStatus::Feasible);
  ASSERT_TRUE(c.replay.has_value());
  EXPECT_GT(c.solver.newton_decrement, 0.0);
  expect_same(c, reload(c));
}

TEST(CertificateRoundTrip, SolvedPaperProblemWithDualBlocks) {
  const Problem p = load_problem_file(source_path("problems/aerospace2023.json"));
  const Lmi lmi = build_lmi(p.lmi);
  const Certificate c = make_certificate(p, lmi, p.lmi.objective, solve_lmi(lmi, p.lmi.objective));
  ASSERT_EQ(c.status, SolveStatus::Infeasible);
  ASSERT_EQ(c.dual.size(), lmi.blocks.size());
  expect_same(c, reload(c));
}

std::string error_of(const json& j) {
  try {
    certificate_from_json(j);
  } catch (const InputError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(CertificateReader, RejectsWhatTheSchemaOrTheShapesForbid) {
  const json good = to_json(synthetic_certificate(SolveStatus::Feasible));
  json j = good;
  j.erase("solver");
  EXPECT_EQ(error_of(j).rfind("/: ", 0), 0u) << error_of(j);  // schema: required member missing
  j = good;
  j["variables"]["P2"] = {{1.0, 2.0}, {3.0, 4.0}};
  EXPECT_EQ(error_of(j).rfind("/variables/P2: must be 3 x 3", 0), 0u) << error_of(j);
  j = good;
  j["variables"]["X"][1] = {1.0, 2.0};
  EXPECT_EQ(error_of(j).rfind("/variables/X/1: expected an array of 3 numbers", 0), 0u) << error_of(j);
  j = good;
  j["replay"]["max_e1_ratio"][2] = "big";
  EXPECT_EQ(error_of(j).rfind("/replay/max_e1_ratio/2: ", 0), 0u) << error_of(j);
  j = good;
  j["replay"]["failure"].erase("reason");
  EXPECT_EQ(error_of(j).rfind("/replay/failure: ", 0), 0u) << error_of(j);
  j = good;
  j["status"] = "almost";
  EXPECT_EQ(error_of(j).rfind("/status: ", 0), 0u) << error_of(j);
  j = good;
  j["format_version"] = 3;
  EXPECT_EQ(error_of(j), "/format_version: unsupported format version 3 (this helisynth reads 1 and 2)");
  EXPECT_EQ(error_of(json::array()), "/: a certificate is a JSON object, got array");
  EXPECT_EQ(error_of(read_json(source_path("problems/default.json"))).rfind("/format: not a helisynth certificate", 0), 0u);
  j = to_json(synthetic_certificate(SolveStatus::Infeasible));
  j["dual"]["blocks"][0]["Z"] = {{1.0, 0.0, 0.0}, {0.0, 1.0, 0.0}};
  EXPECT_EQ(error_of(j), "/dual/blocks/0/Z: must be square");
}

TEST(EigenJson, VectorsAreFlatArraysAndMatricesArraysOfRows) {
  Eigen::Matrix<double, 2, 3> M;
  M << 1, 2, 3, 4, 5, 6.5;
  EXPECT_EQ(json(M), json::parse("[[1.0, 2.0, 3.0], [4.0, 5.0, 6.5]]"));
  EXPECT_EQ(json(Eigen::Vector4d(1, -2, 0.25, 8)), json::parse("[1.0, -2.0, 0.25, 8.0]"));
  const Eigen::MatrixXd D = json::parse("[[1, 2], [3, 4], [5, 6]]").get<Eigen::MatrixXd>();
  ASSERT_EQ(D.rows(), 3);
  ASSERT_EQ(D.cols(), 2);
  EXPECT_EQ(D(2, 0), 5.0);
  EXPECT_EQ(D(0, 1), 2.0);
  EXPECT_THROW(json::parse("[1, 2, 3]").get<Eigen::Vector4d>(), InputError);
  EXPECT_THROW(json::parse("[[1, 2], [3]]").get<Eigen::MatrixXd>(), InputError);
}

// The enum names are also written in the schemas (the format's documentation); both must agree.
std::set<std::string> schema_enum(const std::string& schema_file, const std::string& pointer) {
  const json e = read_json(source_path(schema_file)).at(json::json_pointer(pointer));
  return {e.begin(), e.end()};
}

template <typename E>
std::set<std::string> table_names() {
  std::set<std::string> out;
  for (const auto& entry : EnumNames<E>::table) {
    out.insert(entry.second);
    EXPECT_TRUE(enum_from_name<E>(entry.second) == entry.first) << entry.second;
    EXPECT_STREQ(enum_name(entry.first), entry.second);
  }
  return out;
}

TEST(EnumNames, MatchTheSchemas) {
  const std::string problem = "schemas/problem.schema.json", cert = "schemas/certificate.schema.json";
  EXPECT_EQ(table_names<SolveStatus>(), schema_enum(cert, "/properties/status/enum"));
  EXPECT_EQ(table_names<Objective>(), schema_enum(cert, "/properties/objective/enum"));
  const json p = read_json(source_path(problem));
  // Find each enum in the problem schema by the property that carries it, wherever it sits.
  auto enum_of = [&](const std::string& key) {
    std::set<std::string> out;
    std::function<void(const json&)> walk = [&](const json& node) {
      if (node.is_object()) {
        for (auto it = node.begin(); it != node.end(); ++it) {
          if (it.key() == key && it->is_object()) {
            std::function<void(const json&)> collect = [&](const json& s) {
              if (s.is_object() && s.contains("enum"))
                for (const auto& v : s.at("enum")) out.insert(v.get<std::string>());
              if (s.is_object())
                for (const char* k : {"oneOf", "anyOf"})
                  if (s.contains(k))
                    for (const auto& alt : s.at(k)) collect(alt);
            };
            collect(*it);
          }
          walk(*it);
        }
      } else if (node.is_array()) {
        for (const auto& v : node) walk(v);
      }
    };
    walk(p);
    return out;
  };
  EXPECT_EQ(table_names<Objective>(), enum_of("objective"));
  EXPECT_EQ(table_names<LmiLayout>(), enum_of("layout"));
  EXPECT_EQ(table_names<Law>(), enum_of("law"));
  EXPECT_EQ(table_names<ObserverInit>(), enum_of("observer_init"));
  EXPECT_EQ(to_string(Objective::MaxDecay), std::string("max-decay"));
  EXPECT_EQ(to_string(SolveStatus::Inaccurate), std::string("inaccurate"));
  EXPECT_EQ(json(Integrator::Dopri5), json("dopri5"));
}

#ifdef HELISYNTH_BINARY
using test::run_status;

std::string temp(const std::string& name) { return ::testing::TempDir() + "/test_certificate_" + name; }

// Reference value from the cvxopt solver (tests/data/reference_tstar.json).
double reference_tstar(const std::string& name) {
  const json table = read_json(source_path("tests/data/reference_tstar.json"));
  for (const auto& c : table.at("cases"))
    if (c.at("name") == name) return c.at("t_star").get<double>();
  ADD_FAILURE() << "no reference case " << name;
  return 0.0;
}

TEST(Cli, SynthJsonSummaryHasTheDocumentedKeysAndAgreesWithTheCertificate) {
  const std::string cert = temp("default.cert.json"), out = temp("synth.json");
  ASSERT_EQ(run_status("synth " + source_path("problems/default.json") + " -o " + cert + " --json -q > " + out), 0);
  const json s = read_json(out);
  std::set<std::string> keys;
  for (auto it = s.begin(); it != s.end(); ++it) keys.insert(it.key());
  // README, "synth": the documented --json keys.
  EXPECT_EQ(keys, (std::set<std::string>{"status", "t", "L1", "L2", "gamma", "epsilon", "form", "M1", "M2",
                                         "delta", "lambda_max", "reason", "iterations", "seconds", "certificate",
                                         "replay", "hint"}));
  EXPECT_EQ(s.at("form"), "paper");
  EXPECT_TRUE(s.at("delta").is_null());
  EXPECT_TRUE(s.at("hint").is_null());  // feasible: nothing to recover from
  EXPECT_EQ(s.at("replay").at("constraints_held"), true);
  EXPECT_EQ(s.at("status"), "feasible");
  EXPECT_NEAR(s.at("t").get<double>(), reference_tstar("default_problem_n4_corrected"), 1e-6);
  EXPECT_EQ(s.at("certificate"), cert);
  const Certificate c = load_certificate_file(cert);
  EXPECT_EQ(s.at("t").get<double>(), c.t);
  EXPECT_EQ(s.at("L1").get<Eigen::MatrixXd>(), c.gains.L1);
  EXPECT_EQ(s.at("L2").get<Eigen::MatrixXd>(), c.gains.L2);
  EXPECT_EQ(s.at("gamma").get<double>(), c.decision.gamma);
  EXPECT_EQ(s.at("reason"), "decided");
  EXPECT_EQ(s.at("M1").get<double>(), 0.01);  // problems/default.json
  EXPECT_EQ(s.at("M2").get<double>(), 0.01);
  EXPECT_EQ(s.at("epsilon").get<std::vector<double>>(),
            std::vector<double>(c.decision.epsilon.begin(), c.decision.epsilon.begin() + 6));
  EXPECT_EQ(s.at("iterations").get<int>(), c.solver.newton_iterations);
  ASSERT_EQ(s.at("lambda_max").size(), c.block_names.size());
  for (std::size_t k = 0; k < c.block_names.size(); ++k)
    EXPECT_EQ(s.at("lambda_max").at(c.block_names[k]).get<double>(), c.lambda_max[k]);

  // An infeasible problem: no gains, exit 1.
  const std::string paper = temp("paper.cert.json"), paper_out = temp("paper_synth.json");
  ASSERT_EQ(run_status("synth " + source_path("problems/aerospace2023.json") + " -o " + paper + " --json -q > " + paper_out), 1);
  const json q = read_json(paper_out);
  EXPECT_EQ(q.at("status"), "infeasible");
  EXPECT_TRUE(q.at("L1").is_null());
  EXPECT_TRUE(q.at("L2").is_null());
}

TEST(Cli, SimulateReadsGainsAndEpsFromARealCertificate) {
  const std::string cert = temp("gains.cert.json");
  ASSERT_EQ(run_status("synth " + source_path("problems/default.json") + " -o " + cert + " -q --no-replay"), 0);
  const std::string out = temp("simulate.json");
  // The certificate's gains replace the replay problem's published ones (a warning says the
  // certificate is for another problem).
  const int code = run_status("simulate " + source_path("problems/paper-gains-replay.json") + " --cert " + cert +
                           " --json > " + out + " 2>/dev/null");
  const Certificate c = load_certificate_file(cert);
  const Problem p = load_problem_file(source_path("problems/paper-gains-replay.json"));
  const SimulationSummary direct =
      simulate(make_closed_loop_spec(p, c.gains.L1, c.gains.L2, c.decision.epsilon[0], c.decision.epsilon[1]),
               SimulationSettings{});
  EXPECT_EQ(code, direct.constraints_held ? 0 : 1);
  const SimulationSummary via_cli = summary_from_json(read_json(out));
  EXPECT_EQ(via_cli.max_e2_ratio, direct.max_e2_ratio);
  EXPECT_EQ(via_cli.integration.steps, direct.integration.steps);

  // A hand-made file with only gains is not a certificate; an infeasible one has no gains.
  const std::string partial = temp("partial.cert.json");
  std::ofstream(partial) << json{{"gains", {{"L1", c.gains.L1}, {"L2", c.gains.L2}}}};
  EXPECT_EQ(run_status("simulate " + source_path("problems/paper-gains-replay.json") + " --cert " + partial +
                    " >/dev/null 2>&1"),
            2);
  const std::string paper = temp("paper_gains.cert.json");
  ASSERT_EQ(run_status("synth " + source_path("problems/aerospace2023.json") + " -o " + paper + " -q"), 1);
  EXPECT_EQ(run_status("simulate " + source_path("problems/paper-gains-replay.json") + " --cert " + paper +
                    " >/dev/null 2>&1"),
            2);
}

TEST(Cli, EnumOptionsTakeTheTableNamesOnly) {
  const std::string problem = source_path("problems/paper-gains-replay.json");
  EXPECT_EQ(run_status("simulate " + problem + " --law quadratic --integrator dopri5 >/dev/null 2>&1"), 1);
  EXPECT_EQ(run_status("simulate " + problem + " --integrator euler >/dev/null 2>&1"), 2);
  EXPECT_EQ(run_status("simulate " + problem + " --law lqr >/dev/null 2>&1"), 2);
  // CLI11's CheckedTransformer alone would also take the enum's integer code.
  EXPECT_EQ(run_status("simulate " + problem + " --law 1 >/dev/null 2>&1"), 2);
  EXPECT_EQ(run_status("simulate " + problem + " --integrator 0 >/dev/null 2>&1"), 2);
  EXPECT_EQ(run_status("synth " + problem + " --objective fastest -o " + temp("x.json") + " >/dev/null 2>&1"), 2);
}
#endif

}  // namespace
}  // namespace helisynth
