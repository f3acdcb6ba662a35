#pragma once
// Batch parameter studies: a grid of substitutions into a problem document, each point
// synthesised (and replayed) through synthesise(), one record per point, in grid order.
//
//   sweep_grid.hpp    the --vary grammar and the grid of points
//   sweep_record.hpp  a point's record (schemas/sweep-record.schema.json)
//   sweep_plan.hpp    the plan: options, digest and header, warm-start anchors, one point's run
//   worker_pool.hpp   the worker processes the points run on
//   sweep_file.hpp    the output file: header check, CSV, merge of shards, the --resume scan
#include <cstddef>
#include <functional>
#include <vector>

#include <nlohmann/json.hpp>

#include "helisynth/sweep_file.hpp"
#include "helisynth/sweep_grid.hpp"
#include "helisynth/sweep_plan.hpp"
#include "helisynth/sweep_record.hpp"

namespace helisynth {

/// Runs `indices` (ascending) with options().jobs worker processes (in this process when 1 and
/// no timeout), a warm-start block at a time (blocks are halved while there are fewer than
/// workers), and calls `emit` with each record in the order of `indices`, as soon as it and
/// every earlier one are done. A worker that dies leaves an error record for the point it was
/// running and the rest of its block goes to a new worker (cold, if the worker died before its
/// anchor was solved); the others go on. If `emit` throws, the workers are stopped and the
/// exception propagates. Forks: call it from a single-threaded process.
/// The same for any BatchPlan (a campaign's points are blocks of their own).
void run_batch(const BatchPlan& plan, const std::vector<std::size_t>& indices,
               const std::function<void(const nlohmann::json&)>& emit);
void run_sweep(const SweepPlan& plan, const std::vector<std::size_t>& indices,
               const std::function<void(const nlohmann::json&)>& emit);

/// True when a record is a failure (invalid, error, inaccurate, or a replay that failed).
bool is_failure(const nlohmann::json& record);

}  // namespace helisynth
