// The verifier of issue 3: re-proves a certificate from its numbers and its embedded problem.
//
// Nothing the solver reported (t, lambda_max, the solver section) is relied on. Every block of
// LMI (31) is rebuilt from the problem and the stored variables, and its definiteness is proven
// by prove_positive_definite with an entrywise bound on the rounding of forming it; an
// infeasibility certificate is re-proven by prove_infeasible against the LMI rebuilt from the
// problem. A wrong certificate yields failed checks; only an unreadable one throws.
#include "helisynth/verify.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "helisynth/certificate.hpp"
#include "helisynth/closed_loop.hpp"
#include "helisynth/error.hpp"
#include "helisynth/lmi.hpp"
#include "format.hpp"

namespace helisynth {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using nlohmann::json;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kUnitRoundoff = 0x1p-53;                           // u
constexpr double kEta = std::numeric_limits<double>::denorm_min();  // 2^-1074
// The replay is deterministic (same integrator settings, same inputs, same code); this only
// absorbs a different compiler's contraction of a multiply-add.
constexpr double kReplayRtol = 1e-9;
// Integration settings looser than these give a replay whose verdict could depend on them;
// a certificate recording them is not replayed.
constexpr double kLoosestReplayRtol = 1e-6;
constexpr double kLoosestReplayAtol = 1e-8;

std::string sci(double v) { return detail::sci3(v); }

// A proven lower bound as text, rounded toward zero so that the printed number is itself a
// valid bound (the 1e-6 relative nudge exceeds the half-unit rounding of "%.6e").
std::string sci_lower(double v) {
  return detail::sci6(v > 0.0 ? v * (1.0 - 1e-6) : v * (1.0 + 1e-6));
}

using detail::sci6;

std::string num(double v) { return detail::num6(v); }

std::string vec_text(const std::vector<double>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + num(v[i]);
  return s + "]";
}

// For x >= 0 the nearest double is below next_up(nearest) >= x, also under gradual underflow.
double next_up(double x) { return std::nextafter(x, kInf); }

class Checks {
 public:
  void add(std::string name, bool passed, std::string detail) {
    checks_.push_back({std::move(name), passed, std::move(detail)});
  }
  std::vector<Check> take() { return std::move(checks_); }

