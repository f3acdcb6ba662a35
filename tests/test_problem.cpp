// Problem files: the bundled paper example, every rejection fixture, the digest, and robustness
// against arbitrary JSON.
#include <gtest/gtest.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "helisynth/error.hpp"
#include "helisynth/json_io.hpp"
#include "helisynth/problem.hpp"

namespace helisynth {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

const std::string kSourceDir = HELISYNTH_SOURCE_DIR;
const std::string kBundled = kSourceDir + "/problems/aerospace2023.json";
const std::string kBadDir = kSourceDir + "/tests/data/bad";
const std::string kGoodDir = kSourceDir + "/tests/data/good";

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

// Runs `load` and returns the InputError it throws; fails the test if it throws nothing.
InputError expect_input_error(const std::function<void()>& load) {
  try {
    load();
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "expected an InputError";
  return InputError("<none>", "<none>");
}

// ---------------------------------------------------------------------------------------------
// The bundled problem: the paper's numbers as printed (MODEL.md section 6, typed in here from the
// paper, not from the file).

TEST(BundledProblem, FieldsEqualThePrintedNumbers) {
  const Problem p = load_problem_file(kBundled);
  EXPECT_EQ(p.name, "aerospace2023");
  EXPECT_NE(p.description.find("Assumption 1"), std::string::npos);

  EXPECT_EQ(p.airframe.mass, 8.0);
  EXPECT_EQ(p.airframe.gravity, 9.81);
  EXPECT_EQ(p.airframe.inertia, Eigen::Vector3d(0.26, 0.35, 0.29));

  EXPECT_EQ(p.lmi.M1, 0.2);
  EXPECT_EQ(p.lmi.M2, 0.3);
  for (const EpsilonSpec& eps : p.lmi.epsilon) {
    EXPECT_FALSE(eps.free);
    EXPECT_EQ(eps.value, 1.0);
  }
  EXPECT_EQ(p.lmi.objective, Objective::Feasibility);
  EXPECT_EQ(p.lmi.channels, 4);
  EXPECT_EQ(p.lmi.layout, LmiLayout::AsPrinted);

  ASSERT_TRUE(p.controller.has_value());
  EXPECT_EQ(p.controller->law, Law::Blf);
  EXPECT_EQ(p.controller->k1, 2.0);
  EXPECT_EQ(p.controller->k2, 1.5);
  EXPECT_EQ(p.controller->kb1, Eigen::Vector4d(1, 0.5, 0.5, 0.5));
  EXPECT_EQ(p.controller->kb2, Eigen::Vector4d(0.8, 0.3, 0.3, 0.8));

  ASSERT_TRUE(p.scenario.has_value());
  const Scenario& s = *p.scenario;
  // xd(t) = (6, 0.25 sin(0.5 t), 0.2 sin(0.3 t), 0.6 sin(0.4 t))
  const double offset[4] = {6, 0, 0, 0};
  const double amplitude[4] = {0, 0.25, 0.2, 0.6};
  const double frequency[4] = {0, 0.5, 0.3, 0.4};
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(s.reference[i].offset, offset[i]) << i;
    EXPECT_EQ(s.reference[i].amplitude, amplitude[i]) << i;
    EXPECT_EQ(s.reference[i].frequency, frequency[i]) << i;
    EXPECT_EQ(s.reference[i].phase, 0.0) << i;
  }
  Eigen::Matrix<double, 8, 1> x0;
  x0 << 5, 0.3, 0.15, 0.4, 0, 0.8, 0.3, 1;
  EXPECT_EQ(s.initial_state, x0);
  EXPECT_EQ(s.observer_init, ObserverInit::Zero);
  EXPECT_EQ(s.horizon, 20.0);
  EXPECT_EQ(s.step, 0.001);

  ASSERT_TRUE(p.gains.has_value());
  EXPECT_EQ(p.gains->L1, Eigen::MatrixXd(1.3839 * Eigen::Matrix4d::Identity()));
  EXPECT_EQ(p.gains->L2, Eigen::MatrixXd(2.1097 * Eigen::Matrix4d::Identity()));
}

TEST(BundledProblem, DocumentIsTheFileAsGiven) {
  const Problem p = load_problem_file(kBundled);
  EXPECT_EQ(p.document, json::parse(slurp(kBundled)));
}

// The printed example violates Assumption 1 (|e1_h(0)| = |5 - 6| = kb1_h); the loader must accept
// it so that the simulator can detect and report that, not hide the example.
TEST(BundledProblem, AssumptionOneViolationIsLeftToTheSimulator) {
  const Problem p = load_problem_file(kBundled);
  EXPECT_EQ(std::abs(p.scenario->initial_state(0) - p.scenario->reference[0].offset),
            p.controller->kb1(0));
}

// ---------------------------------------------------------------------------------------------
// Rejections: one fixture per defect, the exact JSON pointer and a word of the reason.

struct BadCase {
  const char* file;
  const char* path;
  const char* word;
};

std::ostream& operator<<(std::ostream& out, const BadCase& c) { return out << c.file; }

const BadCase kBadCases[] = {
    {"airframe_gravity_zero", "/airframe/gravity", "> 0"},
    {"airframe_inertia_negative", "/airframe/inertia/1", "> 0"},
    {"airframe_inertia_short", "/airframe/inertia", "3 entries"},
    {"airframe_mass_missing", "/airframe", "\"mass\""},
    {"airframe_mass_negative", "/airframe/mass", "> 0"},
    {"airframe_mass_zero", "/airframe/mass", "> 0"},
    {"airframe_unknown_key", "/airframe/gravty", "unknown key"},
    {"controller_k1_zero", "/controller/k1", "> 0"},
    {"controller_k2_negative", "/controller/k2", "> 0"},
    {"controller_kb1_five", "/controller/kb1", "4 entries"},
    {"controller_kb1_negative", "/controller/kb1/2", "> 0"},
    {"controller_kb2_zero", "/controller/kb2/3", "> 0"},
    {"controller_law_unknown", "/controller/law", "\"quadratic\""},
    {"empty_file", "", "malformed JSON"},
    {"gains_L1_three_rows", "/gains/L1", "4 rows"},
    {"gains_L2_missing", "/gains", "\"L2\""},
    {"gains_L2_short_row", "/gains/L2/2", "4 entries"},
    {"gains_entry_string", "/gains/L1/0/0", "number"},
    {"lmi_M1_missing", "/lmi", "\"M1\""},
    {"lmi_M1_overflow", "/lmi/M1", "finite"},
    {"lmi_M1_string", "/lmi/M1", "number"},
    {"lmi_M2_negative", "/lmi/M2", ">= 0"},
    {"lmi_lipschitz_and_M1", "/lmi/M1", "not both"},
    {"lmi_no_lipschitz_data", "/lmi", "lipschitz"},
    {"lmi_lipschitz_rate_zero", "/lmi/lipschitz/rates/1", "> 0"},
    {"lmi_lipschitz_missing_rates", "/lmi/lipschitz", "\"rates\""},
    {"lmi_lipschitz_two_rates", "/lmi/lipschitz/rates", "3 entries"},
    {"lmi_lipschitz_channels_two", "/lmi/lipschitz", "lmi.channels = 4"},
    {"lmi_channels_float", "/lmi/channels", "integer"},
    {"lmi_channels_not_four_with_controller", "/lmi/channels", "must be 4"},
    {"lmi_channels_zero", "/lmi/channels", ">= 1"},
    {"lmi_epsilon_box_min_above_max", "/lmi/epsilon/min", "min 5 > max 2"},
    {"lmi_epsilon_entry_negative", "/lmi/epsilon/4", "> 0"},
    {"lmi_epsilon_five_entries", "/lmi/epsilon", "6 entries"},
    {"lmi_epsilon_interval_missing_max", "/lmi/epsilon/0", "\"max\""},
    {"lmi_epsilon_min_above_max", "/lmi/epsilon/3/min", "min 5 > max 2"},
    {"lmi_epsilon_min_zero", "/lmi/epsilon/2/min", "> 0"},
    {"lmi_epsilon_string", "/lmi/epsilon", "{min, max}"},
    {"lmi_layout_unknown", "/lmi/layout", "\"as-printed\""},
    {"lmi_margin_negative", "/lmi/margin", ">= 0"},
    {"lmi_missing", "", "\"lmi\""},
    {"lmi_objective_unknown", "/lmi/objective", "\"max-decay\""},
    {"lmi_radius_zero", "/lmi/radius", "> 0"},
    {"malformed_trailing_comma", "", "malformed JSON"},
    {"malformed_truncated", "", "malformed JSON"},
    {"name_number", "/name", "string"},
    {"scenario_horizon_negative", "/scenario/horizon", "> 0"},
    {"scenario_initial_state_extra_entry", "/scenario/initial_state", "8 entries, got 9"},
    {"scenario_initial_state_short", "/scenario/initial_state", "8 entries, got 7"},
    {"scenario_observer_init_missing_x2hat", "/scenario/observer_init", "\"x2hat\""},
    {"scenario_observer_init_unknown", "/scenario/observer_init", "\"alpha\""},
    {"scenario_phi_out_of_domain", "/scenario/initial_state/1", "domain"},
    {"scenario_reference_three", "/scenario/reference", "4 entries"},
    {"scenario_reference_unknown_key", "/scenario/reference/1/amp", "unknown key"},
    {"scenario_step_above_horizon", "/scenario/step", "step 30 > horizon 20"},
    {"scenario_theta_out_of_domain", "/scenario/initial_state/2", "theta"},
    {"scenario_too_many_steps", "/scenario/step", "1e8"},
    {"scenario_without_controller", "/scenario", "controller"},
    {"top_level_array", "", "object"},
    {"top_level_unknown_key", "/foo", "unknown key"},
};

class BadFixture : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadFixture, IsRejectedAtItsPointer) {
  const BadCase& c = GetParam();
  const std::string file = kBadDir + "/" + c.file + ".json";
  ASSERT_TRUE(fs::exists(file)) << file;
  const InputError e = expect_input_error([&] { load_problem_file(file); });
  EXPECT_EQ(e.path(), c.path) << e.what();
  EXPECT_NE(e.reason().find(c.word), std::string::npos) << e.what();
  EXPECT_EQ(e.reason().find('\n'), std::string::npos) << "one line: " << e.what();
}

