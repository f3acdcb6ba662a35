// Problem files: parse, validate against schemas/problem.schema.json, check what a schema cannot
// express, convert to Problem (MODEL.md sections 1-6).
//
// Every rejection is an InputError whose path is a JSON pointer into the document and whose
// reason is one line that names what was expected and what was found.
#include "helisynth/problem.hpp"

#include <cerrno>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <valijson/validation_results.hpp>
#include <vector>

#include "helisynth/error.hpp"
#include "helisynth/json.hpp"
#include "helisynth/lipschitz.hpp"
#include "formats/json_text.hpp"
#include "formats/problem_read.hpp"
#include "formats/schema_messages.hpp"
#include "helisynth/schemas_embedded.hpp"
#include "helisynth/sha256.hpp"
#include "formats/format.hpp"
#include "proof/directed_rounding.hpp"

namespace helisynth {
namespace {

using nlohmann::json;

constexpr int kHelicopterChannels = 4;
// Same bound as lmi.channels' "maximum" in the schema. The barrier solver's Newton step is dense
// over the ~5 n^2 decision variables of (31); at n = 32 that Hessian is already 4129^2 doubles.
constexpr std::int64_t kMaxChannels = 32;

using detail::approx_text;
using detail::array_of;
using detail::child;
using detail::finite_number;
using detail::member;
using detail::nonnegative_number;
using detail::object_at;
using detail::optional_number;
using detail::positive_number;
using detail::required_member;
using detail::vector_of;
using detail::read_controller;
using detail::read_gains;
using detail::read_scenario;
using detail::describe;
using detail::number_text;
using detail::quoted;

// ---------------------------------------------------------------------------------------------
// Conversion. The schema has already checked keys, types and simple ranges; the readers below
// re-check the types they rely on (so that no nlohmann type_error can escape whatever the schema
// says) and add what a schema cannot say: finiteness and relations between values.

std::string string_member(const json& object, const char* key, const std::string& path) {
  const json* value = member(object, key);
  if (value == nullptr) return {};
  const std::string at = child(path, key);
  if (!value->is_string()) throw InputError(at, "expected a string, got " + describe(*value));
  // The certificate embeds the document and hashes its serialisation, which needs valid UTF-8.
  try {
    (void)value->dump();
  } catch (const json::type_error&) {
    throw InputError(at, "is not valid UTF-8");
  }
  return value->get<std::string>();
}

using detail::choice;

Airframe read_airframe(const json& value, const std::string& path) {
  const json& object = object_at(value, path);
  Airframe airframe;
  airframe.mass = positive_number(required_member(object, "mass", path), child(path, "mass"));
  airframe.gravity = optional_number(object, "gravity", path, airframe.gravity, positive_number);
  airframe.inertia = vector_of<3>(required_member(object, "inertia", path), child(path, "inertia"),
                                  positive_number);
  if (const json* limits = member(object, "limits")) {
    airframe.limits = detail::read_actuator_limits(*limits, child(path, "limits"));
  }
  return airframe;
}

EpsilonSpec read_interval(const json& value, const std::string& path) {
  const json& object = object_at(value, path);
  EpsilonSpec spec;
  spec.free = true;
  spec.min = positive_number(required_member(object, "min", path), child(path, "min"));
  spec.max = positive_number(required_member(object, "max", path), child(path, "max"));
  if (spec.min > spec.max) {
    throw InputError(child(path, "min"), "min " + number_text(object.at("min")) + " > max " +
                                             number_text(object.at("max")));
  }
  // A box of one point is that number: as a free variable it would have no interior.
  if (spec.min == spec.max) spec = EpsilonSpec{false, spec.min, 0.0, 0.0};
  return spec;
}

// lmi.epsilon: `count` entries (6 for the paper form, 8 for the sound form), each a number or
// {min, max}; or one {min, max} object for every multiplier the form uses. With the polytopic
// rate bound, entries 3 and 4 (eps3, eps4) do not enter the LMI and must be null.
std::array<EpsilonSpec, kMaxEpsilon> read_epsilon(const json& value, const std::string& path,
                                                  const LmiParams& lmi) {
  const int count = epsilon_count(lmi);
  const bool polytopic = lmi.rate_bound == RateBound::Polytopic;
  std::array<EpsilonSpec, kMaxEpsilon> eps{};
  if (value.is_object()) {
    eps.fill(read_interval(value, path));
    for (int i = 0; i < kMaxEpsilon; ++i)
      if (!epsilon_used(lmi, i)) eps[static_cast<std::size_t>(i)] = EpsilonSpec{};
    return eps;
  }
  const std::string form_text = std::string(to_string(lmi.form)) + " form" +
                                (polytopic ? " with the polytopic rate bound" : "");
  const std::string what = std::to_string(count) + " entries for the " + form_text + " (eps1..eps" +
                           std::to_string(count) + (polytopic ? ", entries 3 and 4 null" : "") + ")";
  if (!value.is_array()) {
    throw InputError(path, "expected a list of " + what +
                               ", each a number or a {min, max} object, or one {min, max} object; got " +
                               describe(value));
  }
  if (value.size() != static_cast<std::size_t>(count)) {
    throw InputError(path, "expected " + what + ", got " + std::to_string(value.size()));
  }
  for (std::size_t i = 0; i < static_cast<std::size_t>(count); ++i) {
    const std::string at = child(path, i);
    const bool used = epsilon_used(lmi, static_cast<int>(i));
    if (!used) {
      if (!value[i].is_null()) {
        throw InputError(at, "eps" + std::to_string(i + 1) + " does not enter the " + form_text +
                                 " (MODEL.md 4c): it must be null, got " + describe(value[i]));
      }
      continue;
    }
    if (value[i].is_null()) {
      throw InputError(at, "eps" + std::to_string(i + 1) + " enters the " + form_text +
                               ": expected a number or a {min, max} object, got null (null is "
                               "only for entries 3 and 4 with lmi.rate_bound \"polytopic\")");
    }
    if (value[i].is_object()) {
      eps[i] = read_interval(value[i], at);
    } else {
      eps[i].value = positive_number(value[i], at);
    }
  }
  return eps;
}

// a_i of MODEL.md 4a in floating point, with a proven bound on |fl(a_i) - a_i| for the inertia
// as written in decimal. a1 = (Jyy - Jzz) / Jxx is formed from three numbers each read with one
// rounding, one subtraction, one division: fl(a1) = (Jyy (1 + d1) - Jzz (1 + d2)) (1 + d3) /
// (Jxx (1 + d4)) (1 + d5) with |d_k| <= u, so |fl(a1) - a1| <= gamma_5 (|Jyy| + |Jzz|) / Jxx
// (Higham, Lemma 3.1; the difference may cancel, so the bound is relative to the sum). The
// bound is evaluated from the floating-point values with gamma_7 and upward rounding, which
// covers |J| versus |fl(J)| and the rounding of evaluating it.
void polytopic_coefficients(const Airframe& airframe, LmiParams& lmi) {
  const Eigen::Vector3d& J = airframe.inertia;
  for (int i = 0; i < 3; ++i) {
    const double ja = J(i), jb = J((i + 1) % 3), jc = J((i + 2) % 3);
    lmi.rate_coefficients(i) = (jb - jc) / ja;
    lmi.rate_coefficient_error(i) =
        detail::mul_up(detail::gamma_up(7), detail::div_up(detail::add_up(std::fabs(jb), std::fabs(jc)), ja));
  }
}

// lmi.rate_bound and what the polytopic bound needs: the derived rate box (lmi.lipschitz.rates),
// the corrected layout, 4 channels (D couples the channels).
void read_rate_bound(const json& object, const std::string& path, const Airframe& airframe,
                     LmiParams& lmi) {
  const json* bound = member(object, "rate_bound");
  if (bound == nullptr) return;
  const std::string at = child(path, "rate_bound");
  lmi.rate_bound = choice<RateBound>(*bound, at);
  if (lmi.rate_bound == RateBound::Norm) return;
  if (!lmi.rate_box) {
    throw InputError(at, "the polytopic rate bound needs lmi.lipschitz.rates (the vertex matrices "
                         "are formed from the airframe over the rate box), got typed-in M1, M2");
  }
  if (lmi.layout != LmiLayout::Corrected) {
    throw InputError(child(path, "layout"),
                     "the polytopic rate bound is defined in the corrected layout only (MODEL.md 4c), got \"" +
                         std::string(enum_name(lmi.layout)) + "\"");
  }
  if (lmi.channels != kHelicopterChannels) {
    throw InputError(child(path, "channels"), "the polytopic rate bound needs lmi.channels = 4, got " +
                                                  std::to_string(lmi.channels));
  }
  polytopic_coefficients(airframe, lmi);
}

int read_channels(const json& value, const std::string& path) {
  if (!value.is_number_integer()) {
    throw InputError(path, "expected an integer, got " + describe(value));
  }
  // Positive literals parse as unsigned, negative ones as signed; compare each in its own type.
  const bool in_range =
      value.is_number_unsigned()
          ? value.get<std::uint64_t>() >= 1 &&
                value.get<std::uint64_t>() <= static_cast<std::uint64_t>(kMaxChannels)
          : value.get<std::int64_t>() >= 1 && value.get<std::int64_t>() <= kMaxChannels;
  if (!in_range) {
    throw InputError(
        path, "must be between 1 and " + std::to_string(kMaxChannels) + ", got " + value.dump());
  }
  return static_cast<int>(value.get<std::int64_t>());
}

// The Lipschitz-type data: either M1 and M2 (and, for the sound form, delta) as numbers >= 0, or
// lmi.lipschitz, a body-rate box from which M1 = 0 and M2 follow (MODEL.md 4a) and an optional
// attitude box from which delta follows (4b). Exactly one of the two ways.
void read_lipschitz_data(const json& object, const std::string& path, const Airframe& airframe,
                         LmiParams& lmi) {
  const json* M1 = member(object, "M1");
  const json* M2 = member(object, "M2");
  const json* delta = member(object, "delta");
  const json* lipschitz = member(object, "lipschitz");
  if (lipschitz != nullptr) {
    const std::string at = child(path, "lipschitz");
    if (M1 != nullptr || M2 != nullptr || delta != nullptr) {
      throw InputError(child(path, M1 != nullptr ? "M1" : M2 != nullptr ? "M2" : "delta"),
                       "give either M1, M2 (and delta) or lipschitz (which derives them), not both");
    }
    const json& box = object_at(*lipschitz, at);
    lmi.rate_box = vector_of<3>(required_member(box, "rates", at), child(at, "rates"),
                                positive_number);
    if (lmi.channels != 4) {
      throw InputError(at, "the rate box is the helicopter's (p, q, r): it needs lmi.channels = 4, got " +
                               std::to_string(lmi.channels));
    }
    lmi.M1 = 0.0;
    lmi.M2 = lipschitz_M2(airframe, *lmi.rate_box).M2;
    if (const json* attitude = member(box, "attitude")) {
      lmi.attitude_box = vector_of<2>(*attitude, child(at, "attitude"), positive_number);
      lmi.delta = attitude_delta(*lmi.attitude_box).delta;
    }
    return;
  }
  if (M1 == nullptr && M2 == nullptr) {
    throw InputError(path, "missing the Lipschitz-type data: give M1 and M2, or lipschitz {rates}");
  }
  if (M1 == nullptr || M2 == nullptr) {
    throw InputError(path, std::string("missing required key ") + quoted(M1 == nullptr ? "M1" : "M2") +
                               " (M1 and M2 go together)");
  }
  lmi.M1 = nonnegative_number(*M1, child(path, "M1"));
  lmi.M2 = nonnegative_number(*M2, child(path, "M2"));
  if (delta != nullptr) lmi.delta = nonnegative_number(*delta, child(path, "delta"));
}

// lmi.form and what each form needs: the sound form has an attitude bound (delta typed in, or
// an attitude box) and the corrected layout; the paper form uses neither.
void read_form(const json& object, const std::string& path, LmiParams& lmi) {
  const json* form = member(object, "form");
  const bool typed_delta = member(object, "delta") != nullptr;
  if (form != nullptr) {
    lmi.form = choice<LmiForm>(*form, child(path, "form"));
  } else {
    lmi.form = lmi.attitude_box || typed_delta ? LmiForm::Sound : LmiForm::Paper;
  }
  if (lmi.form == LmiForm::Paper) {
    if (lmi.attitude_box) {
      throw InputError(child(child(path, "lipschitz"), "attitude"),
                       "the paper form takes f1(x1) = I and uses no attitude box: drop it, or set "
                       "lmi.form to \"sound\"");
    }
    if (typed_delta) {
      throw InputError(child(path, "delta"), "the paper form uses no delta: drop it, or set lmi.form "
                                             "to \"sound\"");
    }
    return;
  }
  if (lmi.layout != LmiLayout::Corrected) {
    throw InputError(child(path, "layout"),
                     "the sound form is defined in the corrected layout only (MODEL.md 4b), got \"" +
                         std::string(enum_name(lmi.layout)) + "\"");
  }
  if (lmi.rate_box && !lmi.attitude_box) {
    throw InputError(child(path, "lipschitz"),
                     "the sound form needs an attitude box: add lipschitz.attitude [phi_max, "
                     "theta_max] (rad), or set lmi.form to \"paper\"");
  }
  if (!lmi.rate_box && !typed_delta) {
    throw InputError(path, "missing required key \"delta\" (the sound form with typed-in M1, M2 "
                           "needs delta >= |H(Omega) - I|_2)");
  }
}

LmiParams read_lmi(const json& value, const std::string& path, const Airframe& airframe) {
  const json& object = object_at(value, path);
  LmiParams lmi;
  if (const json* objective = member(object, "objective")) {
    lmi.objective = choice<Objective>(*objective, child(path, "objective"));
  }
  lmi.radius = optional_number(object, "radius", path, lmi.radius, positive_number);
  lmi.margin = optional_number(object, "margin", path, lmi.margin, nonnegative_number);
  lmi.decay_rate = optional_number(object, "decay_rate", path, 0.0, nonnegative_number);
  if (const json* channels = member(object, "channels")) {
    lmi.channels = read_channels(*channels, child(path, "channels"));
  }
  if (const json* layout = member(object, "layout")) {
    lmi.layout = choice<LmiLayout>(*layout, child(path, "layout"));
  }
  read_lipschitz_data(object, path, airframe, lmi);
  read_form(object, path, lmi);
  read_rate_bound(object, path, airframe, lmi);
  if (const json* eps = member(object, "epsilon")) {
    lmi.epsilon = read_epsilon(*eps, child(path, "epsilon"), lmi);
  }
  return lmi;
}

}  // namespace

// ---------------------------------------------------------------------------------------------

Problem problem_from_json(const nlohmann::json& doc) {
  // The schema check comes first: it bounds the depth of everything read (and copied) below, so
  // arbitrarily nested input cannot exhaust the stack.
  if (const auto violation = detail::schema_violation(doc)) {
    throw InputError(violation->path, violation->reason);
  }
  const std::string root;
  Problem problem;
  problem.name = string_member(doc, "name", root);
  problem.description = string_member(doc, "description", root);
  problem.airframe = read_airframe(required_member(doc, "airframe", root), "/airframe");
  problem.lmi = read_lmi(required_member(doc, "lmi", root), "/lmi", problem.airframe);
  if (const json* controller = member(doc, "controller")) {
    problem.controller = read_controller(*controller, "/controller");
  }
  if (const json* scenario = member(doc, "scenario")) {
    problem.scenario = read_scenario(*scenario, "/scenario");
  }

  const int n = problem.lmi.channels;
  if (n != kHelicopterChannels && (problem.controller || problem.scenario)) {
    throw InputError("/lmi/channels", "must be 4 (the helicopter's channels) when a controller "
                                      "or scenario is present, got " + std::to_string(n));
  }
  if (problem.scenario && !problem.controller) {
    throw InputError("/scenario", "needs a controller section (it simulates the closed loop)");
  }
  if (const json* gains = member(doc, "gains")) problem.gains = read_gains(*gains, n, "/gains");

  problem.document = doc;
  return problem;
}

Problem load_problem_file(const std::string& path, const ReadLimits& limits) {
  return problem_from_json(read_json_file(path, limits));
}

// nlohmann's json stores objects in a std::map, so dump() without indent writes keys in sorted
// (bytewise) order with no whitespace, and doubles in the shortest form that round-trips. Integer
// and floating-point literals stay distinct (8 and 8.0 hash differently): the digest identifies
// the document as written, up to key order and whitespace.
std::string canonical_serialisation(const nlohmann::json& doc) {
  try {
    return doc.dump();
  } catch (const json::type_error&) {
    throw InputError("", "the document contains a string that is not valid UTF-8");
  }
}

std::string problem_digest(const nlohmann::json& doc) {
  return sha256_hex(canonical_serialisation(doc));
}

int epsilon_count(const LmiParams& params) { return params.form == LmiForm::Sound ? 8 : 6; }

const char* to_string(Objective objective) { return enum_name(objective); }

const char* to_string(LmiForm form) { return enum_name(form); }

const char* to_string(RateBound bound) { return enum_name(bound); }

bool epsilon_used(const LmiParams& params, int i) {
  if (i < 0 || i >= epsilon_count(params)) return false;
  return !(params.rate_bound == RateBound::Polytopic && (i == 2 || i == 3));
}

const char* to_string(Law law) { return enum_name(law); }

}  // namespace helisynth
