// The verifier of issue 3: re-proves a certificate from its numbers and its embedded problem.
//
// Nothing the solver reported (t, lambda_max, the solver section) is relied on. Every block of
// LMI (31) is rebuilt from the problem and the stored variables, and its definiteness is proven
// by prove_positive_definite with an entrywise bound on the rounding of forming it; an
// infeasibility certificate is re-proven by prove_infeasible against the LMI rebuilt from the
// problem, with the rounding of forming F_k0 bounded. What the solver reported is then checked
// against those proven bounds where they determine it (t, lambda_max), and labelled as not
// proven where they do not (the objective's optimality, the solver section). A wrong
// certificate yields failed checks; only an unreadable one throws.
#include "helisynth/verify.hpp"
#include "proof/verify_checks.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "helisynth/certificate.hpp"
#include "helisynth/closed_loop.hpp"
#include "helisynth/error.hpp"
#include "helisynth/lmi.hpp"
#include "helisynth/json_io.hpp"
#include "helisynth/schemas_embedded.hpp"
#include "helisynth/synthesise.hpp"
#include "proof/directed_rounding.hpp"
#include "formats/format.hpp"

namespace helisynth {
namespace verify_detail {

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
    // The paths where the two documents differ, with the certificate's value and --problem's,
    // tell the user what changed (values as written in the files, cut to a readable length).
    const auto text = [](const json& v) {
      std::string t = v.dump(-1, ' ', false, json::error_handler_t::replace);
      return t.size() > 40 ? t.substr(0, 36) + " ..." : t;
    };
    const auto old_value = [&](const std::string& pointer) {
      try {
        return text(cert.problem.at(json::json_pointer(pointer)));
      } catch (const json::exception&) {
        return std::string("(absent)");  // an "add", also one at the end of an array ("/-")
      }
    };
    const json patch = json::diff(cert.problem, *options.problem);
    std::string where;
    std::size_t listed = 0;
    for (const json& op : patch) {
      if (listed == 4) {
        where += "; ... (" + std::to_string(patch.size() - listed) + " more)";
        break;
      }
      const std::string pointer = op.value("path", std::string());
      where += (listed++ ? "; " : "") + (pointer.empty() ? std::string("/") : pointer) + ": " +
               old_value(pointer) + " in the certificate, " +
               (op.contains("value") ? text(op["value"]) : std::string("(absent)")) + " in --problem";
    }
    out.add("digest", false,
            "--problem (sha256 " + given + ") differs from the embedded problem (sha256 " + embedded + ") at " +
                (where.empty() ? std::string("its serialisation") : where) +
                ": if the change is intended, re-run synth and commit the new certificate");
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

void check_epsilon(const Certificate& cert, const LmiParams& params, Checks& out) {
  const Decision& d = cert.decision;
  const int count = epsilon_count(params);
  std::string bad;
  if (cert.epsilon_count != count) {
    bad = std::to_string(cert.epsilon_count) + " multipliers recorded, the " + to_string(params.form) +
          " form has " + std::to_string(count);
  }
  for (std::size_t i = 0; i < static_cast<std::size_t>(count) && bad.empty(); ++i) {
    const EpsilonSpec& spec = params.epsilon[i];
    const double e = d.epsilon[i];
    const std::string name = "eps" + std::to_string(i + 1);
    const bool used = epsilon_used(params, static_cast<int>(i));
    if (!used) {
      if (!std::isnan(e)) bad = name + " = " + num(e) + " is recorded, but the polytopic rate bound does not use it (must be null)";
      continue;
    }
    if (std::isnan(e)) {
      bad = name + " is null, but the " + std::string(to_string(params.form)) + " form uses it";
    } else if (!spec.free && e != spec.value) {
      bad = name + " = " + num(e) + " but the problem fixes it to " + num(spec.value);
    } else if (spec.free && !(e >= spec.min && e <= spec.max)) {
      bad = name + " = " + num(e) + " is outside the problem's [" + num(spec.min) + ", " +
            num(spec.max) + "]";
    }
  }
  std::string text = "eps = [";
  for (int i = 0; i < count; ++i) {
    const double e = d.epsilon[static_cast<std::size_t>(i)];
    text += (i ? ", " : "") + (std::isnan(e) ? std::string("null") : num(e));
  }
  out.add("epsilon", bad.empty(), bad.empty() ? text + "]" : bad);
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
  if (!(rtol > 0.0 && rtol <= kMaxGainRtol)) {
    out.add("gains", false,
            "tolerance " + detail::sci3(rtol) + " is outside (0, " + detail::sci3(kMaxGainRtol) +
                "]: the gains were not checked");
    return;
  }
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
          "relative error |L1 - P1^-1 X|_F / |P1^-1 X|_F = " + detail::sci3(e1) +
              ", |L2 - P3^-1 Y^T|_F / |P3^-1 Y^T|_F = " + detail::sci3(e2) + (ok ? " <= " : ", tolerance ") +
              detail::sci3(rtol));
}
}  // namespace verify_detail

using namespace verify_detail;

Verdict verify_certificate(const nlohmann::json& certificate, const VerifyOptions& options) {
  // Before anything recursive (the schema validator, copies, the digest's serialiser): a deeply
  // nested value would otherwise exhaust the stack.
  require_nesting_depth(certificate, kMaxNestingDepth);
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
    const bool form_ok = check_form(cert, params, out);
    if (cert.status == SolveStatus::Feasible && form_ok && check_lmi_data(cert, params, out)) {
      params.M1 = cert.lmi_data.M1;
      params.M2 = cert.lmi_data.M2;
      if (params.form == LmiForm::Sound) params.delta = cert.lmi_data.delta;
    }
    if (cert.status == SolveStatus::Feasible) {
      if (check_variables(cert.decision, params, out)) {
        Enclosures enc;
        check_epsilon(cert, params, out);
        check_radius(cert.decision, params, out);
        check_lmi_M(cert.decision, params, out, enc);
        check_lmi_P(cert.decision, out, enc);
        check_shifted("lmi-P1-eps5", "P1-eps5", "P1 - eps5 I", cert.decision.P1,
                      cert.decision.epsilon[4], out, enc);
        check_shifted("lmi-P3-eps6", "P3-eps6", "P3 - eps6 I", cert.decision.P3,
                      cert.decision.epsilon[5], out, enc);
        check_gamma(cert.decision, out, enc);
        bound_enclosures(cert.decision, params, enc);
        check_reported_feasible(cert, params, enc, out);
        check_gains(cert, options.gain_rtol, out);
        if (options.replay) check_replay(cert, certificate.at("replay"), *problem, options.require_replay, out);
      }
    } else {
      if (cert.gains.L1.size() != 0 || cert.gains.L2.size() != 0) {
        out.add("gains", false,
                "an infeasible certificate must not carry gains (gains must be null): no LMI "
                "solution certifies them");
      }
      const std::optional<DualProof> dual = check_dual(cert, params, out);
      if (dual) check_reported_infeasible(cert, params, *dual, out);
      if (options.require_replay) {
        out.add("feasible", false,
                "LMI infeasible (t* = " + sci6(cert.t) + "): --require-replay needs a feasible certificate, "
                "with gains to replay");
      }
    }
    note_unproven(cert, params, out);
    note_claim(cert, params, off_nominal(*problem), out);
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