INSTANTIATE_TEST_SUITE_P(Fixtures, BadFixture, ::testing::ValuesIn(kBadCases),
                         [](const ::testing::TestParamInfo<BadCase>& info) {
                           return std::string(info.param.file);
                         });

TEST(BadFixtures, EveryFileInTheDirectoryHasAnExpectation) {
  std::set<std::string> expected;
  for (const BadCase& c : kBadCases) expected.insert(std::string(c.file) + ".json");
  std::set<std::string> present;
  for (const auto& entry : fs::directory_iterator(kBadDir)) {
    present.insert(entry.path().filename().string());
  }
  EXPECT_EQ(present, expected);
}

TEST(ErrorFormat, PathColonReason) {
  const InputError e =
      expect_input_error([] { load_problem_file(kBadDir + "/controller_kb1_negative.json"); });
  EXPECT_STREQ(e.what(), "/controller/kb1/2: must be > 0, got -0.5");
  const InputError range =
      expect_input_error([] { load_problem_file(kBadDir + "/lmi_epsilon_min_above_max.json"); });
  EXPECT_EQ(range.reason(), "min 5 > max 2");
}

// RFC 6901, section 3: "~" is written "~0" and "/" is written "~1" in a reference token.
TEST(ErrorFormat, PointerTokensAreEscaped) {
  nlohmann::json doc = read_json_file(kSourceDir + "/problems/certified.json");
  doc["airframe"]["a/b~c"] = 1;
  const InputError unknown = expect_input_error([&] { problem_from_json(doc); });
  EXPECT_EQ(unknown.path(), "/airframe/a~1b~0c");
  const InputError duplicate = expect_input_error([] {
    parse_json_text(R"({"airframe": {"x/y": 1, "x/y": 2}})");
  });
  EXPECT_EQ(duplicate.path(), "/airframe/x~1y") << duplicate.what();
}

