// The plan of a sweep: options, digest and header, the substituted documents, the warm-start
// anchors, and one point's run into its record.
#include "helisynth/sweep_plan.hpp"

#include <chrono>
#include <cmath>
#include <exception>

#include <Eigen/SVD>

#include "helisynth/certificate.hpp"
#include "helisynth/error.hpp"
#include "helisynth/json.hpp"
#include "helisynth/problem.hpp"
#include "helisynth/problem_edit.hpp"
#include "helisynth/sha256.hpp"

namespace helisynth {

using nlohmann::json;

SweepPlan::SweepPlan(json base, Grid grid, SweepOptions options)
    : base_(std::move(base)), grid_(std::move(grid)), options_(std::move(options)) {
  if (options_.jobs < 1) throw InputError("", "sweep: -j must be at least 1");
  if (options_.warm_block < 1) throw InputError("", "sweep: --warm-block must be at least 1");
  if (!(options_.timeout >= 0.0) || !std::isfinite(options_.timeout)) {
    throw InputError("", "sweep: --timeout must be a finite number of seconds >= 0");
  }
  if (!(options_.warm_mu > 0.0) || !std::isfinite(options_.warm_mu)) {
    throw InputError("", "sweep: the warm-start barrier weight must be positive and finite");
  }
  if (options_.shard_count < 1 || options_.shard_index >= options_.shard_count) {
    throw InputError("", "sweep: --shard I/N needs 0 <= I < N, got " + std::to_string(options_.shard_index) + "/" +
                             std::to_string(options_.shard_count));
  }
  for (const Axis& axis : grid_.axes()) {
    try {
      pointers_.push_back(resolve_key(base_, axis.key, KeyValue::Scalar));
    } catch (const InputError& e) {
      throw InputError(e.path(), "--vary " + e.reason());
    }
  }
}

json SweepPlan::point_document(std::size_t index) const {
  json doc = base_;
  const std::vector<json> values = grid_.point(index);
  for (std::size_t a = 0; a < values.size(); ++a) set_at(doc, pointers_[a], values[a]);
  return doc;
}

std::vector<std::size_t> SweepPlan::indices() const {
  std::vector<std::size_t> out;
  for (std::size_t i = options_.shard_index; i < grid_.size(); i += options_.shard_count) out.push_back(i);
  return out;
}

json SweepPlan::header() const {
  json axes = json::array();
  for (const Axis& axis : grid_.axes()) axes.push_back({{"key", axis.key}, {"values", axis.values}});
  const SynthesisOptions& s = options_.synthesis;
  const SimulationSettings& r = s.replay_settings;
  // Everything that changes a record's numbers goes into the digest.
  const json identity = {
      {"problem", base_},
      {"axes", axes},
      {"zip", grid_.zip()},
      {"objective", s.objective ? json(*s.objective) : json(nullptr)},
      {"solver", {{"gap_tol", s.solver.gap_tol}, {"mu_init", s.solver.mu_init}, {"mu_factor", s.solver.mu_factor},
                  {"max_outer", s.solver.max_outer}, {"max_newton", s.solver.newton.max_iterations},
                  {"newton_tol", s.solver.newton.tol}, {"reduce", s.solver.reduce},
                  {"linear_solver", to_string(s.solver.newton.linear_solver)}}},
      {"replay", s.replay},
      {"warm", {{"block", options_.warm_block}, {"mu", options_.warm_mu}}},
      {"timeout", options_.timeout},
      {"replay_settings", integration_identity(r)}};
  return {{"helisynth_sweep", 1},
          {"sweep_sha256", sha256_hex(canonical_serialisation(identity))},
          {"problem_sha256", problem_digest(base_)},
          {"points", grid_.size()},
          {"axes", axes},
          {"zip", grid_.zip()},
          {"replay", s.replay},
          {"warm_block", options_.warm_block},
          {"shard", {options_.shard_index, options_.shard_count}}};
}

std::string SweepPlan::certificate_path(std::size_t index) const {
  const std::size_t width = std::to_string(grid_.size() == 0 ? 0 : grid_.size() - 1).size();
  std::string number = std::to_string(index);
  if (number.size() < width) number.insert(0, width - number.size(), '0');
  return options_.certs_dir + "/point-" + number + ".cert.json";
}

SweepRecord SweepPlan::empty_record(std::size_t index) const {
  SweepRecord r;
  r.index = index;
  const std::vector<json> point = grid_.point(index);
  for (std::size_t a = 0; a < point.size(); ++a) r.values[grid_.axes()[a].key] = point[a];
  r.with_replay = options_.synthesis.replay;
  return r;
}

json SweepPlan::failed_record(std::size_t index, const std::string& error) const {
  SweepRecord record = empty_record(index);
  record.status = PointStatus::Error;
  record.error = error;
  return to_json(record);
}

std::size_t SweepPlan::anchor(std::size_t index) const {
  // Blocks never cross a row of the last axis: the first point of the next row is the far end
  // of the last one. Zip grids are one row.
  const std::size_t row = grid_.zip() ? grid_.size() : grid_.axes().back().values.size();
  const std::size_t within = index % row;
  return index - within % options_.warm_block;
}

namespace {

double spectral_norm(const Eigen::MatrixXd& m) {
  if (m.size() == 0) return 0.0;
  return Eigen::JacobiSVD<Eigen::MatrixXd>(m).singularValues()(0);
}

// The solved point's fields of `record`.
void fill_solved(SweepRecord& record, const Synthesis& synthesis, bool replay) {
  const Certificate& cert = synthesis.certificate;
  record.status = point_status(cert.status);
  record.t = cert.t;
  record.gamma = cert.decision.gamma;
  record.eps = eps_json(cert);
  record.M1 = cert.lmi_data.M1;
  record.M2 = cert.lmi_data.M2;
  record.warm = synthesis.result.info.warm_started;
  record.newton = synthesis.result.info.newton_iterations;
  if (cert.status == SolveStatus::Feasible) {
    record.L1_norm = spectral_norm(cert.gains.L1);
    record.L2_norm = spectral_norm(cert.gains.L2);
  }
  if (cert.status == SolveStatus::Inaccurate) record.error = "solver: inaccurate: " + cert.solver.message;
  if (replay && cert.replay) {
    record.replay = *cert.replay;
    if (cert.replay->failure) record.error = replay_failure_text(*cert.replay->failure);
  }
}

}  // namespace

PointRun SweepPlan::run_point(std::size_t index, const Eigen::VectorXd& warm_from) const {
  const auto start = std::chrono::steady_clock::now();
  PointRun run;
  SweepRecord& record = run.record;
  record = empty_record(index);
  try {
    Problem problem;
    try {
      problem = problem_from_json(point_document(index));
    } catch (const InputError& e) {
      record.status = PointStatus::Invalid;
      record.error = e.what();
      return run;
    }
    // The replay after the solution is kept, so that a replay that throws leaves the block the
    // same start as anchor_solution() gives it.
    SynthesisOptions options = options_.synthesis;
    options.replay = false;
    // Only a feasp point is a start for feasp: with another objective, solve_lmi returns the
    // phase-2 point (measured: max-decay never kept such a start and spent 19% more Newton
    // iterations on the attempts), so those points are solved cold.
    const bool warm = warm_from.size() > 0 && options.objective.value_or(problem.lmi.objective) == Objective::Feasibility;
    Synthesis synthesis = warm ? synthesise(problem, options, WarmStart{warm_from, options_.warm_mu})
                               : synthesise(problem, options);
    run.x = synthesis.result.x;
    Certificate& cert = synthesis.certificate;
    if (options_.synthesis.replay && cert.status == SolveStatus::Feasible && problem.scenario && problem.controller) {
      cert.replay = replay(problem, cert, options_.synthesis.replay_settings);
    }
    fill_solved(record, synthesis, options_.synthesis.replay);
    if (!options_.certs_dir.empty()) write_file_atomically(certificate_path(index), to_json(cert).dump(2) + "\n");
  } catch (const InputError& e) {
    record.status = PointStatus::Error;
    record.error = e.what();
  } catch (const std::exception& e) {
    record.status = PointStatus::Error;
    record.error = std::string("internal error: ") + e.what();
  }
  record.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return run;
}

BatchRun SweepPlan::run_point_record(std::size_t index, const Eigen::VectorXd& start) const {
  PointRun run = run_point(index, start);
  return {to_json(run.record), std::move(run.x)};
}

Eigen::VectorXd SweepPlan::anchor_solution(std::size_t index) const {
  try {
    const Problem problem = problem_from_json(point_document(index));
    SynthesisOptions options = options_.synthesis;
    options.replay = false;  // x does not depend on the replay
    return synthesise(problem, options).result.x;
  } catch (const std::exception&) {
    return {};  // its block starts cold, as it would behind an invalid anchor
  }
}

}  // namespace helisynth
