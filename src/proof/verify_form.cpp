// Which LMI the certificate claims (form, rate bound, vertices, LMI data) against its embedded
// problem, and the one line of what a valid certificate of that form proves.
#include "helisynth/verify.hpp"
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
#include "proof/verify_checks.hpp"

namespace helisynth::verify_detail {

std::string box_text(const std::optional<Eigen::Vector3d>& rates, const std::optional<Eigen::Vector2d>& attitude) {
  std::string text;
  if (rates) text += "rate box " + vec_text({(*rates)(0), (*rates)(1), (*rates)(2)}) + " rad/s";
  if (attitude) text += (text.empty() ? "" : ", ") + std::string("attitude box ") + vec_text({(*attitude)(0), (*attitude)(1)}) + " rad";
  return text;
}

// The vertex blocks the certificate records must be exactly those re-formed from the embedded
// problem (names, order and the six signed rate values of each).
bool check_vertices(const Certificate& cert, const LmiParams& params, Checks& out) {
  const std::vector<RateVertex> vs = rate_vertices(params);
  const auto& rec = cert.lmi_data.vertices;
  std::string bad;
  if (rec.size() != vs.size()) {
    bad = std::to_string(rec.size()) + " vertices recorded, the problem's rate box has " + std::to_string(vs.size());
  }
  for (std::size_t k = 0; k < vs.size() && bad.empty(); ++k) {
    if (rec[k].first != vs[k].name) {
      bad = "vertex " + std::to_string(k) + " is recorded as '" + rec[k].first + "', the problem's is '" + vs[k].name + "'";
    } else if (rec[k].second != vs[k].rates) {
      bad = "vertex " + vs[k].name + " records rates " + vec_text({rec[k].second.begin(), rec[k].second.end()}) +
            ", the problem's rate box gives " + vec_text({vs[k].rates.begin(), vs[k].rates.end()});
    }
  }
  out.add("vertices", bad.empty(),
          bad.empty() ? "the 64 recorded vertices (names and signed rates) are those of the problem's rate box" : bad);
  return bad.empty();
}

// The form label and the domain the certificate claims must be the digest-protected embedded
// problem's: a relabelled form would be checked as the wrong LMI, an enlarged box would claim
// a domain the LMI data was not derived over.
bool check_form(const Certificate& cert, const LmiParams& params, Checks& out) {
  const LmiData& d = cert.lmi_data;
  std::string bad;
  if (d.form != params.form) {
    bad = "recorded form '" + std::string(to_string(d.form)) + "' differs from the embedded problem's '" +
          to_string(params.form) + "'";
  } else if (d.rates.has_value() != params.rate_box.has_value() || (d.rates && *d.rates != *params.rate_box)) {
    bad = "recorded rate box differs from the embedded problem's lmi.lipschitz.rates";
  } else if (d.rate_bound != params.rate_bound) {
    bad = "recorded rate bound '" + std::string(to_string(d.rate_bound)) + "' differs from the embedded problem's '" +
          to_string(params.rate_bound) + "'";
  } else if (d.attitude.has_value() != params.attitude_box.has_value() ||
             (d.attitude && *d.attitude != *params.attitude_box)) {
    bad = "recorded attitude box differs from the embedded problem's lmi.lipschitz.attitude";
  }
  const std::string version = cert.format_version < 2 ? " (format version 1: read as the paper form, version-1 fields)" : "";
  const std::string bound = params.rate_bound == RateBound::Polytopic ? ", polytopic rate bound" : "";
  out.add("form", bad.empty(), bad.empty() ? std::string(to_string(params.form)) + " form" + bound + version : bad);
  if (bad.empty() && params.rate_bound == RateBound::Polytopic) return check_vertices(cert, params, out);
  return bad.empty();
}

// The LMI data the certificate claims to have been solved with must be at least what the
// embedded problem gives (the LMI only gets harder as M1, M2 grow, since eps3, eps4 > 0, and as
// delta grows, since eps7, eps8 > 0), and the proof then uses the recorded data.
bool check_lmi_data(const Certificate& cert, const LmiParams& params, Checks& out) {
  const LmiData& d = cert.lmi_data;
  const bool sound = params.form == LmiForm::Sound;
  const bool derived = params.rate_box.has_value();
  std::string numbers = "recorded M1 = " + num(d.M1) + ", M2 = " + num(d.M2) +
                        (sound ? ", delta = " + num(d.delta) : "") + "; from the problem M1 = " +
                        num(params.M1) + ", M2 = " + num(params.M2) +
                        (sound ? ", delta = " + num(params.delta) : "") +
                        (derived ? " (airframe over the " + box_text(params.rate_box, params.attitude_box) + ", rounded up)" : "");
  const bool data_ok = d.M1 >= params.M1 && d.M2 >= params.M2 && std::isfinite(d.M1) && std::isfinite(d.M2) &&
                       (!sound || (d.delta >= params.delta && std::isfinite(d.delta)));
  if (!data_ok) {
    out.add("lmi-data", false, "the LMI data is smaller than the problem's: " + numbers);
    return false;
  }
  out.add("lmi-data", true, numbers);
  return true;
}

// What a valid certificate of this form proves, in one line (and no more than that).
void note_claim(const Certificate& cert, const LmiParams& params, bool off_nominal_replay, Checks& out) {
  if (cert.status != SolveStatus::Feasible) return;
  const std::string decay = params.decay_rate > 0.0 ? " with decay rate alpha = " + num(params.decay_rate) +
                                                          " (V3' <= -2 alpha V3)" : "";
  std::string claim;
  if (params.form == LmiForm::Paper) {
    claim = "paper form: LMI (31) holds" + decay + "; its derivation takes f1(x1) = I, so the observer-error "
            "bound of Theorem 1 is not proven where roll or pitch is non-zero";
  } else if (params.rate_box) {
    claim = "sound form: the observer-error bound of Theorem 1" + decay + " holds for trajectories whose x1 "
            "stays in the attitude box and whose x2, x2hat stay in the rate box (" +
            box_text(params.rate_box, params.attitude_box) + "); that the boxes hold is checked on the "
            "replayed trajectory only";
  } else {
    claim = "sound form with typed-in data: the observer-error bound of Theorem 1" + decay + " holds where "
            "|F|^2 <= M1 |x1til|^2 + M2 |x2til|^2 and |H(Omega) - I|_2 <= delta; the tool did not derive "
            "M1, M2, delta, so that domain is not stated";
  }
  if (off_nominal_replay) {
    claim += "; the embedded scenario is off nominal, so its replay is empirical: the proof does not cover it";
  }
  out.add("claim", true, claim);
}

}  // namespace helisynth::verify_detail