 private:
  std::vector<Check> checks_;
};

// ---------------------------------------------------------------------------------------------
// Individual checks.

void check_digest(const Certificate& cert, const VerifyOptions& options, Checks& out) {
  std::string embedded;
  try {
    embedded = problem_digest(cert.problem);
  } catch (const InputError& e) {
    out.add("digest", false, std::string("cannot serialise the embedded problem: ") + e.what());
    return;
  }
  if (embedded != cert.problem_sha256) {
    out.add("digest", false,
            "recorded problem_sha256 " + cert.problem_sha256 +
                " differs from the sha256 of the embedded problem " + embedded +
                " (the embedded problem or the recorded digest was changed)");
    return;
  }
  if (!options.problem) {
    out.add("digest", true, "sha256 of the embedded problem = recorded " + embedded);
    return;
  }
  std::string given;
  try {
    given = problem_digest(*options.problem);
  } catch (const InputError& e) {
    out.add("digest", false, std::string("cannot serialise --problem: ") + e.what());
    return;
  }
  if (given != embedded) {
    // The paths where the two documents differ tell the user what changed.
    const json patch = json::diff(cert.problem, *options.problem);
    std::string where;
    std::size_t listed = 0;
    for (const json& op : patch) {
      if (listed == 4) {
        where += ", ...";
        break;
      }
      where += (listed++ ? ", " : "") + op.value("path", std::string("?"));
    }
    out.add("digest", false,
            "--problem (sha256 " + given + ") differs from the embedded problem (sha256 " +
                embedded + ") at " + (where.empty() ? std::string("its serialisation") : where));
    return;
  }
  out.add("digest", true, "sha256 of the embedded problem = recorded = --problem's " + embedded);
}

bool check_status(const Certificate& cert, Checks& out) {
  switch (cert.status) {
    case SolveStatus::Feasible:
      out.add("status", true, "claims feasible: the variables must satisfy LMI (31) strictly");
      return true;
    case SolveStatus::Infeasible:
      out.add("status", true, "claims infeasible: the dual point must prove it");
      return true;
    case SolveStatus::Inaccurate:
      break;
  }
  out.add("status", false,
          "claimed status 'inaccurate': the solver did not decide, so the certificate proves "
          "nothing");
  return false;
}

// Shapes and exact symmetry of the variables: the LMI of the problem is over symmetric P1, P3
// of its channel count, and a non-symmetric P1 would make assemble_M differ from F(x).
bool check_variables(const Decision& d, const LmiParams& params, Checks& out) {
  const Index n = params.channels;
  std::string bad;
  if (d.P1.rows() != n) {
    bad = "variables are " + std::to_string(d.P1.rows()) + " x " + std::to_string(d.P1.rows()) +
          ", the problem has " + std::to_string(n) + " channels";
  } else if (d.P1 != d.P1.transpose()) {
    bad = "P1 is not exactly symmetric";
  } else if (d.P3 != d.P3.transpose()) {
    bad = "P3 is not exactly symmetric";
  }
  out.add("variables", bad.empty(),
          bad.empty() ? "n = " + std::to_string(n) + ", P1 and P3 exactly symmetric" : bad);
  return bad.empty();
}

void check_epsilon(const Decision& d, const LmiParams& params, Checks& out) {
  std::string bad;
  for (std::size_t i = 0; i < 6 && bad.empty(); ++i) {
    const EpsilonSpec& spec = params.epsilon[i];
    const double e = d.epsilon[i];
    const std::string name = "eps" + std::to_string(i + 1);
    if (!spec.free && e != spec.value) {
      bad = name + " = " + num(e) + " but the problem fixes it to " + num(spec.value);
    } else if (spec.free && !(e >= spec.min && e <= spec.max)) {
      bad = name + " = " + num(e) + " is outside the problem's [" + num(spec.min) + ", " +
            num(spec.max) + "]";
    }
  }
  const std::vector<double> eps(d.epsilon.begin(), d.epsilon.end());
  out.add("epsilon", bad.empty(), bad.empty() ? "eps = " + vec_text(eps) : bad);
}

// gamma_k = k u / (1 - k u), rounded up: 1 - k u is exact for small k, the quotient is not.
double gamma_up(int k) {
  const double ku = k * kUnitRoundoff;
  return next_up(ku / (1.0 - ku));
}

// `claim` is what definiteness of A means ("M(x) < 0 of (31)"), `margin` what the proven lower
// bound on lambda_min(A) bounds ("-lambda_max(M)").
void report_definite(const std::string& name, const std::string& claim, const std::string& margin,
                     const MatrixXd& A, const MatrixXd& err, Checks& out) {
  const DefinitenessProof p = prove_positive_definite(A, err);
  if (p.proven) {
    out.add(name, true,
            "proven margin " + sci_lower(p.lower_bound) + " <= " + margin + ": " + claim + " [" +
                p.detail + "]");
  } else {
    out.add(name, false, claim + " not proven: " + p.detail);
  }
}

void check_lmi_M(const Decision& d, const LmiParams& params, Checks& out) {
  const MatrixXd A = -assemble_M(d, params);  // negation is exact
  // Rounding of forming M. Every entry is a floating-point sum, left to right from an exact
  // 0 + t1, of at most 5 terms (the Pi11 and Pi22 diagonals: two entries of X or P2, eps3 M1,
  // eps4 M1, gamma), each an exact copy or one product. A term meets at most 4 additions and at
  // most one product, and none meets both 4 additions and a product; counting one more for
  // reading M1, M2 or a fixed eps from its decimal text still gives at most 5 roundings, so
  // |fl(m_ij) - m_ij| <= gamma_5 sum_t |t| (Higham, Lemma 3.1 and eq. (3.5)) for the numbers
  // as written in the problem file. assemble_M_magnitude forms sum_t |t| in floating point,
  // which gives at least (1 - gamma_5) sum_t |t|; k = 6 covers that factor, as
  // gamma_5 / (1 - gamma_5) = 5u / (1 - 10u) <= gamma_6. A product that underflows adds at most
  // eta/2 absolutely (sums of subnormals are exact): one eta per entry covers it.
  const MatrixXd mag = assemble_M_magnitude(d, params);
  const double g6 = gamma_up(6);
  MatrixXd err(mag.rows(), mag.cols());
  for (Index j = 0; j < mag.cols(); ++j)
    for (Index i = 0; i < mag.rows(); ++i) err(i, j) = next_up(next_up(g6 * mag(i, j)) + kEta);
  report_definite("lmi-M", "M(x) < 0 of (31), i.e. -M(x) > 0", "-lambda_max(M)", A, err, out);
}

void check_lmi_P(const Decision& d, Checks& out) {
  const Index n = d.P1.rows();
  MatrixXd P(2 * n, 2 * n);
  P << d.P1, d.P2, d.P2.transpose(), d.P3;  // exact copies: no entry error
  report_definite("lmi-P", "[[P1, P2], [P2^T, P3]] > 0 (Theorem 1)", "lambda_min(P)", P,
                  MatrixXd::Zero(2 * n, 2 * n), out);
}

// S - eps I > 0 (eq. (30)). Only the diagonal is computed: one subtraction, which rounds by at
// most u |s - eps| <= u (|s| + |eps|) (exact under gradual underflow), plus at most u |eps| for
// reading a fixed eps from its decimal text: u (|s| + 2 |eps|) in all.
void check_shifted(const std::string& name, const std::string& matrix, const MatrixXd& S,
                   double eps, Checks& out) {
  const Index n = S.rows();
  MatrixXd A = S;
  MatrixXd err = MatrixXd::Zero(n, n);
  for (Index i = 0; i < n; ++i) {
    A(i, i) = S(i, i) - eps;
    err(i, i) = next_up(kUnitRoundoff * next_up(std::fabs(S(i, i)) + 2.0 * std::fabs(eps)));
  }
  report_definite(name, matrix + " > 0 (30)", "lambda_min(" + matrix + ")", A, err, out);
}

void check_gamma(const Decision& d, Checks& out) {
  out.add("gamma", d.gamma > 0.0,
          "gamma = " + num(d.gamma) + (d.gamma > 0.0 ? " > 0" : " is not > 0"));
}

// ||G - R||_F / ||R||_F, with 0/0 = 0.
double relative_error(const MatrixXd& G, const MatrixXd& R) {
  const double diff = (G - R).norm();
  const double scale = R.norm();
  if (diff == 0.0) return 0.0;
  return scale > 0.0 ? diff / scale : kInf;
}

// Solves S L = B for symmetric S by LDLT with pivoting: another factorisation than the LU of
// extract_gains, so a wrong certificate cannot agree with it by sharing a route.
std::optional<MatrixXd> solve_symmetric(const MatrixXd& S, const MatrixXd& B) {
  const Eigen::LDLT<MatrixXd> ldlt(S);
  if (ldlt.info() != Eigen::Success) return std::nullopt;
  const Eigen::VectorXd D = ldlt.vectorD();
  if ((D.array() == 0.0).any() || !D.allFinite()) return std::nullopt;
  MatrixXd L = ldlt.solve(B);
  if (!L.allFinite()) return std::nullopt;
  return L;
}

void check_gains(const Certificate& cert, double rtol, Checks& out) {
  const Decision& d = cert.decision;
  const Index n = d.P1.rows();
  const Gains& g = cert.gains;
  if (g.L1.size() == 0 || g.L2.size() == 0) {
    out.add("gains", false, "a feasible certificate must carry gains L1, L2");
    return;
  }
  if (g.L1.rows() != n || g.L1.cols() != n || g.L2.rows() != n || g.L2.cols() != n) {
    out.add("gains", false,
            "gains are " + std::to_string(g.L1.rows()) + "x" + std::to_string(g.L1.cols()) +
                " and " + std::to_string(g.L2.rows()) + "x" + std::to_string(g.L2.cols()) +
                ", the variables are " + std::to_string(n) + "x" + std::to_string(n));
    return;
  }
  const std::optional<MatrixXd> L1 = solve_symmetric(d.P1, d.X);  // L1 = P1^-1 X (Theorem 1)
  const std::optional<MatrixXd> L2 =
      solve_symmetric(d.P3, MatrixXd(d.Y.transpose()));  // L2 = P3^-1 Y^T
  if (!L1 || !L2) {
    out.add("gains", false, std::string(!L1 ? "P1" : "P3") + " is singular: no gains to compare");
    return;
  }
  const double e1 = relative_error(g.L1, *L1);
  const double e2 = relative_error(g.L2, *L2);
  const bool ok = e1 <= rtol && e2 <= rtol;
  out.add("gains", ok,
          "relative error |L1 - P1^-1 X|_F / |P1^-1 X|_F = " + sci(e1) +
              ", |L2 - P3^-1 Y^T|_F / |P3^-1 Y^T|_F = " + sci(e2) + (ok ? " <= " : ", tolerance ") +
              sci(rtol));
}

void check_dual(const Certificate& cert, const LmiParams& params, Checks& out) {
  const Lmi lmi = build_lmi(params);
  if (cert.dual.empty()) {
    out.add("dual", false, "an infeasible certificate must carry the dual matrices Z_k");
    return;
  }
  if (cert.dual.size() != lmi.blocks.size()) {
    out.add("dual", false,
            std::to_string(cert.dual.size()) + " dual blocks, the problem's LMI has " +
                std::to_string(lmi.blocks.size()));
    return;
  }
  std::vector<MatrixXd> Z;
  double asymmetry = 0.0;
  for (std::size_t k = 0; k < lmi.blocks.size(); ++k) {
    const AffineBlock& b = lmi.blocks[k];
    const DualBlock& z = cert.dual[k];
    if (z.name != b.name || z.Z.rows() != b.size || z.Z.cols() != b.size) {
      out.add("dual", false,
              "dual block " + std::to_string(k) + " is '" + z.name + "' " +
                  std::to_string(z.Z.rows()) + "x" + std::to_string(z.Z.cols()) +
                  ", the problem's LMI has '" + b.name + "' " + std::to_string(b.size) + "x" +
                  std::to_string(b.size));
      return;
    }
    // The proof is run on the symmetric part of Z_k, which is exactly symmetric as computed
    // ((a + b) / 2 and (b + a) / 2 round alike) and is checked in full like any dual point:
    // a solver that returns mu S^-1 without symmetrising it still has its proof checked.
    const MatrixXd sym = (z.Z + z.Z.transpose()) * 0.5;
    asymmetry = std::max(asymmetry, (z.Z - z.Z.transpose()).cwiseAbs().maxCoeff());
    Z.push_back(sym);
  }
  const DualProof p = prove_infeasible(lmi, Z);
  const std::string numbers =
      "sum <Z,F0> >= " + sci6(p.objective_lower) + ", sum |r_i| <= " + sci6(p.residual_l1_upper) +
      ", proven radius " + sci6(p.radius) +
      (asymmetry > 0.0 ? "; Z_k symmetrised, max |Z - Z^T| = " + sci(asymmetry) : std::string());
  if (!p.proven) {
    out.add("dual", false, "infeasibility not proven: " + p.detail + " (" + numbers + ")");
    return;
  }
  // The claim is "no strictly feasible x with |x|_2 <= R"; |x|_2 <= R implies |x|_inf <= R, so
  // a proof for |x|_inf <= radius covers it when radius >= R.
  if (p.radius >= params.radius) {
    out.add("dual", true,
            numbers + " >= problem radius " + sci(params.radius) +
                ": no x with |x|_2 <= " + sci(params.radius) + " satisfies LMI (31) strictly");
  } else {
    out.add("dual", false,
            "infeasibility proven only within |x|_inf <= " + sci(p.radius) +
                ", the problem's radius is " + sci(params.radius) + " (" + numbers + ")");
  }
}

// Recorded replay summary: the fields the comparison needs, or a reason they are unusable.
struct RecordedReplay {
  bool constraints_held = false;
  std::array<double, 4> e1{}, e2{};
};

std::optional<RecordedReplay> read_recorded(const json& r, std::string& why) {
  RecordedReplay out;
  const auto held = r.find("constraints_held");
  if (held == r.end() || !held->is_boolean()) {
    why = "recorded replay has no boolean constraints_held";
    return std::nullopt;
  }
  out.constraints_held = held->get<bool>();
  for (const char* key : {"max_e1_ratio", "max_e2_ratio"}) {
    const auto v = r.find(key);
    if (v == r.end() || !v->is_array() || v->size() != 4) {
      why = std::string("recorded replay has no 4-vector ") + key;
      return std::nullopt;
    }
    auto& dst = std::string(key) == "max_e1_ratio" ? out.e1 : out.e2;
    for (std::size_t i = 0; i < 4; ++i) {
      if (!(*v)[i].is_number()) {
        why = std::string("recorded replay ") + key + "/" + std::to_string(i) + " is not a number";
        return std::nullopt;
      }
      dst[i] = (*v)[i].get<double>();
    }
  }
  return out;
}

bool close(double a, double b) {
  return std::fabs(a - b) <= kReplayRtol * std::max(std::fabs(a), std::fabs(b));
}

// The integration settings the certificate's replay records, if they are ones a verdict can
// rest on.
std::optional<SimulationSettings> recorded_settings(const Certificate& cert, std::string& why) {
  if (!cert.replay) {
    why = "the certificate records no replay summary";
    return std::nullopt;
  }
  const IntegrationInfo& in = cert.replay->integration;
  SimulationSettings set;
  set.integrator = in.method;
  set.rtol = in.rtol;
  set.atol = in.atol;
  set.step = in.step;
  if (!(set.rtol > 0 && set.rtol <= kLoosestReplayRtol && set.atol > 0 &&
        set.atol <= kLoosestReplayAtol && std::isfinite(set.step) && set.step >= 0)) {
    why = "recorded integration settings (rtol " + sci(set.rtol) + ", atol " + sci(set.atol) +
          ") are looser than rtol " + sci(kLoosestReplayRtol) + ", atol " +
          sci(kLoosestReplayAtol) + ": a verdict would depend on them";
    return std::nullopt;
  }
  return set;
}

// The LMI data the certificate claims to have been solved with must be at least what the
// embedded airframe and rate box give (LMI (31) only gets harder as M1, M2 grow, since eps3,
// eps4 > 0), and the proof then uses the recorded data.
bool check_lmi_data(const Certificate& cert, const LmiParams& params, Checks& out) {
  const LmiData& d = cert.lmi_data;
  const bool same_box = d.rates.has_value() == params.rate_box.has_value() &&
                        (!d.rates || *d.rates == *params.rate_box);
  if (!same_box) {
    out.add("lmi-data", false, "recorded rate box differs from the embedded problem's lmi.lipschitz");
    return false;
  }
  const std::string numbers = "recorded M1 = " + num(d.M1) + ", M2 = " + num(d.M2) +
                              "; from the problem M1 = " + num(params.M1) + ", M2 = " +
                              num(params.M2) +
                              (params.rate_box ? " (airframe over the rate box, rounded up)" : "");
  if (!(d.M1 >= params.M1 && d.M2 >= params.M2 && std::isfinite(d.M1) && std::isfinite(d.M2))) {
    out.add("lmi-data", false, "the LMI data is smaller than the problem's: " + numbers);
    return false;
  }
  out.add("lmi-data", true, numbers);
  return true;
}

void check_replay(const Certificate& cert, const Problem& problem, Checks& out) {
  if (!problem.scenario || !problem.controller) {
    out.add("replay", true, "no scenario: nothing to replay");
    return;
  }
  std::string unusable;
  const std::optional<SimulationSettings> recorded = recorded_settings(cert, unusable);
  bool spec_box = false;
  SimulationSummary s;
  try {
    const ClosedLoopSpec spec = make_closed_loop_spec(
        problem, cert.gains.L1, cert.gains.L2, cert.decision.epsilon[0], cert.decision.epsilon[1]);
    spec_box = spec.rate_box.has_value();
    SimulationSettings settings = recorded.value_or(SimulationSettings{});
    settings.law = problem.controller->law;
    s = simulate(spec, settings);
  } catch (const InputError& e) {
    out.add("replay", false, std::string("cannot replay the closed loop: ") + e.what());
    return;
  }
  const std::vector<double> e1(s.max_e1_ratio.data(), s.max_e1_ratio.data() + 4);
  const std::vector<double> e2(s.max_e2_ratio.data(), s.max_e2_ratio.data() + 4);
  // The Lipschitz-type ratio is reported, not judged: above 1 the LMI's assumption did not
  // hold along this run, so the replay (not the theorem) is what shows these bounds held.
  const std::string ratios =
      "max |e1|/kb1 = " + vec_text(e1) + ", max |e2|/kb2 = " + vec_text(e2) +
      ", max |F|^2/(M1|x1til|^2 + M2|x2til|^2) = " + num(s.max_lipschitz_ratio) +
      (s.max_lipschitz_ratio > 1.0 ? " (> 1: the LMI's Lipschitz-type bound did not hold along this run)" : "") +
      (spec_box ? ", max |w|/rate box = " + vec_text({s.max_rate_ratio(0), s.max_rate_ratio(1), s.max_rate_ratio(2)}) +
                      " (x2 and x2hat stayed in the certified domain)"
                : "");
  std::string bad;
  if (!decided(s)) {
    bad = "the replay gives no verdict: " + s.failure->reason;
  } else if (!s.constraints_held) {
    bad = s.failure && s.failure->kind == FailureKind::Domain
              ? "the closed loop with the certified gains leaves the certified domain"
              : "the closed loop with the certified gains violates a constraint";
    if (s.failure) {
      bad += " at t = " + num(s.failure->time) +
             (s.failure->channel.empty() ? "" : " (" + s.failure->channel + ")") + ": " +
             s.failure->reason;
    }
  }
  std::string why = unusable;
  std::optional<RecordedReplay> rec;
  if (why.empty()) rec = read_recorded(to_json(*cert.replay), why);
  if (rec) {
    if (rec->constraints_held != s.constraints_held) {
      why = std::string("recorded constraints_held = ") +
            (rec->constraints_held ? "true" : "false") + ", replay gives " +
            (s.constraints_held ? "true" : "false");
    }
    for (std::size_t i = 0; i < 4 && why.empty(); ++i) {
      if (!close(rec->e1[i], s.max_e1_ratio(static_cast<Index>(i))) ||
          !close(rec->e2[i], s.max_e2_ratio(static_cast<Index>(i)))) {
        const std::vector<double> r1(rec->e1.begin(), rec->e1.end());
        const std::vector<double> r2(rec->e2.begin(), rec->e2.end());
        why = "recorded max ratios " + vec_text(r1) + ", " + vec_text(r2) +
              " differ from the replay beyond " + sci(kReplayRtol) + " relative";
      }
    }
  }
  if (!why.empty()) bad += (bad.empty() ? "" : "; ") + why;
  out.add(
      "replay", bad.empty(),
      (bad.empty() ? std::string("every constraint held, recorded summary agrees; ") : bad + "; ") +
          ratios);
}

}  // namespace

