#pragma once
// One point of a sweep: its record, one JSON Lines line (schemas/sweep-record.schema.json; the
// CSV has the same columns, flattened with dots).
#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <utility>

#include <nlohmann/json.hpp>

#include "helisynth/certificate.hpp"
#include "helisynth/closed_loop.hpp"
#include "helisynth/json.hpp"

namespace helisynth {

/// What became of a point: the solve's status, or Invalid (the substituted problem does not
/// load: `error` names the JSON pointer) or Error (anything else: a certificate not written, a
/// worker that died, a timeout).
enum class PointStatus { Feasible, Infeasible, Inaccurate, Invalid, Error };

template <>
struct EnumNames<PointStatus> {
  static constexpr std::array<std::pair<PointStatus, const char*>, 5> table{{
      {PointStatus::Feasible, "feasible"},
      {PointStatus::Infeasible, "infeasible"},
      {PointStatus::Inaccurate, "inaccurate"},
      {PointStatus::Invalid, "invalid"},
      {PointStatus::Error, "error"},
  }};
};

PointStatus point_status(SolveStatus status);

/// A record. Every field is written, null when it does not apply. `error` is null for a point
/// that solved and, with replay, whose replay held every constraint. `warm` is whether phase 1
/// followed the path from the anchor's solution (sweep_plan.hpp), `newton` the solve's Newton
/// iterations, `seconds` its wall time (the one field that differs between two runs).
struct SweepRecord {
  std::size_t index = 0;
  nlohmann::json values = nlohmann::json::object();  // axis key -> its value at this point
  PointStatus status = PointStatus::Error;
  std::optional<double> t, gamma;
  nlohmann::json eps;  // null, or eps_json() of the solved certificate
  std::optional<double> M1, M2, L1_norm, L2_norm;
  std::optional<bool> warm;
  std::optional<long long> newton;
  std::optional<double> seconds;
  std::optional<std::string> error;
  bool with_replay = false;                 // the sweep replays: "replay" is written (null when not run)
  std::optional<SimulationSummary> replay;  // the closed-loop summary of a feasible point
};

/// The record's JSON object (keys in the schema's order is not promised: nlohmann sorts them).
nlohmann::json to_json(const SweepRecord& record);

/// The one place the solved epsilon becomes the record's "eps" array: today the six entries of
/// the certificate's decision (fixed or solved).
nlohmann::json eps_json(const Certificate& cert);

/// "replay: KIND at t = T (CHANNEL): REASON", the error text of a replay that failed.
std::string replay_failure_text(const Failure& failure);

}  // namespace helisynth