TEST(ErrorFormat, MalformedJsonNamesTheByte) {
  // 1-based offset of the '}' that follows the stray comma, found here independently.
  const std::string text = slurp(kBadDir + "/malformed_trailing_comma.json");
  std::size_t brace = text.find("0.001,") + 6;
  while (text[brace] == ' ' || text[brace] == '\n') ++brace;
  ASSERT_EQ(text[brace], '}');
  const InputError e =
      expect_input_error([] { load_problem_file(kBadDir + "/malformed_trailing_comma.json"); });
  EXPECT_EQ(e.path(), "");
  EXPECT_EQ(e.reason().rfind("malformed JSON at byte " + std::to_string(brace + 1) + " (line ", 0),
            0u)
      << e.reason();

  // A truncated file fails at end of input, one past its last byte.
  const std::size_t size = fs::file_size(kBadDir + "/malformed_truncated.json");
  const InputError t =
      expect_input_error([] { load_problem_file(kBadDir + "/malformed_truncated.json"); });
  EXPECT_EQ(t.reason().rfind("malformed JSON at byte " + std::to_string(size + 1), 0), 0u)
      << t.reason();
}

TEST(ErrorFormat, UnreadableFile) {
  const std::string missing = kBadDir + "/does-not-exist.json";
  const InputError e = expect_input_error([&] { load_problem_file(missing); });
  EXPECT_EQ(e.path(), "");
  EXPECT_EQ(e.reason(), "cannot read " + missing + ": " + std::strerror(ENOENT));

  const InputError dir = expect_input_error([] { read_json_file(kBadDir); });
  EXPECT_EQ(dir.reason(), "cannot read " + kBadDir + ": " + std::strerror(EISDIR));
}

