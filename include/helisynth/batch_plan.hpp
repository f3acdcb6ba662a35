#pragma once
// What a batch of independent points run on a WorkerPool is, to run_batch (sweep.hpp): a sweep
// (SweepPlan: warm-started LMI solves) and a clearance campaign (CampaignPlan: replays) both
// are one. A point becomes one record (a JSON object with its "index"); a point may start from
// its anchor's solution (warm-start blocks, sweep_plan.hpp); a plan without anchors runs each
// point on its own.
#include <cstddef>
#include <string>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

namespace helisynth {

/// A point's record and the solution the other points of its block start from (empty: none).
struct BatchRun {
  nlohmann::json record;
  Eigen::VectorXd start;
};

class BatchPlan {
 public:
  virtual ~BatchPlan() = default;
  /// Worker processes (in this process when 1 and no timeout).
  virtual unsigned jobs() const = 0;
  /// > 0: seconds a point may run before its worker is killed (an error record).
  virtual double timeout() const { return 0.0; }
  /// The anchor of point `index`'s block (`index` itself: a block of its own).
  virtual std::size_t anchor(std::size_t index) const { return index; }
  /// Runs point `index`, started from `start` (its anchor's solution) when not empty; never
  /// throws: every failure is a record.
  virtual BatchRun run_point_record(std::size_t index, const Eigen::VectorXd& start) const = 0;
  /// The solution of anchor `index` without its record (a block whose anchor is not emitted).
  virtual Eigen::VectorXd anchor_solution(std::size_t) const { return {}; }
  /// The record of a point that could not be run (its worker died, or timed out).
  virtual nlohmann::json failed_record(std::size_t index, const std::string& error) const = 0;
};

}  // namespace helisynth
