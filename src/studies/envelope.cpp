// The certified envelope: largest feasible scale along one key, and the rate/attitude trade-off.
#include "helisynth/envelope.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "formats/format.hpp"
#include "helisynth/error.hpp"
#include "helisynth/problem.hpp"
#include "helisynth/problem_edit.hpp"
#include "helisynth/synthesise.hpp"
#include "studies/feasibility_probe.hpp"

namespace helisynth {
namespace {

using nlohmann::json;

struct Probe {
  bool feasible = false;
  double t = 0.0;
};

Probe probe(const json& doc, const std::string& key, double scale, const ScaleSearchSettings& settings) {
  json scaled = doc;
  scale_key(scaled, key, scale);
  const FrontierProbe p = detail::feasibility_probe(scaled, scale, settings.solver);
  return {p.status == SolveStatus::Feasible, p.t};
}

}  // namespace

LargestScale largest_scale(const json& doc, const std::string& key, double lo, double hi,
                           const ScaleSearchSettings& settings) {
  if (!(lo > 0 && hi > lo && std::isfinite(hi))) {
    throw InputError("", "scale bracket must satisfy 0 < lo < hi, got [" + detail::num6(lo) + ", " + detail::num6(hi) + "]");
  }
  if (!(settings.tol > 0 && settings.tol < 1)) {
    throw InputError("", "--tol must be in (0, 1), got " + detail::num6(settings.tol));
  }
  numeric_key(doc, key);
  LargestScale r;
  const Probe at_hi = probe(doc, key, hi, settings);
  const Probe at_lo = probe(doc, key, lo, settings);
  r.solves = 2;
  if (at_hi.feasible) {
    r.found = r.feasible_at_hi = true;
    r.scale_lo = r.scale_hi = hi;
    r.t_lo = r.t_hi = at_hi.t;
  } else if (!at_lo.feasible) {
    r.scale_lo = r.scale_hi = lo;
    r.t_lo = r.t_hi = at_lo.t;
    r.values = nullptr;
    return r;
  } else {
    r.found = true;
    double a = lo, b = hi;
    r.t_lo = at_lo.t;
    r.t_hi = at_hi.t;
    // Geometric midpoints: the scales span decades. Stops at one ulp whatever tol says.
    while (b - a > settings.tol * b) {
      const double mid = std::sqrt(a) * std::sqrt(b);
      if (!(mid > a && mid < b)) break;
      const Probe m = probe(doc, key, mid, settings);
      ++r.solves;
      if (m.feasible) {
        a = mid;
        r.t_lo = m.t;
      } else {
        b = mid;
        r.t_hi = m.t;
      }
    }
    r.scale_lo = a;
    r.scale_hi = b;
  }
  json at = doc;
  scale_key(at, key, r.scale_lo);
  r.values = at[numeric_key(at, key)];
  return r;
}

double attitude_scale_limit(const json& doc) {
  const json& a = doc[numeric_key(doc, "lmi.lipschitz.attitude")];
  double largest = 0.0;
  for (const json& v : a) largest = std::max(largest, v.get<double>());
  // The largest s with s * largest < pi/2 in floating point (the box must stay open).
  double s = kHalfPi / largest;
  while (s * largest >= kHalfPi) s = std::nextafter(s, 0.0);
  return s;
}

EnvelopePoint envelope_point(const json& doc, double rates_scale, double attitude_lo,
                             const ScaleSearchSettings& settings) {
  const Problem problem = problem_from_json(doc);
  if (problem.lmi.form != LmiForm::Sound || !problem.lmi.rate_box || !problem.lmi.attitude_box) {
    throw InputError("/lmi/lipschitz", "the envelope needs the sound form with lmi.lipschitz.rates and "
                                       "lmi.lipschitz.attitude (the boxes whose trade-off it maps)");
  }
  EnvelopePoint p;
  p.rates_scale = rates_scale;
  json at = doc;
  scale_key(at, "lmi.lipschitz.rates", rates_scale);
  p.rates = at[numeric_key(at, "lmi.lipschitz.rates")];
  const double limit = attitude_scale_limit(at);
  if (!(attitude_lo < limit)) {
    throw InputError("", "--attitude-lo " + detail::num6(attitude_lo) + " is not below the largest scale " +
                             detail::num6(limit) + " that keeps the attitude box inside (0, pi/2)");
  }
  p.attitude = largest_scale(at, "lmi.lipschitz.attitude", attitude_lo, limit, settings);
  return p;
}

json to_json(const EnvelopePoint& p) {
  const LargestScale& a = p.attitude;
  const json null;
  return {{"rates_scale", p.rates_scale},
          {"rates", p.rates},
          {"attitude_scale_lo", a.found ? json(a.scale_lo) : null},
          {"attitude_scale_hi", a.found && !a.feasible_at_hi ? json(a.scale_hi) : null},
          {"attitude", a.found ? a.values : null},
          {"t_lo", a.found ? json(a.t_lo) : null},
          {"t_hi", a.t_hi},
          {"solves", a.solves}};
}

}  // namespace helisynth