// ---------------------------------------------------------------------------------------------
// What JSON text cannot hold but a caller's json object can.

json bundled_doc() { return read_json_file(kBundled); }

TEST(NonFinite, NumbersAreRejectedWhereverTheyAre) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const struct {
    const char* pointer;
    double value;
    const char* shown;
  } cases[] = {
      {"/airframe/mass", nan, "NaN"},
      {"/airframe/gravity", inf, "inf"},
      {"/lmi/radius", inf, "inf"},
      {"/lmi/margin", nan, "NaN"},
      {"/lmi/epsilon/5", inf, "inf"},
      {"/controller/kb2/3", inf, "inf"},
      {"/scenario/reference/0/offset", -inf, "-inf"},
      {"/scenario/initial_state/6", nan, "NaN"},
      {"/scenario/horizon", inf, "inf"},
      {"/gains/L1/0/0", nan, "NaN"},
  };
  for (const auto& c : cases) {
    json doc = bundled_doc();
    doc[json::json_pointer(c.pointer)] = c.value;
    const InputError e = expect_input_error([&] { problem_from_json(doc); });
    EXPECT_EQ(e.path(), c.pointer) << e.what();
    EXPECT_NE(e.reason().find(c.shown), std::string::npos) << e.what();
  }
}

TEST(NonUtf8, NameIsRejected) {
  json doc = bundled_doc();
  doc["name"] = std::string("bad \xff\xfe name");
  const InputError e = expect_input_error([&] { problem_from_json(doc); });
  EXPECT_EQ(e.path(), "/name");
  EXPECT_NE(e.reason().find("UTF-8"), std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// Valid variants and defaults.

TEST(GoodProblems, DefaultsAreTheSchemasDefaults) {
  // The schema is the file-format documentation; its "default"s must be what the loader uses.
  const json schema = json::parse(slurp(kSourceDir + "/schemas/problem.schema.json"));
  const json& props = schema["properties"];
  json doc = read_json_file(kGoodDir + "/minimal.json");
  doc["controller"] = {{"k1", 1}, {"k2", 1}, {"kb1", {1, 1, 1, 1}}, {"kb2", {1, 1, 1, 1}}};
  doc["scenario"] = {{"initial_state", {0, 0, 0, 0, 0, 0, 0, 0}}};
  const Problem p = problem_from_json(doc);

  EXPECT_EQ(p.name, props["name"]["default"].get<std::string>());
  EXPECT_EQ(p.description, props["description"]["default"].get<std::string>());
  EXPECT_EQ(p.airframe.gravity,
            props["airframe"]["properties"]["gravity"]["default"].get<double>());

  const json& lmi = props["lmi"]["properties"];
  const json eps_default = lmi["epsilon"]["default"];
  ASSERT_EQ(eps_default.size(), 6u);
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_FALSE(p.lmi.epsilon[i].free);
    EXPECT_EQ(p.lmi.epsilon[i].value, eps_default[i].get<double>());
  }
  EXPECT_EQ(to_string(p.lmi.objective), lmi["objective"]["default"].get<std::string>());
  EXPECT_EQ(p.lmi.radius, lmi["radius"]["default"].get<double>());
  EXPECT_EQ(p.lmi.margin, lmi["margin"]["default"].get<double>());
  EXPECT_EQ(p.lmi.channels, lmi["channels"]["default"].get<int>());
  EXPECT_EQ(lmi["layout"]["default"], "corrected");
  EXPECT_EQ(p.lmi.layout, LmiLayout::Corrected);

  EXPECT_EQ(to_string(p.controller->law),
            props["controller"]["properties"]["law"]["default"].get<std::string>());

  const json& scenario = props["scenario"]["properties"];
  EXPECT_EQ(scenario["reference"]["default"], json::parse("[{}, {}, {}, {}]"));
  const json& channel = schema["definitions"]["referenceChannel"]["properties"];
  for (const ReferenceChannel& r : p.scenario->reference) {
    EXPECT_EQ(r.offset, channel["offset"]["default"].get<double>());
    EXPECT_EQ(r.amplitude, channel["amplitude"]["default"].get<double>());
    EXPECT_EQ(r.frequency, channel["frequency"]["default"].get<double>());
    EXPECT_EQ(r.phase, channel["phase"]["default"].get<double>());
  }
  EXPECT_EQ(scenario["observer_init"]["default"], "zero");
  EXPECT_EQ(p.scenario->observer_init, ObserverInit::Zero);
  EXPECT_EQ(p.scenario->horizon, scenario["horizon"]["default"].get<double>());
  EXPECT_EQ(p.scenario->step, scenario["step"]["default"].get<double>());
  EXPECT_FALSE(p.gains.has_value());
}

TEST(GoodProblems, MinimalHasNoOptionalSections) {
  const Problem p = load_problem_file(kGoodDir + "/minimal.json");
  EXPECT_FALSE(p.controller.has_value());
  EXPECT_FALSE(p.scenario.has_value());
  EXPECT_FALSE(p.gains.has_value());
}

TEST(GoodProblems, ObserverOnlyWithFreeMultipliers) {
  const Problem p = load_problem_file(kGoodDir + "/observer_only_n8.json");
  EXPECT_EQ(p.lmi.channels, 8);
  ASSERT_EQ(epsilon_count(p.lmi), 6);  // the paper form's eps1..eps6
  for (int i = 0; i < 6; ++i) {
    const EpsilonSpec& eps = p.lmi.epsilon[static_cast<std::size_t>(i)];
    EXPECT_TRUE(eps.free);
    EXPECT_EQ(eps.min, 0.01);
    EXPECT_EQ(eps.max, 1000.0);
  }
  EXPECT_EQ(p.lmi.objective, Objective::MaxDecay);
  EXPECT_EQ(p.lmi.radius, 1e6);
  EXPECT_EQ(p.lmi.margin, 0.0);
  ASSERT_TRUE(p.gains.has_value());
  EXPECT_EQ(p.gains->L1, Eigen::MatrixXd::Identity(8, 8));
  EXPECT_EQ(p.gains->L2, Eigen::MatrixXd(2.0 * Eigen::MatrixXd::Identity(8, 8)));
}

TEST(GoodProblems, MixedEpsilonListExplicitObserverQuadraticLaw) {
  const Problem p = load_problem_file(kGoodDir + "/mixed_epsilon.json");
  EXPECT_FALSE(p.lmi.epsilon[0].free);
  EXPECT_EQ(p.lmi.epsilon[0].value, 1.0);
  EXPECT_FALSE(p.lmi.epsilon[1].free);
  EXPECT_EQ(p.lmi.epsilon[1].value, 0.5);
  for (int i : {2, 3, 5}) {
    EXPECT_TRUE(p.lmi.epsilon[i].free) << i;
    EXPECT_EQ(p.lmi.epsilon[i].min, 0.01) << i;
    EXPECT_EQ(p.lmi.epsilon[i].max, 100.0) << i;
  }
  // min == max is allowed and is that number, fixed (a free variable would have no interior).
  EXPECT_FALSE(p.lmi.epsilon[4].free);
  EXPECT_EQ(p.lmi.epsilon[4].value, 0.1);
  EXPECT_EQ(p.lmi.objective, Objective::AnalyticCenter);
  EXPECT_EQ(p.lmi.layout, LmiLayout::Corrected);
  EXPECT_EQ(p.controller->law, Law::Quadratic);
  EXPECT_EQ(p.scenario->reference[3].phase, -1.5);
  EXPECT_EQ(p.scenario->observer_init, ObserverInit::Explicit);
  EXPECT_EQ(p.scenario->x1hat0, Eigen::Vector4d(5, 0.3, 0.15, 0.4));
  EXPECT_EQ(p.scenario->x2hat0, Eigen::Vector4d(0, 0.1, -0.1, 0.2));
  EXPECT_FALSE(p.gains.has_value());
}

TEST(GoodProblems, ObserverInitAlpha) {
  json doc = bundled_doc();
  doc["scenario"]["observer_init"] = "alpha";
  EXPECT_EQ(problem_from_json(doc).scenario->observer_init, ObserverInit::Alpha);
}

TEST(ToString, ObjectiveAndLaw) {
  EXPECT_STREQ(to_string(Objective::Feasibility), "feasibility");
  EXPECT_STREQ(to_string(Objective::MaxDecay), "max-decay");
  EXPECT_STREQ(to_string(Objective::AnalyticCenter), "analytic-center");
  EXPECT_STREQ(to_string(Law::Blf), "blf");
  EXPECT_STREQ(to_string(Law::Quadratic), "quadratic");
}

// ---------------------------------------------------------------------------------------------
// Digest.

// Writes `value` as JSON text with object keys in reverse order and random whitespace; scalars
// keep their exact text so the document is the same.
std::string scrambled(const json& value, std::mt19937& rng) {
  static const char* const kSpace[] = {"", " ", "\n", "\t ", "\r\n  "};
  const auto ws = [&rng] { return std::string(kSpace[rng() % 5]); };
  if (value.is_object()) {
    std::vector<std::string> parts;
    for (const auto& [key, member] : value.items()) {
      parts.insert(parts.begin(),
                   ws() + json(key).dump() + ws() + ":" + ws() + scrambled(member, rng));
    }
    std::string out = "{";
    for (std::size_t i = 0; i < parts.size(); ++i) out += (i ? "," : "") + parts[i] + ws();
    return out + "}";
  }
  if (value.is_array()) {
    std::string out = "[" + ws();
    for (std::size_t i = 0; i < value.size(); ++i) {
      out += (i ? "," + ws() : "") + scrambled(value[i], rng);
    }
    return out + ws() + "]";
  }
  return value.dump();
}

TEST(Digest, CanonicalFormIsSortedCompactRoundTrip) {
  const json doc = json::parse(R"({ "b" : "x",
                                   "a" : [ 1, 2.5 ] })");
  EXPECT_EQ(canonical_serialisation(doc), R"({"a":[1,2.5],"b":"x"})");
  // Expected digest from Python's hashlib.sha256(b'{"a":[1,2.5],"b":"x"}').
  EXPECT_EQ(problem_digest(doc),
            "5cefae54a95b31dc660d6cbbb2198f0811fc70ee37b1cc85b1989870cd293ffb");
  // Doubles survive the round trip exactly.
  const json tricky = {{"v", 0.1 + 0.2}};
  EXPECT_EQ(json::parse(canonical_serialisation(tricky))["v"].get<double>(), 0.1 + 0.2);
}

