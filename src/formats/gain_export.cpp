// Flight-code export of a feasible certificate's gains: C99 header, YAML, MATLAB (export.hpp).
// Everything is read from the certificate document through certificate_from_json and from its
// embedded problem document (problem_from_json, and lmi.lipschitz / lmi.form as written).
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "helisynth/certificate.hpp"
#include "helisynth/error.hpp"
#include "helisynth/export.hpp"
#include "helisynth/json.hpp"

namespace helisynth {
namespace {

using nlohmann::json;

// What a gain file carries, gathered once for the three writers.
struct GainData {
  std::string exporter_version = HELISYNTH_VERSION;
  std::string certificate_tool_version;
  int certificate_format_version = 0;
  std::string problem_name;
  std::string problem_sha256;
  std::string certificate_sha256;
  double t = 0.0;
  Eigen::MatrixXd L1, L2;
  double eps1 = 0.0, eps2 = 0.0;
  Airframe airframe;
  std::optional<ControllerParams> controller;
  std::optional<std::vector<double>> rates;     // lmi.lipschitz.rates [rad/s]
  std::optional<std::vector<double>> attitude;  // lmi.lipschitz.attitude [rad]
  std::string form;
};

std::vector<double> numbers_at(const json& doc, const std::string& pointer) {
  const json& a = doc.at(json::json_pointer(pointer));
  if (!a.is_array()) throw InputError("/problem" + pointer, "must be an array of numbers");
  std::vector<double> v;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (!a[i].is_number()) throw InputError("/problem" + pointer + "/" + std::to_string(i), "must be a number");
    v.push_back(a[i].get<double>());
  }
  return v;
}

GainData gather(const json& certificate, const std::string& certificate_sha256) {
  const Certificate c = certificate_from_json(certificate);
  if (c.status != SolveStatus::Feasible) {
    throw InputError("/status", std::string("the certificate is ") + to_string(c.status) +
                                    ": only a feasible certificate has gains to export");
  }
  Problem p;
  try {
    p = problem_from_json(c.problem);
  } catch (const InputError& e) {
    throw InputError("/problem" + e.path(), e.reason());
  }
  GainData g;
  g.certificate_tool_version = c.tool_version;
  g.certificate_format_version = c.format_version;
  g.problem_name = p.name;
  g.problem_sha256 = c.problem_sha256;
  g.certificate_sha256 = certificate_sha256;
  g.t = c.t;
  g.L1 = c.gains.L1;
  g.L2 = c.gains.L2;
  g.eps1 = c.decision.epsilon[0];
  g.eps2 = c.decision.epsilon[1];
  g.airframe = p.airframe;
  g.controller = p.controller;
  const json& doc = c.problem;
  if (doc.contains(json::json_pointer("/lmi/lipschitz/rates"))) g.rates = numbers_at(doc, "/lmi/lipschitz/rates");
  if (doc.contains(json::json_pointer("/lmi/lipschitz/attitude")))
    g.attitude = numbers_at(doc, "/lmi/lipschitz/attitude");
  // CONTRACT: lmi.form, else "sound" with an attitude box and "paper" without.
  const json::json_pointer form("/lmi/form");
  if (doc.contains(form) && doc.at(form).is_string()) {
    g.form = doc.at(form).get<std::string>();
  } else {
    g.form = g.attitude ? "sound" : "paper";
  }
  return g;
}

// Printable ASCII only (the name is the user's text): anything else becomes '?'.
std::string ascii(const std::string& s) {
  std::string out;
  for (const char ch : s) {
    const unsigned char u = static_cast<unsigned char>(ch);
    out += (u >= 0x20 && u < 0x7f) ? ch : '?';
  }
  return out;
}

// "..." for C and YAML (double-quoted: both take \" and \\).
std::string double_quoted(const std::string& s) {
  std::string out = "\"";
  for (const char ch : ascii(s)) {
    if (ch == '"' || ch == '\\') out += '\\';
    out += ch;
  }
  return out + "\"";
}

std::string single_quoted_matlab(const std::string& s) {
  std::string out = "'";
  for (const char ch : ascii(s)) {
    if (ch == '\'') out += '\'';
    out += ch;
  }
  return out + "'";
}

std::string hex(double v) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%a", v);
  return buf;
}

