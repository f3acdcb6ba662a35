// Running a batch's points (a sweep's, a campaign's) on a WorkerPool: warm-start blocks as jobs, records emitted in the
// order of the indices, a lost worker's point as an error record (sweep.hpp).
#include <algorithm>
#include <deque>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "formats/format.hpp"
#include "helisynth/sweep.hpp"
#include "helisynth/worker_pool.hpp"

namespace helisynth {
namespace {

using nlohmann::json;

// Positions [first, last) of `indices` that share one anchor. cold: run without the anchor's
// solution (a worker died before it had solved the anchor; solving it again could kill the
// next one).
struct Block {
  std::size_t first = 0, last = 0;
  bool cold = false;
};

std::deque<Block> make_blocks(const BatchPlan& plan, const std::vector<std::size_t>& indices) {
  std::deque<Block> blocks;
  for (std::size_t k = 0; k < indices.size(); ++k) {
    if (k == 0 || plan.anchor(indices[k]) != plan.anchor(indices[k - 1])) {
      blocks.push_back({k, k + 1, false});
    } else {
      blocks.back().last = k + 1;
    }
  }
  // Fewer blocks than workers: halve the largest until every worker has one (or the blocks are
  // single points). The second half's worker solves the anchor again; the records do not change.
  while (!blocks.empty() && blocks.size() < plan.jobs()) {
    const auto largest = std::max_element(blocks.begin(), blocks.end(), [](const Block& a, const Block& b) {
      return a.last - a.first < b.last - b.first;
    });
    if (largest->last - largest->first < 2) break;
    const Block second{largest->first + (largest->last - largest->first) / 2, largest->last, false};
    largest->last = second.first;
    blocks.insert(largest + 1, second);
  }
  return blocks;
}

std::string block_text(const Block& b) {
  return std::to_string(b.first) + " " + std::to_string(b.last) + " " + (b.cold ? "1" : "0");
}

// Runs a block in order: sends "k RECORD" for each position k, and "A" once the start is known
// when the anchor is not one of the block's points.
void run_block(const BatchPlan& plan, const std::vector<std::size_t>& indices, const std::string& job,
               const WorkerPool::Send& send) {
  std::istringstream in(job);
  Block block;
  int cold = 0;
  in >> block.first >> block.last >> cold;
  block.cold = cold != 0;
  Eigen::VectorXd start;
  std::size_t k = block.first;
  const std::size_t anchor = plan.anchor(indices[k]);
  if (anchor == indices[k]) {
    BatchRun run = plan.run_point_record(anchor, {});
    start = std::move(run.start);
    send(std::to_string(k++) + " " + run.record.dump());
  } else if (!block.cold) {
    start = plan.anchor_solution(anchor);
    send("A");
  }
  for (; k < block.last; ++k) send(std::to_string(k) + " " + plan.run_point_record(indices[k], start).record.dump());
}

// The parent's side: what each job (block) still has to run, and the records in order.
class Emitter {
 public:
  Emitter(const BatchPlan& plan, const std::vector<std::size_t>& indices, WorkerPool& pool,
          const std::function<void(const json&)>& emit)
      : plan_(plan), indices_(indices), pool_(pool), emit_(emit), done_(indices.size()) {}

  void submit(const Block& block, bool front) {
    const std::size_t id = pool_.submit(block_text(block), front);
    if (jobs_.size() <= id) jobs_.resize(id + 1);
    jobs_[id] = Job{block, block.cold};
  }

  void line(std::size_t id, const std::string& text) {
    Job& job = jobs_[id];
    job.anchor_solved = true;
    if (text == "A") return;
    const auto space = text.find(' ');
    const std::size_t k = std::stoul(text.substr(0, space));
    done_[k] = json::parse(text.substr(space + 1));
    job.block.first = k + 1;
    flush();
  }

  void lost(std::size_t id, const WorkerLoss& loss) {
    const Job job = jobs_[id];
    if (job.block.first >= job.block.last) return;
    const std::size_t k = job.block.first;
    const std::size_t anchor = plan_.anchor(indices_[k]);
    const std::string running = job.anchor_solved || anchor == indices_[k]
                                    ? "this point"
                                    : "this point's warm-start anchor (point " + std::to_string(anchor) + ")";
    done_[k] = plan_.failed_record(
        indices_[k], loss.timed_out ? "timeout: the solve of " + running + " ran longer than --timeout " +
                                          detail::num6(plan_.timeout()) +
                                          " s of wall time (a limit of this machine and its load: another run may finish it)"
                                    : "the worker process running " + running + " died: " + loss.death_text());
    if (k + 1 < job.block.last) submit({k + 1, job.block.last, job.block.cold || !job.anchor_solved}, true);
    flush();
  }

  bool finished() const { return emitted_ == done_.size(); }

 private:
  struct Job {
    Block block;                 // what it was sent, less the points it has answered
    bool anchor_solved = false;  // the block's start is known, or not needed (cold)
  };

  void flush() {
    while (emitted_ < done_.size() && done_[emitted_]) {
      const json record = std::move(*done_[emitted_]);
      done_[emitted_].reset();
      ++emitted_;
      emit_(record);
    }
  }

  const BatchPlan& plan_;
  const std::vector<std::size_t>& indices_;
  WorkerPool& pool_;
  const std::function<void(const json&)>& emit_;
  std::vector<std::optional<json>> done_;
  std::vector<Job> jobs_;
  std::size_t emitted_ = 0;
};

}  // namespace

void run_batch(const BatchPlan& plan, const std::vector<std::size_t>& indices,
               const std::function<void(const json&)>& emit) {
  WorkerPool pool({plan.jobs(), plan.timeout()},
                  [&](const std::string& job, const WorkerPool::Send& send) { run_block(plan, indices, job, send); });
  Emitter emitter(plan, indices, pool, emit);
  for (const Block& block : make_blocks(plan, indices)) emitter.submit(block, false);
  pool.run({[&](std::size_t id, const std::string& line) { emitter.line(id, line); },
            [&](std::size_t id, const WorkerLoss& loss) { emitter.lost(id, loss); }});
  if (!emitter.finished()) throw std::runtime_error("the workers ended with points not recorded");
}

void run_sweep(const SweepPlan& plan, const std::vector<std::size_t>& indices,
               const std::function<void(const json&)>& emit) {
  run_batch(plan, indices, emit);
}

bool is_failure(const json& record) {
  const auto error = record.find("error");
  return error != record.end() && !error->is_null();
}

}  // namespace helisynth