TEST(Digest, KeyOrderAndWhitespaceDoNotMatter) {
  const json doc = bundled_doc();
  const std::string digest = problem_digest(doc);
  std::mt19937 rng(20230806);
  for (int trial = 0; trial < 20; ++trial) {
    const std::string text = scrambled(doc, rng);
    ASSERT_NE(text, doc.dump());
    EXPECT_EQ(problem_digest(json::parse(text)), digest) << text;
  }
}

TEST(Digest, ChangingAnyNumberChangesIt) {
  const json doc = bundled_doc();
  const std::string digest = problem_digest(doc);
  int numbers = 0;
  const json flat = doc.flatten();
  for (const auto& [pointer, value] : flat.items()) {
    if (!value.is_number()) continue;
    ++numbers;
    json changed = doc;
    const json::json_pointer at(pointer);
    if (value.is_number_integer()) {
      changed[at] = value.get<std::int64_t>() + 1;
    } else {
      changed[at] = std::nextafter(value.get<double>(), 1e300);  // one ulp away
    }
    EXPECT_NE(problem_digest(changed), digest) << pointer;
  }
  EXPECT_GT(numbers, 50);
}

// ---------------------------------------------------------------------------------------------
// Robustness: whatever the JSON, the loader answers with a Problem or an InputError.