std::string g6(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::vector<double> to_vector(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

const char* law_name(Law law) { return to_string(law); }

// ---------------------------------------------------------------- C99 header

std::string c_array(const std::vector<double>& v) {
  std::string s = "{";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + hex(v[i]);
  return s + "}";
}

std::string c_decimals(const std::vector<double>& v) {
  std::string s = "(";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + g6(v[i]);
  return s + ")";
}

std::string c_matrix(const std::string& name, const Eigen::MatrixXd& M, const std::string& what) {
  std::ostringstream o;
  o << "/* " << what << ", row-major: " << name << "[i][j] = (i, j); rows ~";
  for (Eigen::Index i = 0; i < M.rows(); ++i) o << " " << c_decimals(to_vector(M.row(i).transpose()));
  o << " */\n";
  o << "static const double " << name << "[" << M.rows() << "][" << M.cols() << "] = {\n";
  for (Eigen::Index i = 0; i < M.rows(); ++i)
    o << "  " << c_array(to_vector(M.row(i).transpose())) << (i + 1 < M.rows() ? "," : "") << "\n";
  o << "};\n";
  return o.str();
}

std::string c_scalar(const std::string& name, double v, const std::string& what) {
  return "static const double " + name + " = " + hex(v) + "; /* " + g6(v) + ": " + what + " */\n";
}

std::string c_vector(const std::string& name, const std::vector<double>& v, const std::string& what) {
  return "/* " + what + " ~ " + c_decimals(v) + " */\nstatic const double " + name + "[" + std::to_string(v.size()) +
         "] = " + c_array(v) + ";\n";
}

// What the certificate proves, per form, in comment lines behind `prefix` (no more than that:
// the paper form derives (31) with f1(x1) = I).
std::string claim_lines(const GainData& g, const std::string& prefix) {
  if (g.form == "paper") {
    return prefix + "The certificate (paper form) proves LMI (31) as the paper derives it, with f1(x1) = I:\n" + prefix +
           "the observer-error bound is NOT proven where roll or pitch is non-zero.\n";
  }
  if (g.rates && g.attitude) {
    return prefix + "The certificate (sound form, MODEL.md 4b) proves the observer-error bound of Theorem 1\n" + prefix +
           "for trajectories whose x1 stays in the attitude box and whose x2, x2hat stay in the rate box;\n" +
           prefix + "that the boxes hold was checked on the certificate's replayed trajectory only.\n";
  }
  return prefix + "The certificate (sound form, typed-in M1, M2, delta) proves the observer-error bound of\n" + prefix +
         "Theorem 1 where those numbers bound the nonlinearity; the tool did not derive them.\n";
}

std::string to_c(const GainData& g) {
  std::ostringstream o;
  o << "/* helisynth observer gains (helisynth " << g.exporter_version << " export --format c) of a feasible\n"
    << " * certificate. C99; every number is exactly the certificate's double, as a hexadecimal\n"
    << " * floating literal (the decimals in the comments are rounded, for reading only).\n"
    << " * Observer (MODEL.md 3): x1hat' = f1(x1) x2hat + L1 (x1 - x1hat),\n"
    << " *                        x2hat' = f2(x2hat) + Jbar u + L2 (x1 - x1hat),\n"
    << " * x1 = (h [m], phi, theta, psi [rad]), x2 = (v [m/s], p, q, r [rad/s]).\n"
    << claim_lines(g, " * ") << " */\n";
  o << "#ifndef HELISYNTH_GAINS_H\n#define HELISYNTH_GAINS_H\n\n";
  o << "#define HELISYNTH_GAINS_TOOL_VERSION " << double_quoted(g.exporter_version) << " /* exporting helisynth */\n";
  o << "#define HELISYNTH_GAINS_CERTIFICATE_TOOL_VERSION " << double_quoted(g.certificate_tool_version)
    << " /* helisynth that wrote the certificate */\n";
  o << "#define HELISYNTH_GAINS_CERTIFICATE_FORMAT_VERSION " << g.certificate_format_version << "\n";
  o << "#define HELISYNTH_GAINS_PROBLEM_NAME " << double_quoted(g.problem_name) << "\n";
  o << "#define HELISYNTH_GAINS_PROBLEM_SHA256 " << double_quoted(g.problem_sha256)
    << " /* the certificate's problem_sha256 */\n";
  o << "#define HELISYNTH_GAINS_CERTIFICATE_SHA256 " << double_quoted(g.certificate_sha256)
    << " /* SHA-256 of the certificate file */\n";
  o << "#define HELISYNTH_GAINS_FORM " << double_quoted(g.form) << " /* LMI form: \"sound\" or \"paper\" */\n";
  o << "#define HELISYNTH_GAINS_N " << g.L1.rows() << " /* channels */\n";
  o << "#define HELISYNTH_GAINS_HAS_CONTROLLER " << (g.controller ? 1 : 0) << "\n";
  o << "#define HELISYNTH_GAINS_HAS_RATE_BOX " << (g.rates ? 1 : 0) << "\n";
  o << "#define HELISYNTH_GAINS_HAS_ATTITUDE_BOX " << (g.attitude ? 1 : 0) << "\n\n";
  o << c_scalar("helisynth_t", g.t, "the certificate's t (feasp's; < 0)");
  o << c_matrix("helisynth_L1", g.L1, "L1 [1/s] = P1^-1 X");
  o << c_matrix("helisynth_L2", g.L2, "L2 [1/s^2] = P3^-1 Y^T");
  o << c_scalar("helisynth_eps1", g.eps1, "eps1, solved (the controller's eps1, MODEL.md 5)");
  o << c_scalar("helisynth_eps2", g.eps2, "eps2, solved (the controller's eps2)");
  if (g.controller) {
    const ControllerParams& k = *g.controller;
    o << "\n#define HELISYNTH_GAINS_LAW " << double_quoted(law_name(k.law)) << " /* controller law */\n";
    o << c_scalar("helisynth_k1", k.k1, "k1 [1/s]");
    o << c_scalar("helisynth_k2", k.k2, "k2 [1/s]");
    o << c_vector("helisynth_kb1", to_vector(k.kb1), "kb1: bound on e1 = x1 - xd (h [m], phi, theta, psi [rad])");
    o << c_vector("helisynth_kb2", to_vector(k.kb2), "kb2: bound on e2 = x2hat - alpha (v [m/s], p, q, r [rad/s])");
  }
  o << "\n/* nominal airframe */\n";
  o << c_scalar("helisynth_mass", g.airframe.mass, "mass m [kg]");
  o << c_scalar("helisynth_gravity", g.airframe.gravity, "gravity g [m/s^2]");
  o << c_vector("helisynth_inertia", to_vector(g.airframe.inertia), "inertia diag(Jxx, Jyy, Jzz) [kg m^2]");
  if (g.rates) o << c_vector("helisynth_rate_box", *g.rates, "certified body-rate box |p|, |q|, |r| <= [rad/s]");
  if (g.attitude) o << c_vector("helisynth_attitude_box", *g.attitude, "certified attitude box |phi|, |theta| <= [rad]");
  o << "\n#endif /* HELISYNTH_GAINS_H */\n";
  return o.str();
}

// ---------------------------------------------------------------- YAML

std::string flow(const std::vector<double>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + shortest_decimal(v[i]);
  return s + "]";
}

std::string flow(const Eigen::MatrixXd& M) {
  std::string s = "[";
  for (Eigen::Index i = 0; i < M.rows(); ++i) s += (i ? ", " : "") + flow(to_vector(M.row(i).transpose()));
  return s + "]";
}

std::string to_yaml(const GainData& g) {
  std::ostringstream o;
  o << "# helisynth observer gains (helisynth " << g.exporter_version << " export --format yaml) of a feasible\n"
    << "# certificate. Every number is the certificate's double as the shortest decimal that reads back\n"
    << "# to it exactly. Observer (MODEL.md 3): x1hat' = f1(x1) x2hat + L1 (x1 - x1hat),\n"
    << "# x2hat' = f2(x2hat) + Jbar u + L2 (x1 - x1hat); x1 = (h [m], phi, theta, psi [rad]),\n"
    << "# x2 = (v [m/s], p, q, r [rad/s]). Matrices are lists of rows.\n";
  o << "format: helisynth-gains\n";
  o << "format_version: 1\n";
  o << "tool_version: " << double_quoted(g.exporter_version) << "  # the exporting helisynth\n";
  o << "certificate:\n";
  o << "  tool_version: " << double_quoted(g.certificate_tool_version) << "  # the helisynth that wrote it\n";
  o << "  format_version: " << g.certificate_format_version << "\n";
  o << "  file_sha256: " << double_quoted(g.certificate_sha256) << "  # SHA-256 of the certificate file\n";
  o << "  problem_sha256: " << double_quoted(g.problem_sha256) << "  # the certificate's problem digest\n";
  o << "  problem_name: " << double_quoted(g.problem_name) << "\n";
  o << "  status: feasible\n";
  o << "  t: " << shortest_decimal(g.t) << "  # the certificate's t (feasp's; < 0)\n";
  o << claim_lines(g, "# ");
  o << "form: " << double_quoted(g.form) << "  # LMI form: sound or paper\n";
  o << "n: " << g.L1.rows() << "  # channels\n";
  o << "L1: " << flow(g.L1) << "  # 1/s, P1^-1 X\n";
  o << "L2: " << flow(g.L2) << "  # 1/s^2, P3^-1 Y^T\n";
  o << "eps1: " << shortest_decimal(g.eps1) << "  # solved; the controller's eps1 (MODEL.md 5)\n";
  o << "eps2: " << shortest_decimal(g.eps2) << "  # solved; the controller's eps2\n";
  if (g.controller) {
    const ControllerParams& k = *g.controller;
    o << "controller:\n";
    o << "  law: " << double_quoted(law_name(k.law)) << "\n";
    o << "  k1: " << shortest_decimal(k.k1) << "  # 1/s\n";
    o << "  k2: " << shortest_decimal(k.k2) << "  # 1/s\n";
    o << "  kb1: " << flow(to_vector(k.kb1)) << "  # bound on e1 = x1 - xd: h [m], phi, theta, psi [rad]\n";
    o << "  kb2: " << flow(to_vector(k.kb2)) << "  # bound on e2 = x2hat - alpha: v [m/s], p, q, r [rad/s]\n";
  } else {
    o << "controller: null  # the problem has no controller\n";
  }
  o << "airframe:  # nominal\n";
  o << "  mass: " << shortest_decimal(g.airframe.mass) << "  # kg\n";
  o << "  gravity: " << shortest_decimal(g.airframe.gravity) << "  # m/s^2\n";
  o << "  inertia: " << flow(to_vector(g.airframe.inertia)) << "  # kg m^2, diag(Jxx, Jyy, Jzz)\n";
  o << "certified_box:\n";
  o << "  rates: " << (g.rates ? flow(*g.rates) : std::string("null")) << "  # |p|, |q|, |r| <= rad/s (null: M1, M2 typed in)\n";
  o << "  attitude: " << (g.attitude ? flow(*g.attitude) : std::string("null")) << "  # |phi|, |theta| <= rad\n";
  return o.str();
}

// ---------------------------------------------------------------- MATLAB

std::string m_row(const std::vector<double>& v) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + shortest_decimal(v[i]);
  return s;
}

std::string m_matrix(const Eigen::MatrixXd& M) {
  std::string s = "[";
  for (Eigen::Index i = 0; i < M.rows(); ++i) s += (i ? "; " : "") + m_row(to_vector(M.row(i).transpose()));
  return s + "]";
}

std::string to_matlab(const GainData& g) {
  std::ostringstream o;
  o << "% helisynth observer gains (helisynth " << g.exporter_version << " export --format matlab) of a feasible\n"
    << "% certificate: plain assignments. Every number is the certificate's double as the shortest\n"
    << "% decimal that reads back to it exactly. Observer (MODEL.md 3): x1hat' = f1(x1) x2hat + L1 (x1 - x1hat),\n"
    << "% x2hat' = f2(x2hat) + Jbar u + L2 (x1 - x1hat); x1 = (h [m], phi, theta, psi [rad]),\n"
    << "% x2 = (v [m/s], p, q, r [rad/s]). Vectors are row vectors; [] means none.\n";
  o << "helisynth_tool_version = " << single_quoted_matlab(g.exporter_version) << ";  % the exporting helisynth\n";
  o << "certificate_tool_version = " << single_quoted_matlab(g.certificate_tool_version) << ";\n";
  o << "certificate_format_version = " << g.certificate_format_version << ";\n";
  o << "certificate_sha256 = " << single_quoted_matlab(g.certificate_sha256) << ";  % SHA-256 of the certificate file\n";
  o << "problem_sha256 = " << single_quoted_matlab(g.problem_sha256) << ";  % the certificate's problem digest\n";
  o << "problem_name = " << single_quoted_matlab(g.problem_name) << ";\n";
  o << claim_lines(g, "% ");
  o << "form = " << single_quoted_matlab(g.form) << ";  % LMI form: sound or paper\n";
  o << "t = " << shortest_decimal(g.t) << ";  % the certificate's t (feasp's; < 0)\n";
  o << "n = " << g.L1.rows() << ";  % channels\n";
  o << "L1 = " << m_matrix(g.L1) << ";  % 1/s, P1^-1 X\n";
  o << "L2 = " << m_matrix(g.L2) << ";  % 1/s^2, P3^-1 Y^T\n";
  o << "eps1 = " << shortest_decimal(g.eps1) << ";  % solved; the controller's eps1 (MODEL.md 5)\n";
  o << "eps2 = " << shortest_decimal(g.eps2) << ";  % solved; the controller's eps2\n";
  if (g.controller) {
    const ControllerParams& k = *g.controller;
    o << "law = " << single_quoted_matlab(law_name(k.law)) << ";\n";
    o << "k1 = " << shortest_decimal(k.k1) << ";  % 1/s\n";
    o << "k2 = " << shortest_decimal(k.k2) << ";  % 1/s\n";
    o << "kb1 = [" << m_row(to_vector(k.kb1)) << "];  % bound on e1 = x1 - xd: h [m], phi, theta, psi [rad]\n";
    o << "kb2 = [" << m_row(to_vector(k.kb2)) << "];  % bound on e2 = x2hat - alpha: v [m/s], p, q, r [rad/s]\n";
  } else {
    o << "law = '';  % the problem has no controller\nk1 = [];\nk2 = [];\nkb1 = [];\nkb2 = [];\n";
  }
  o << "mass = " << shortest_decimal(g.airframe.mass) << ";  % kg (nominal airframe)\n";
  o << "gravity = " << shortest_decimal(g.airframe.gravity) << ";  % m/s^2\n";
  o << "inertia = [" << m_row(to_vector(g.airframe.inertia)) << "];  % kg m^2, diag(Jxx, Jyy, Jzz)\n";
  o << "rate_box = [" << (g.rates ? m_row(*g.rates) : std::string()) << "];  % |p|, |q|, |r| <= rad/s ([]: M1, M2 typed in)\n";
  o << "attitude_box = [" << (g.attitude ? m_row(*g.attitude) : std::string()) << "];  % |phi|, |theta| <= rad\n";
  return o.str();
}

}  // namespace

std::string shortest_decimal(double v) {
  char buf[40];
  for (int precision = 1; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  std::string s = buf;
  const auto e = s.find_first_of("eE");
  std::string mantissa = s.substr(0, e);
  const std::string exponent = e == std::string::npos ? std::string() : s.substr(e);
  if (mantissa.find('.') == std::string::npos && mantissa.find_first_of("ni") == std::string::npos) mantissa += ".0";
  return mantissa + exponent;
}

std::string gains_export(const json& certificate, GainFormat format, const std::string& certificate_sha256) {
  const GainData g = gather(certificate, certificate_sha256);
  switch (format) {
    case GainFormat::C:
      return to_c(g);
    case GainFormat::Yaml:
      return to_yaml(g);
    case GainFormat::Matlab:
      return to_matlab(g);
  }
  return {};
}

}  // namespace helisynth
