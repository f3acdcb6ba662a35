#pragma once
// What a sweep is: the base problem, the grid, the options that change the records, and how one
// point is run.
//
// Warm starts follow a schedule that depends on the grid only, so that a record is the same
// whatever -j and --shard are: each run of consecutive indices along the last axis (a row; the
// whole grid with zip) is cut into blocks of warm_block points; the first point of a block, its
// anchor, is solved cold, and every other point of the block starts from the anchor's solution.
// A worker runs whole blocks; a shard or a resumed sweep that lacks an anchor solves it without
// emitting it. Only points whose objective is feasibility are warm-started (a max-decay or
// analytic-centre solution is no start for phase 1). A warm start never changes a status
// (solve_lmi falls back to the cold start when the warm path fails); t* differs from the cold
// solve's within the duality gap.
#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "helisynth/batch_plan.hpp"
#include "helisynth/sweep_grid.hpp"
#include "helisynth/sweep_record.hpp"
#include "helisynth/synthesise.hpp"

namespace helisynth {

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
  SweepRecord record;
  Eigen::VectorXd x;
};

/// What a sweep is: the base problem, the grid and the options that change the records. Its
/// digest identifies the sweep, so that --resume and merge refuse a file of another one.
class SweepPlan : public BatchPlan {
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
  /// "points", "axes", "zip", "replay", "warm_block", "shard": [I, N]} (sweep_file.hpp reads it).
  nlohmann::json header() const;
  /// Path of point `index`'s certificate under certs_dir (zero-padded index).
  std::string certificate_path(std::size_t index) const;

  /// The anchor of point `index`'s warm-start block (`index` itself for an anchor).
  std::size_t anchor(std::size_t index) const override;

  /// Loads, synthesises (and replays) point `index`, started cold or, when `warm_from` is not
  /// empty, from that solution (its anchor's); never throws: every failure is a record.
  PointRun run_point(std::size_t index, const Eigen::VectorXd& warm_from = {}) const;
  /// The solution x of point `index` solved cold, without replay or certificate (what a block
  /// whose anchor is not emitted starts from); empty when the point is invalid or fails.
  Eigen::VectorXd anchor_solution(std::size_t index) const override;
  /// The record of a point that could not be run (status "error").
  nlohmann::json failed_record(std::size_t index, const std::string& error) const override;
  /// BatchPlan: run_point's record as JSON and its solution.
  unsigned jobs() const override { return options_.jobs; }
  double timeout() const override { return options_.timeout; }
  BatchRun run_point_record(std::size_t index, const Eigen::VectorXd& start) const override;
  /// A record of point `index` with every result field null (status "error").
  SweepRecord empty_record(std::size_t index) const;

 private:
  nlohmann::json base_;
  Grid grid_;
  SweepOptions options_;
  std::vector<nlohmann::json::json_pointer> pointers_;  // of each axis's key in base_
};

}  // namespace helisynth
