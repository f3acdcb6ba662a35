#pragma once
// Forked worker processes that run jobs and send back lines: what a sweep (and any campaign
// of many independent solves) runs its points on.
//
// A job is a line of text (no newline) handed to a worker; the worker runs `Work` on it, which
// sends result lines (non-empty, no newline) back over a socket; the parent hands each line to
// Events::line as it arrives. The parent hands out one job at a time per worker, so it always
// knows which job a worker is running: a worker that dies (a crash inside the solver), or that
// sends no line for `timeout` seconds of wall time and is killed for it, costs that job only
// (Events::lost), and a replacement worker takes the next job.
#include <chrono>
#include <cstddef>
#include <deque>
#include <functional>
#include <string>

namespace helisynth {

/// How a worker ended while it was running a job.
struct WorkerLoss {
  bool timed_out = false;  // killed by the pool: no line for `timeout` seconds
  int wait_status = 0;     // waitpid's status
  /// "signal 9 (Killed)", "exit code 3", ...
  std::string death_text() const;
};

class WorkerPool {
 public:
  using Send = std::function<void(const std::string& line)>;
  /// Runs in the worker process (or in this one: see run()); must not throw (a throw ends the
  /// worker with exit code 4, a lost job).
  using Work = std::function<void(const std::string& job, const Send& send)>;

  struct Settings {
    unsigned workers = 1;  // processes at most (and at most the jobs queued when run() starts)
    double timeout = 0.0;  // > 0: seconds a job may go without sending a line (any size: clamped)
  };

  struct Events {
    std::function<void(std::size_t job, const std::string& line)> line;  // a result line of `job`
    std::function<void(std::size_t job, const WorkerLoss& loss)> lost;   // `job`'s worker died
  };

  WorkerPool(Settings settings, Work work);

  /// Queues a job (at the front: it runs next) and returns its id; ids count up from 0. May be
  /// called from the events while run() runs.
  std::size_t submit(std::string job, bool front = false);

  /// Runs every queued job and returns when none is queued or running. With one worker and no
  /// timeout the jobs run in this process, in order, without forking. If an event throws, every
  /// worker is killed and reaped and the exception propagates. Forks: call it from a
  /// single-threaded process.
  void run(const Events& events);

 private:
  struct Job {
    std::size_t id;
    std::string text;
  };
  class Forked;  // one run() with worker processes (worker_pool.cpp)

  Settings settings_;
  Work work_;
  std::deque<Job> queue_;
  std::size_t next_id_ = 0;
};

/// `now` plus `seconds`, or time_point::max() when that is beyond the clock's range (no
/// overflow for any finite or infinite `seconds` >= 0).
std::chrono::steady_clock::time_point deadline_after(std::chrono::steady_clock::time_point now, double seconds);

}  // namespace helisynth
