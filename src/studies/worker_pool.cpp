// Worker processes for independent jobs (worker_pool.hpp): spawn, assign, read lines, reap,
// kill the overdue.
#include "helisynth/worker_pool.hpp"

#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <optional>
#include <stdexcept>
#include <utility>
#include <vector>

namespace helisynth {
namespace {

using Clock = std::chrono::steady_clock;

// send(2) with MSG_NOSIGNAL: a peer that died is an error return, not a SIGPIPE.
bool send_all(int fd, const std::string& text) {
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::send(fd, text.data() + done, text.size() - done, MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    done += static_cast<std::size_t>(n);
  }
  return true;
}

// A worker process: it reads a job per line, runs it, sends its lines and then an empty line
// (the job is done); it exits when the parent shuts the socket (no more jobs) or is gone.
[[noreturn]] void worker_main(int fd, const WorkerPool::Work& work) {
  std::string pending;
  char buffer[4096];
  for (;;) {
    std::string::size_type eol;
    while ((eol = pending.find('\n')) == std::string::npos) {
      const ssize_t got = ::read(fd, buffer, sizeof buffer);
      if (got < 0 && errno == EINTR) continue;
      if (got <= 0) _exit(0);
      pending.append(buffer, static_cast<std::size_t>(got));
    }
    const std::string job = pending.substr(0, eol);
    pending.erase(0, eol + 1);
    try {
      work(job, [fd](const std::string& line) {
        if (!send_all(fd, line + "\n")) _exit(3);
      });
    } catch (...) {
      _exit(4);
    }
    if (!send_all(fd, "\n")) _exit(3);
  }
}

}  // namespace

std::string WorkerLoss::death_text() const {
  const int status = wait_status;
  if (WIFSIGNALED(status)) return "signal " + std::to_string(WTERMSIG(status)) + " (" + strsignal(WTERMSIG(status)) + ")";
  if (WIFEXITED(status)) return "exit code " + std::to_string(WEXITSTATUS(status));
  return "status " + std::to_string(status);
}

Clock::time_point deadline_after(Clock::time_point now, double seconds) {
  // Compared in double seconds, so that 1e10 s or inf never reaches an integer duration.
  const double left = std::chrono::duration<double>(Clock::time_point::max() - now).count();
  if (!(seconds < left)) return Clock::time_point::max();
  return now + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
}

WorkerPool::WorkerPool(Settings settings, Work work) : settings_(settings), work_(std::move(work)) {}

std::size_t WorkerPool::submit(std::string job, bool front) {
  const std::size_t id = next_id_++;
  Job j{id, std::move(job)};
  if (front) {
    queue_.push_front(std::move(j));
  } else {
    queue_.push_back(std::move(j));
  }
  return id;
}

class WorkerPool::Forked {
 public:
  Forked(WorkerPool& pool, const Events& events, std::size_t max_workers)
      : pool_(pool), events_(events), max_workers_(max_workers) {}
  Forked(const Forked&) = delete;
  Forked& operator=(const Forked&) = delete;
  ~Forked() { stop_all(); }

  void run() {
    while (!pool_.queue_.empty() && workers_.size() < max_workers_) spawn();
    while (!workers_.empty()) {
      std::vector<pollfd> fds;
      for (const Worker& w : workers_) fds.push_back({w.fd, POLLIN, 0});
      if (::poll(fds.data(), fds.size(), wait_ms()) < 0) {
        if (errno == EINTR) continue;
        throw std::runtime_error(std::string("poll: ") + std::strerror(errno));
      }
      for (std::size_t i = fds.size(); i-- > 0;) {
        if (fds[i].revents & (POLLIN | POLLHUP | POLLERR)) {
          if (!read_from(workers_[i])) reap(i);
        }
      }
      kill_overdue();
      while (!pool_.queue_.empty() && workers_.size() < max_workers_) spawn();
    }
  }

 private:
  struct Worker {
    pid_t pid = -1;
    int fd = -1;
    std::string pending;                  // read, not yet a whole line
    std::optional<std::size_t> job;       // the job it is running
    Clock::time_point deadline;           // of its next line (timeout)
    bool timed_out = false;               // killed for it
  };