std::vector<json::json_pointer> all_pointers(const json& value, const json::json_pointer& at) {
  std::vector<json::json_pointer> out{at};
  if (value.is_object()) {
    for (const auto& [key, member] : value.items()) {
      const auto sub = all_pointers(member, at / key);
      out.insert(out.end(), sub.begin(), sub.end());
    }
  } else if (value.is_array()) {
    for (std::size_t i = 0; i < value.size(); ++i) {
      const auto sub = all_pointers(value[i], at / i);
      out.insert(out.end(), sub.begin(), sub.end());
    }
  }
  return out;
}

json random_value(std::mt19937& rng) {
  switch (rng() % 16) {
    case 0:
      return nullptr;
    case 1:
      return true;
    case 2:
      return static_cast<int>(rng() % 11) - 5;
    case 3:
      return 0;
    case 4:
      return -1.5;
    case 5:
      return 1e300;
    case 6:
      return -1e-300;
    case 7:
      return std::numeric_limits<double>::quiet_NaN();
    case 8:
      return std::numeric_limits<double>::infinity();
    case 9:
      return "zero";
    case 10:
      return "as-printed";
    case 11: {
      json a = json::array();
      const std::size_t n = rng() % 9;
      for (std::size_t i = 0; i < n; ++i) a.push_back(static_cast<double>(rng() % 7) - 1.0);
      return a;
    }
    case 12:
      return {{"min", static_cast<int>(rng() % 4)}, {"max", static_cast<int>(rng() % 4)}};
    case 13:
      return json::object();
    case 14: {
      // Nested arrays; nesting far deeper than this has its own test below.
      json deep = json::array();
      for (int i = 0; i < 50; ++i) deep = json::array({deep});
      return deep;
    }
    default:
      return json::array({json::object(), json::object(), json::object(), json::object()});
  }
}

