// Certificate <-> JSON (schemas/certificate.schema.json). write_file_atomically is in
// temp_file_guard.cpp, with the output policy of every writer.
#include "helisynth/certificate.hpp"

#include <cmath>
#include <limits>
#include <optional>

#include "helisynth/closed_loop.hpp"
#include "helisynth/synthesise.hpp"
#include "helisynth/error.hpp"
#include "helisynth/json.hpp"
#include "helisynth/schemas_embedded.hpp"
#include "formats/json_schema.hpp"

namespace helisynth {
namespace {

using nlohmann::json;

constexpr const char* kMethod = "log-det barrier path following (feasp semantics)";

// Reads j[pointer] into `out` when present (the schema leaves these members optional).
template <typename T>
void optional_field(const json& j, const std::string& pointer, T& out) {
  if (j.contains(json::json_pointer(pointer))) out = read_at<T>(j, pointer);
}

Eigen::MatrixXd square_at(const json& j, const std::string& pointer, Eigen::Index n) {
  Eigen::MatrixXd M = read_at<Eigen::MatrixXd>(j, pointer);
  if (M.rows() != n || M.cols() != n) {
    throw InputError(pointer, "must be " + std::to_string(n) + " x " + std::to_string(n) + " (the size of P1), got " +
                                  std::to_string(M.rows()) + " x " + std::to_string(M.cols()));
  }
  return M;
}

// Version 2's lmi_data.form, delta and attitude (all three required there); a version-1
// certificate is the paper form and has none of them.
void read_form_data(const json& j, Certificate& c) {
  const json& d = j.at("lmi_data");
  const bool has_any = d.contains("form") || d.contains("delta") || d.contains("attitude") ||
                       d.contains("rate_bound") || d.contains("vertices");
  if (c.format_version < 2) {
    if (has_any) throw InputError("/lmi_data", "form, delta and attitude are version-2 fields, the certificate says version 1");
    return;
  }
  for (const char* key : {"form", "delta", "attitude"}) {
    if (!d.contains(key)) throw InputError("/lmi_data", std::string("missing required key \"") + key + "\" (version 2)");
  }
  c.lmi_data.form = enum_at<LmiForm>(d.at("form"), "/lmi_data/form");
  if (!d.at("delta").is_null()) c.lmi_data.delta = read_at<double>(j, "/lmi_data/delta");
  if (!d.at("attitude").is_null()) c.lmi_data.attitude = read_at<Eigen::Vector2d>(j, "/lmi_data/attitude");
  if ((c.lmi_data.form == LmiForm::Sound) == d.at("delta").is_null()) {
    throw InputError("/lmi_data/delta", "must be a number for the sound form and null for the paper form");
  }
  if (d.contains("rate_bound")) c.lmi_data.rate_bound = enum_at<RateBound>(d.at("rate_bound"), "/lmi_data/rate_bound");
  const bool polytopic = c.lmi_data.rate_bound == RateBound::Polytopic;
  const bool has_vertices = d.contains("vertices") && !d.at("vertices").is_null();
  if (polytopic != has_vertices) {
    throw InputError("/lmi_data/vertices", "must be the list of vertex blocks with the polytopic rate bound and absent otherwise");
  }
  if (has_vertices) {
    const json& vs = d.at("vertices");
    for (std::size_t k = 0; k < vs.size(); ++k) {
      const std::string p = "/lmi_data/vertices/" + std::to_string(k);
      std::array<double, 6> rates{};
      for (std::size_t i = 0; i < 6; ++i) rates[i] = read_at<double>(j, p + "/rates/" + std::to_string(i));
      c.lmi_data.vertices.emplace_back(read_at<std::string>(j, p + "/name"), rates);
    }
  }
}

}  // namespace

LmiData lmi_data_of(const LmiParams& params) {
  LmiData d;
  d.form = params.form;
  d.M1 = params.M1;
  d.M2 = params.M2;
  d.delta = params.form == LmiForm::Sound ? params.delta : 0.0;
  d.rates = params.rate_box;
  d.attitude = params.attitude_box;
  d.rate_bound = params.rate_bound;
  for (const RateVertex& v : rate_vertices(params)) d.vertices.emplace_back(v.name, v.rates);
  return d;
}

Certificate make_certificate(const Problem& problem, const Lmi& lmi, Objective objective, const SolveResult& res,
                             bool replay, const SimulationSettings& replay_settings) {
  Certificate cert;
  cert.tool_version = HELISYNTH_VERSION;
  cert.problem = problem.document;
  // The objective decides how verify checks t, so it is recorded where the digest covers it:
  // an override (synth --objective) is written into the embedded problem's lmi.objective.
  if (objective != problem.lmi.objective && cert.problem.contains("lmi") && cert.problem["lmi"].is_object()) {
    cert.problem["lmi"]["objective"] = objective;
  }
  cert.problem_sha256 = problem_digest(cert.problem);
  cert.status = res.status;
  cert.objective = objective;
  cert.t = res.t;
  cert.t_lower = res.t_lower;
  cert.decision = unpack(lmi, res.x);
  cert.epsilon_count = epsilon_count(lmi.params);
  if (res.status == SolveStatus::Feasible) cert.gains = extract_gains(cert.decision);
  for (const auto& b : lmi.blocks) cert.block_names.push_back(b.name);
  cert.lambda_max = res.lambda_max;
  cert.solver = res.info;
  cert.dual = res.dual;
  cert.lmi_data = lmi_data_of(problem.lmi);
  if (replay && res.status == SolveStatus::Feasible && problem.scenario && problem.controller) {
    cert.replay = helisynth::replay(problem, cert, replay_settings);
  }
  return cert;
}

json to_json(const Certificate& c) {
  json j;
  j["format"] = "helisynth-certificate";
  j["format_version"] = c.format_version;
  j["tool"] = {{"name", "helisynth"}, {"version", c.tool_version}};
  j["problem"] = c.problem;
  j["problem_sha256"] = c.problem_sha256;
  j["status"] = c.status;
  j["objective"] = c.objective;
  j["t"] = c.t;
  j["t_lower"] = c.t_lower;
  j["variables"] = {{"P1", c.decision.P1}, {"P2", c.decision.P2}, {"P3", c.decision.P3},
                    {"X", c.decision.X},   {"Y", c.decision.Y},   {"gamma", c.decision.gamma},
                    {"epsilon", json::array()}};
  // null where the form does not use the multiplier (NaN in the decision: eps3, eps4 of the
  // polytopic bound).
  for (int i = 0; i < c.epsilon_count; ++i) {
    const double e = c.decision.epsilon[static_cast<std::size_t>(i)];
    j["variables"]["epsilon"].push_back(std::isnan(e) ? json(nullptr) : json(e));
  }
  // Gains exist only for a feasible point (Theorem 1 needs it).
  j["gains"] = c.status == SolveStatus::Feasible ? json{{"L1", c.gains.L1}, {"L2", c.gains.L2}} : json(nullptr);
  json blocks = json::array();
  for (std::size_t k = 0; k < c.block_names.size(); ++k)
    blocks.push_back({{"name", c.block_names[k]}, {"lambda_max", c.lambda_max[k]}});
  j["blocks"] = blocks;
  j["solver"] = {{"method", kMethod},
                 {"newton_engine", c.solver.engine},
                 {"outer_iterations", c.solver.outer_iterations},
                 {"newton_iterations", c.solver.newton_iterations},
                 {"mu", c.solver.mu},
                 {"gap", c.solver.gap},
                 {"newton_decrement", c.solver.newton_decrement},
                 {"seconds", c.solver.seconds},
                 {"reason", c.solver.reason},
                 {"reduced", c.solver.reduced},
                 {"message", c.solver.message}};
  if (c.dual.empty()) {
    j["dual"] = nullptr;
  } else {
    json d = json::array();
    for (const auto& b : c.dual) d.push_back({{"name", b.name}, {"Z", b.Z}});
    j["dual"] = {{"blocks", d}};
  }
  j["lmi_data"] = {{"M1", c.lmi_data.M1},
                   {"M2", c.lmi_data.M2},
                   {"rates", c.lmi_data.rates ? json(*c.lmi_data.rates) : json(nullptr)}};
  if (c.format_version >= 2) {
    const bool sound = c.lmi_data.form == LmiForm::Sound;
    j["lmi_data"]["form"] = c.lmi_data.form;
    j["lmi_data"]["delta"] = sound ? json(c.lmi_data.delta) : json(nullptr);
    j["lmi_data"]["attitude"] = c.lmi_data.attitude ? json(*c.lmi_data.attitude) : json(nullptr);
    if (c.lmi_data.rate_bound == RateBound::Polytopic) {
      j["lmi_data"]["rate_bound"] = c.lmi_data.rate_bound;
      json vertices = json::array();
      for (const auto& [name, rates] : c.lmi_data.vertices) vertices.push_back({{"name", name}, {"rates", rates}});
      j["lmi_data"]["vertices"] = vertices;
    }
  }
  j["replay"] = c.replay ? to_json(*c.replay) : json(nullptr);
  return j;
}

Certificate certificate_from_json(const json& j) {
  // What the file is, before how it is shaped: another JSON file or another format version
  // gets a plain answer rather than the first schema mismatch.
  if (!j.is_object()) throw InputError("", "a certificate is a JSON object, got " + std::string(j.type_name()));
  const auto format = j.find("format");
  if (format == j.end() || *format != "helisynth-certificate")
    throw InputError("/format", "not a helisynth certificate (expected \"helisynth-certificate\")");
  const auto version = j.find("format_version");
  if (version != j.end() && *version != 1 && *version != kCertificateFormatVersion)
    throw InputError("/format_version", "unsupported format version " +
                                            version->dump(-1, ' ', false, json::error_handler_t::replace) +
                                            " (this helisynth reads 1 and " +
                                            std::to_string(kCertificateFormatVersion) + ")");
  detail::require_schema(schemas::kCertificate, j, "schemas/certificate.schema.json");
  // From here on every key the schema requires is present with its type; what remains to
  // check is what a schema cannot say (matching sizes, finite numbers).
  Certificate c;
  c.format_version = read_at<int>(j, "/format_version");
  c.tool_version = read_at<std::string>(j, "/tool/version");
  c.problem = j.at("problem");
  c.problem_sha256 = read_at<std::string>(j, "/problem_sha256");
  c.status = enum_at<SolveStatus>(j.at("status"), "/status");
  c.objective = enum_at<Objective>(j.at("objective"), "/objective");
  c.t = read_at<double>(j, "/t");
  c.t_lower = read_at<double>(j, "/t_lower");

  c.decision.P1 = read_at<Eigen::MatrixXd>(j, "/variables/P1");
  const Eigen::Index n = c.decision.P1.rows();
  c.decision.P1 = square_at(j, "/variables/P1", n);
  c.decision.P2 = square_at(j, "/variables/P2", n);
  c.decision.P3 = square_at(j, "/variables/P3", n);
  c.decision.X = square_at(j, "/variables/X", n);
  c.decision.Y = square_at(j, "/variables/Y", n);
  c.decision.gamma = read_at<double>(j, "/variables/gamma");
  const std::size_t eps_count = j.at("variables").at("epsilon").size();  // 6 to 8 (schema)
  for (std::size_t i = 0; i < eps_count; ++i) {
    const std::string at = "/variables/epsilon/" + std::to_string(i);
    // null: a multiplier the form does not use (verify checks which ones those are).
    c.decision.epsilon[i] = j.at(json::json_pointer(at)).is_null() ? std::numeric_limits<double>::quiet_NaN()
                                                                   : read_at<double>(j, at);
  }
  c.epsilon_count = static_cast<int>(eps_count);

  if (!j.at("gains").is_null()) {
    c.gains.L1 = square_at(j, "/gains/L1", n);
    c.gains.L2 = square_at(j, "/gains/L2", n);
  }
  const json& blocks = j.at("blocks");
  for (std::size_t k = 0; k < blocks.size(); ++k) {
    const std::string p = "/blocks/" + std::to_string(k);
    c.block_names.push_back(read_at<std::string>(j, p + "/name"));
    c.lambda_max.push_back(read_at<double>(j, p + "/lambda_max"));
  }
  optional_field(j, "/solver/newton_engine", c.solver.engine);
  optional_field(j, "/solver/outer_iterations", c.solver.outer_iterations);
  optional_field(j, "/solver/newton_iterations", c.solver.newton_iterations);
  optional_field(j, "/solver/mu", c.solver.mu);
  optional_field(j, "/solver/gap", c.solver.gap);
  optional_field(j, "/solver/newton_decrement", c.solver.newton_decrement);
  optional_field(j, "/solver/seconds", c.solver.seconds);
  optional_field(j, "/solver/message", c.solver.message);
  optional_field(j, "/solver/reason", c.solver.reason);
  optional_field(j, "/solver/reduced", c.solver.reduced);

  if (!j.at("dual").is_null()) {
    const json& db = j.at("dual").at("blocks");
    for (std::size_t k = 0; k < db.size(); ++k) {
      const std::string p = "/dual/blocks/" + std::to_string(k);
      DualBlock b;
      b.name = read_at<std::string>(j, p + "/name");
      b.Z = read_at<Eigen::MatrixXd>(j, p + "/Z");
      if (b.Z.rows() != b.Z.cols()) throw InputError(p + "/Z", "must be square");
      c.dual.push_back(std::move(b));
    }
  }
  c.lmi_data.M1 = read_at<double>(j, "/lmi_data/M1");
  c.lmi_data.M2 = read_at<double>(j, "/lmi_data/M2");
  if (!j.at("lmi_data").at("rates").is_null()) {
    c.lmi_data.rates = read_at<Eigen::Vector3d>(j, "/lmi_data/rates");
  }
  read_form_data(j, c);
  if (!j.at("replay").is_null()) {
    try {
      c.replay = summary_from_json(j.at("replay"));
    } catch (const InputError& e) {
      throw InputError("/replay" + e.path(), e.reason());
    }
  }
  return c;
}

Certificate load_certificate_file(const std::string& path, const ReadLimits& limits) {
  return certificate_from_json(read_json_file(path, limits));
}

}  // namespace helisynth
