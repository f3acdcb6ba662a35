#pragma once
// The certified envelope in numbers (issue 14): the largest box of a given shape for which the
// LMI is strictly feasible, along one key (largest_scale), and its trade-off between the body-rate
// box and the attitude box of the sound form (rate_attitude_envelope).
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "helisynth/solve.hpp"

namespace helisynth {

/// Every setting with its default, in one place.
struct ScaleSearchSettings {
  double tol = 1e-3;  // bisection stops when hi - lo <= tol * hi
  SolverSettings solver;
};

/// The largest s in [lo, hi] at which the problem with `key` multiplied by s is strictly
/// feasible, by geometric bisection on the sign of t* (assumed to change once in [lo, hi]):
/// found = false when it is not strictly feasible at lo (no box of this shape down to lo);
/// feasible_at_hi when it is already feasible at hi (then scale_lo = scale_hi = hi). An
/// inaccurate solve counts as not feasible, so scale_lo is always a factor at which the LMI
/// was solved strictly feasible.
struct LargestScale {
  bool found = false;
  bool feasible_at_hi = false;
  double scale_lo = 0.0;
  double scale_hi = 0.0;
  double t_lo = 0.0;  // t* at scale_lo
  double t_hi = 0.0;  // t* at scale_hi (or at lo when !found)
  nlohmann::json values;  // the key's value at scale_lo (null when !found)
  int solves = 0;
};
LargestScale largest_scale(const nlohmann::json& doc, const std::string& key, double lo, double hi,
                           const ScaleSearchSettings& settings = {});

/// The largest factor by which lmi.lipschitz.attitude can be multiplied and stay inside the
/// attitude domain (each bound < pi/2).
double attitude_scale_limit(const nlohmann::json& doc);

/// One point of the envelope: the rate box at rates_scale times the problem's, and the largest
/// attitude box of the problem's shape that is certifiable with it.
struct EnvelopePoint {
  double rates_scale = 0.0;
  nlohmann::json rates;      // lmi.lipschitz.rates at rates_scale
  LargestScale attitude;     // over lmi.lipschitz.attitude
};

nlohmann::json to_json(const EnvelopePoint& p);

/// For each rate scale, largest_scale over the attitude box in [lo, attitude_scale_limit].
/// The problem must be of the sound form with lmi.lipschitz.rates and .attitude (InputError).
EnvelopePoint envelope_point(const nlohmann::json& doc, double rates_scale, double attitude_lo,
                             const ScaleSearchSettings& settings = {});

}  // namespace helisynth
