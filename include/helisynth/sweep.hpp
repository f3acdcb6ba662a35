#pragma once
// Batch parameter studies: a grid of substitutions into a problem document, each point
// synthesised (and replayed) through synthesise(), one record per point, in grid order.
//
// A record (one JSON Lines line; the CSV has the same columns, flattened with dots):
//   {"index", "values" {KEY: value}, "status", "t", "gamma", "eps" [6], "M1", "M2",
//    "L1_norm", "L2_norm", "warm", "newton", "seconds", "error", "replay" (with replay only)}
// status is the solve's (feasible / infeasible / inaccurate), or "invalid" (the substituted
// problem does not load: `error` names the JSON pointer) or "error" (anything else). `error` is
// null for a point that solved and, with replay, whose replay held every constraint. `warm` is
// whether phase 1 followed the path from the anchor's solution (below), `newton` the solve's
// Newton iterations.
//
// Warm starts follow a schedule that depends on the grid only, so that a record is the same
// whatever -j and --shard are: each run of consecutive indices along the last axis (a row; the
// whole grid with zip) is cut into blocks of warm_block points; the first point of a block, its
// anchor, is solved cold, and every other point of the block starts from the anchor's solution.
// A worker runs whole blocks; a shard or a resumed sweep that lacks an anchor solves it without
// emitting it. Only points whose objective is feasibility are warm-started (a max-decay or
// analytic-centre solution is no start for phase 1). A warm start never changes a status (solve_lmi falls back to the cold start when
// the warm path fails); t* differs from the cold solve's within the duality gap.
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "helisynth/synthesise.hpp"

namespace helisynth {

/// One --vary: a dotted KEY into the problem document and the values it takes.
struct Axis {
  std::string key;
  std::vector<nlohmann::json> values;
};

/// SPEC: `start:stop:count` (inclusive linspace), `log:start:stop:count` (geometric, both > 0)
/// or `v1,v2,...` (numbers, or strings for enum fields such as controller.law). InputError
/// naming the spec on anything else.
std::vector<nlohmann::json> parse_spec(const std::string& spec);

/// `KEY=SPEC`.
Axis parse_vary(const std::string& text);

/// The points: the Cartesian product of the axes, the first axis slowest (nested loops in the
/// order given), or, with zip, the i-th value of every axis (all the same length).
class Grid {
 public:
  Grid() = default;
  /// InputError on no axes, a repeated key, or zip with axes of different lengths.
  Grid(std::vector<Axis> axes, bool zip);
  std::size_t size() const { return size_; }
  const std::vector<Axis>& axes() const { return axes_; }
  bool zip() const { return zip_; }
  /// The value of every axis at point `index` (< size()).
  std::vector<nlohmann::json> point(std::size_t index) const;

 private:
  std::vector<Axis> axes_;
  bool zip_ = false;
  std::size_t size_ = 0;
};

struct SweepOptions {
  SynthesisOptions synthesis;  // synthesis.replay: replay feasible points (record "replay")
  // Points solved concurrently, each single-threaded, in forked worker processes: the sparse
  // solver inside Ipopt (Debian's sequential MUMPS 5.5) keeps Fortran module state, and two
  // threads solving at once crash in DMUMPS_LOAD_INIT. Processes also turn a crash inside the
  // solver into one point's error record.
  unsigned jobs = 1;
  std::size_t shard_index = 0;  // run the points index % shard_count == shard_index
  std::size_t shard_count = 1;
  std::string certs_dir;       // non-empty: write each solved point's certificate there
  // Points per warm-start block (1: every point cold), and the barrier weight at which a warm
  // point resumes the path (bench/bench_sweep.cpp measures both).
  std::size_t warm_block = 16;
  double warm_mu = 1e-3;
  // > 0: a point (or an anchor it needs) whose solve runs longer than this many seconds of
  // wall time has its worker killed and becomes an error record ("timeout: ..."); always in a
  // worker process, even at jobs = 1. Such a record depends on the machine and its load.
  double timeout = 0.0;
};

/// A point's record and its solution x (empty when the point did not reach a solve).
struct PointRun {
  nlohmann::json record;
  Eigen::VectorXd x;
};

/// What a sweep is: the base problem, the grid and the options that change the records. Its
/// digest identifies the sweep, so that --resume and merge refuse a file of another one.
class SweepPlan {
 public:
  /// Resolves every key in `base` (problem_edit.hpp's resolve_key with KeyValue::Scalar:
  /// InputError naming it) and checks the options (jobs >= 1, shard_index < shard_count,
  /// warm_block >= 1).
  SweepPlan(nlohmann::json base, Grid grid, SweepOptions options);