void mutate(json& doc, std::mt19937& rng) {
  const auto pointers = all_pointers(doc, json::json_pointer());
  const json::json_pointer at = pointers[rng() % pointers.size()];
  json& node = doc[at];
  switch (rng() % 6) {
    case 0:
      node = random_value(rng);
      break;
    case 1:
      if (!at.empty()) {
        json& parent = doc[at.parent_pointer()];
        if (parent.is_object()) {
          parent.erase(at.back());
        } else {
          parent.erase(std::stoul(at.back()));
        }
      }
      break;
    case 2:
      if (node.is_object()) {
        node[rng() % 2 ? "extra" : "min"] = random_value(rng);
      } else if (node.is_array()) {
        node.push_back(random_value(rng));
      }
      break;
    case 3:
      if (node.is_number()) node = -node.get<double>() * static_cast<double>(rng() % 3);
      break;
    case 4:
      if (node.is_array() && !node.empty()) node.push_back(node[0]);
      break;
    default:
      if (node.is_number()) node = node.get<double>() * 1e3;
      break;
  }
}

TEST(Robustness, RandomMutationsOnlyEverThrowInputError) {
  const json valid = bundled_doc();
  std::mt19937 rng(42);
  int accepted = 0;
  int rejected = 0;
  for (int trial = 0; trial < 600; ++trial) {
    json doc = valid;
    const int mutations = 1 + static_cast<int>(rng() % 3);
    for (int m = 0; m < mutations; ++m) mutate(doc, rng);
    try {
      const Problem p = problem_from_json(doc);
      EXPECT_EQ(p.document, doc);
      EXPECT_EQ(problem_digest(p.document).size(), 64u);
      ++accepted;
    } catch (const InputError& e) {
      ++rejected;
      EXPECT_FALSE(e.reason().empty());
      EXPECT_EQ(e.reason().find('\n'), std::string::npos) << e.what();
      // The pointer names a place that exists in the document.
      EXPECT_TRUE(doc.contains(json::json_pointer(e.path()))) << e.what() << "\n" << doc.dump();
    } catch (const std::exception& e) {
      ADD_FAILURE() << "threw " << e.what() << " on " << doc.dump();
    }
  }
  EXPECT_GT(accepted, 20);
  EXPECT_GT(rejected, 300);
}