Verdict verify_certificate(const nlohmann::json& certificate, const VerifyOptions& options) {
  const Certificate cert = certificate_from_json(certificate);

  Verdict v;
  v.status = to_string(cert.status);
  Checks out;
  check_digest(cert, options, out);

  std::optional<Problem> problem;
  try {
    problem = problem_from_json(cert.problem);
    out.add("problem", true,
            "embedded problem '" + problem->name + "' is valid (" +
                std::to_string(problem->lmi.channels) + " channels)");
  } catch (const InputError& e) {
    out.add("problem", false, std::string("embedded problem is invalid: ") + e.what());
  }

  const bool decided = check_status(cert, out);
  if (problem && decided) {
    LmiParams params = problem->lmi;
    if (cert.status == SolveStatus::Feasible && check_lmi_data(cert, params, out)) {
      params.M1 = cert.lmi_data.M1;
      params.M2 = cert.lmi_data.M2;
    }
    if (cert.status == SolveStatus::Feasible) {
      if (check_variables(cert.decision, params, out)) {
        check_epsilon(cert.decision, params, out);
        check_lmi_M(cert.decision, params, out);
        check_lmi_P(cert.decision, out);
        check_shifted("lmi-P1-eps5", "P1 - eps5 I", cert.decision.P1, cert.decision.epsilon[4],
                      out);
        check_shifted("lmi-P3-eps6", "P3 - eps6 I", cert.decision.P3, cert.decision.epsilon[5],
                      out);
        check_gamma(cert.decision, out);
        check_gains(cert, options.gain_rtol, out);
        if (options.replay) check_replay(cert, *problem, out);
      }
    } else {
      check_dual(cert, params, out);
    }
  }

  v.checks = out.take();
  v.valid = std::all_of(v.checks.begin(), v.checks.end(), [](const Check& c) { return c.passed; });
  return v;
}

nlohmann::json to_json(const Verdict& v) {
  json checks = json::array();
  for (const Check& c : v.checks) {
    checks.push_back({{"name", c.name}, {"passed", c.passed}, {"detail", c.detail}});
  }
  return {{"valid", v.valid}, {"status", v.status}, {"checks", checks}};
}

}  // namespace helisynth