  void spawn() {
    int sv[2];
    if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0) {
      throw std::runtime_error(std::string("socketpair: ") + std::strerror(errno));
    }
    std::fflush(nullptr);
    const pid_t pid = ::fork();
    if (pid < 0) {
      ::close(sv[0]);
      ::close(sv[1]);
      throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
    }
    if (pid == 0) {
      ::close(sv[0]);
      for (const Worker& w : workers_) ::close(w.fd);
      worker_main(sv[1], pool_.work_);
    }
    ::close(sv[1]);
    Worker w;
    w.pid = pid;
    w.fd = sv[0];
    workers_.push_back(std::move(w));
    assign(workers_.back());
  }

  // The next job, or a shut socket when there is none (the worker exits).
  void assign(Worker& w) {
    w.job.reset();
    if (pool_.queue_.empty()) {
      ::shutdown(w.fd, SHUT_WR);
      return;
    }
    Job job = std::move(pool_.queue_.front());
    pool_.queue_.pop_front();
    w.job = job.id;
    w.deadline = next_deadline();
    send_all(w.fd, job.text + "\n");  // a dead worker is noticed on read
  }

  Clock::time_point next_deadline() const {
    return pool_.settings_.timeout > 0.0 ? deadline_after(Clock::now(), pool_.settings_.timeout)
                                         : Clock::time_point::max();
  }

  // Reads what the worker sent and hands on its whole lines; false at the end of its socket.
  bool read_from(Worker& w) {
    char buffer[1 << 16];
    ssize_t got;
    do {
      got = ::read(w.fd, buffer, sizeof buffer);
    } while (got < 0 && errno == EINTR);
    if (got <= 0) return false;
    w.pending.append(buffer, static_cast<std::size_t>(got));
    std::string::size_type start = 0, eol;
    while ((eol = w.pending.find('\n', start)) != std::string::npos) {
      const std::string line = w.pending.substr(start, eol - start);
      start = eol + 1;
      w.deadline = next_deadline();
      if (line.empty()) {
        assign(w);  // the job is done
      } else if (w.job) {
        events_.line(*w.job, line);
      }
    }
    w.pending.erase(0, start);
    return true;
  }

  // End of the socket: the worker finished, or it died while running a job.
  void reap(std::size_t i) {
    Worker w = std::move(workers_[i]);
    workers_.erase(workers_.begin() + static_cast<std::ptrdiff_t>(i));
    int status = 0;
    ::waitpid(w.pid, &status, 0);
    ::close(w.fd);
    if (w.job) events_.lost(*w.job, WorkerLoss{w.timed_out, status});
  }

  // Killed, not yet reaped: its socket ends on a later poll, and its job is lost there.
  void kill_overdue() {
    const Clock::time_point now = Clock::now();
    for (Worker& w : workers_) {
      if (w.job && !w.timed_out && now >= w.deadline) {
        ::kill(w.pid, SIGKILL);
        w.timed_out = true;
      }
    }
  }

  int wait_ms() const {
    Clock::time_point first = Clock::time_point::max();
    for (const Worker& w : workers_) {
      if (w.job && !w.timed_out) first = std::min(first, w.deadline);
    }
    if (first == Clock::time_point::max()) return -1;
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(first - Clock::now()).count();
    return static_cast<int>(std::clamp<long long>(left + 1, 0, 60000));
  }

  void stop_all() {
    for (Worker& w : workers_) {
      ::kill(w.pid, SIGTERM);
      ::close(w.fd);
      int status = 0;
      ::waitpid(w.pid, &status, 0);
    }
    workers_.clear();
  }

  WorkerPool& pool_;
  const Events& events_;
  std::size_t max_workers_;
  std::vector<Worker> workers_;
};

void WorkerPool::run(const Events& events) {
  if (queue_.empty()) return;
  const std::size_t max_workers = std::min<std::size_t>(settings_.workers, queue_.size());
  // A job that runs too long can only be stopped in a worker process: a timeout uses one even
  // with one worker.
  if (max_workers <= 1 && !(settings_.timeout > 0.0)) {
    while (!queue_.empty()) {
      const Job job = std::move(queue_.front());
      queue_.pop_front();
      work_(job.text, [&](const std::string& line) { events.line(job.id, line); });
    }
    return;
  }
  Forked(*this, events, max_workers).run();
}

}  // namespace helisynth