TEST(Robustness, DeepNestingAnywhereIsAnInputError) {
  constexpr int kDepth = 100000;
  const std::string deep_array = std::string(kDepth, '[') + std::string(kDepth, ']');
  std::string deep_object;
  for (int i = 0; i < kDepth; ++i) deep_object += "{\"a\":";
  deep_object += "1" + std::string(kDepth, '}');

  const char* const places[] = {"/name",
                                "/airframe/inertia/1",
                                "/lmi/epsilon",
                                "/lmi/epsilon/3",
                                "/scenario/observer_init",
                                "/scenario/reference/0",
                                "/gains/L1/0",
                                "/gains/L1/0/0",
                                "/lmi/objective",
                                "/zzz"};
  for (const char* place : places) {
    for (const std::string* deep : std::vector<const std::string*>{&deep_array, &deep_object}) {
      json doc = bundled_doc();
      doc[json::json_pointer(place)] = "@DEEP@";
      std::string text = doc.dump();
      text.replace(text.find("\"@DEEP@\""), 8, *deep);
      const json parsed = json::parse(text);
      const InputError e = expect_input_error([&] { problem_from_json(parsed); });
      EXPECT_EQ(e.path().rfind(place, 0), 0u) << place << ": " << e.what();
    }
  }
  // The depth cap comes before the schema's "must be an object": it names the first value
  // nested deeper than kMaxNestingDepth.
  const json top = json::parse(deep_array);
  const InputError e = expect_input_error([&] { problem_from_json(top); });
  std::string expected;
  for (int i = 0; i < kMaxNestingDepth; ++i) expected += "/0";
  EXPECT_EQ(e.path(), expected);
  EXPECT_EQ(e.reason(), "nested deeper than " + std::to_string(kMaxNestingDepth) + " levels");
}

TEST(Robustness, NonObjectDocuments) {
  for (const char* text : {"null", "0", "-1e308", "\"airframe\"", "[]", "true", "{}"}) {
    const InputError e = expect_input_error([&] { problem_from_json(json::parse(text)); });
    EXPECT_EQ(e.path(), "") << text;
  }
}

}  // namespace
}  // namespace helisynth