  const nlohmann::json& base() const { return base_; }
  const Grid& grid() const { return grid_; }
  const SweepOptions& options() const { return options_; }

  /// The substituted problem document of point `index`.
  nlohmann::json point_document(std::size_t index) const;
  /// The point indices of this shard, ascending.
  std::vector<std::size_t> indices() const;
  /// The first line of a JSON Lines output: {"helisynth_sweep": 1, "sweep_sha256", "problem_sha256",
  /// "points", "axes", "zip", "replay", "shard": [I, N]}.
  nlohmann::json header() const;
  /// Path of point `index`'s certificate under certs_dir (zero-padded index).
  std::string certificate_path(std::size_t index) const;

  /// The anchor of point `index`'s warm-start block (`index` itself for an anchor).
  std::size_t anchor(std::size_t index) const;

  /// Loads, synthesises (and replays) point `index`, started cold or, when `warm_from` is not
  /// empty, from that solution (its anchor's); never throws: every failure is a record.
  PointRun run_point(std::size_t index, const Eigen::VectorXd& warm_from = {}) const;
  /// The solution x of point `index` solved cold, without replay or certificate (what a block
  /// whose anchor is not emitted starts from); empty when the point is invalid or fails.
  Eigen::VectorXd anchor_solution(std::size_t index) const;
  /// The record of a point that could not be run (status "error").
  nlohmann::json failed_record(std::size_t index, const std::string& error) const;

 private:
  nlohmann::json base_;
  Grid grid_;
  SweepOptions options_;
  std::vector<nlohmann::json::json_pointer> pointers_;  // of each axis's key in base_
};

/// Runs `indices` (ascending) with options().jobs worker processes (in this process when 1),
/// a warm-start block at a time (blocks are halved while there are fewer than workers), and calls `emit` with each record in the order of `indices`,
/// as soon as it and every earlier one are done. A worker that dies leaves an error record for
/// the point it was running and the rest of its block goes to a new worker (cold, if the
/// worker died before its anchor was solved); the others go on. If `emit` throws, the workers
/// are stopped and the exception propagates. Forks: call it from a single-threaded process.
void run_sweep(const SweepPlan& plan, const std::vector<std::size_t>& indices,
               const std::function<void(const nlohmann::json&)>& emit);

/// True when a record is a failure (invalid, error, inaccurate, or a replay that failed).
bool is_failure(const nlohmann::json& record);

/// The CSV columns of a sweep with these header facts: index, the keys, status, t, gamma,
/// eps.0..eps.5, M1, M2, L1_norm, L2_norm, warm, newton, seconds, error, and with replay replay.* (the
/// flattened replay summary).
std::vector<std::string> csv_columns(const nlohmann::json& header);
/// One CSV line (with its newline) of `record` in `columns`; null and absent are empty fields.
std::string csv_line(const nlohmann::json& record, const std::vector<std::string>& columns);
/// Splits one CSV line (RFC 4180 quoting; no embedded newlines) into fields.
std::vector<std::string> parse_csv_line(const std::string& line);
/// How a JSON value is written in a CSV field (numbers in their shortest round-trip form).
std::string csv_field(const nlohmann::json& value);

/// Shard outputs (JSON Lines, each with its header) joined into grid order: every file must be
/// of the same sweep (sweep_sha256) and together they must hold each index exactly once.
/// InputError naming the file, or the missing or duplicated indices.
struct Merged {
  nlohmann::json header;  // shard [0, 1]
  std::vector<std::string> records;  // record lines (no newline), index order
};
Merged merge_shards(const std::vector<std::string>& paths);

/// "3, 7-9, 12": ascending indices with runs compressed, at most `limit` items then "...".
std::string index_list(std::vector<std::size_t> indices, std::size_t limit = 20);

}  // namespace helisynth
