// Parameter sweeps: grid grammar, dotted keys into the problem document, points run through
// synthesise() in worker processes with in-order emission, CSV columns, and the merge of shards.
#include "helisynth/sweep.hpp"

#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <exception>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>

#include <Eigen/SVD>

#include "format.hpp"
#include "helisynth/certificate.hpp"
#include "helisynth/error.hpp"
#include "helisynth/json.hpp"
#include "helisynth/problem.hpp"
#include "helisynth/problem_edit.hpp"
#include "helisynth/sha256.hpp"

namespace helisynth {
namespace {

using nlohmann::json;

// ------------------------------------------------------------------------------------------
// Grid grammar

std::vector<std::string> split(const std::string& text, char separator) {
  std::vector<std::string> parts;
  std::string::size_type start = 0;
  for (;;) {
    const auto end = text.find(separator, start);
    parts.push_back(text.substr(start, end == std::string::npos ? std::string::npos : end - start));
    if (end == std::string::npos) return parts;
    start = end + 1;
  }
}

std::optional<double> parse_number(const std::string& text) {
  if (text.empty() || std::isspace(static_cast<unsigned char>(text.front()))) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

bool is_integer_literal(const std::string& text) {
  const std::size_t start = (!text.empty() && (text[0] == '-' || text[0] == '+')) ? 1 : 0;
  return text.size() > start && text.size() - start <= 15 &&
         std::all_of(text.begin() + static_cast<std::ptrdiff_t>(start), text.end(),
                     [](char c) { return c >= '0' && c <= '9'; });
}

// A list item or a range end as JSON: integer literals stay integers (lmi.channels is an
// integer field), other numbers are doubles, anything else a string (controller.law).
json literal(const std::string& text) {
  if (is_integer_literal(text)) return json(std::stoll(text));
  if (const auto v = parse_number(text)) return json(*v);
  return json(text);
}

double number_or_throw(const std::string& text, const std::string& spec, const char* what) {
  const auto v = parse_number(text);
  if (!v) throw InputError("", "--vary spec '" + spec + "': " + what + " '" + text + "' is not a finite number");
  return *v;
}

std::size_t count_or_throw(const std::string& text, const std::string& spec) {
  if (!is_integer_literal(text) || text[0] == '-' || text[0] == '+' || std::stoll(text) < 1) {
    throw InputError("", "--vary spec '" + spec + "': count '" + text + "' is not an integer >= 1");
  }
  return static_cast<std::size_t>(std::stoll(text));
}

double round15(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.15g", v);
  return std::strtod(text, nullptr);
}

// ------------------------------------------------------------------------------------------
// Records

double spectral_norm(const Eigen::MatrixXd& m) {
  if (m.size() == 0) return 0.0;
  return Eigen::JacobiSVD<Eigen::MatrixXd>(m).singularValues()(0);
}

std::string failure_text(const Failure& f) {
  std::ostringstream s;
  s << "replay: " << to_string(f.kind) << " at t = " << f.time;
  if (!f.channel.empty()) s << " (" << f.channel << ")";
  s << ": " << f.reason;
  return s.str();
}

json empty_record(const SweepPlan& plan, std::size_t index) {
  json values = json::object();
  const std::vector<json> point = plan.grid().point(index);
  for (std::size_t a = 0; a < point.size(); ++a) values[plan.grid().axes()[a].key] = point[a];
  json r = {{"index", index}, {"values", values}, {"status", nullptr}, {"t", nullptr},
            {"gamma", nullptr}, {"eps", nullptr}, {"M1", nullptr}, {"M2", nullptr},
            {"L1_norm", nullptr}, {"L2_norm", nullptr}, {"warm", nullptr}, {"newton", nullptr},
            {"seconds", nullptr}, {"error", nullptr}};
  if (plan.options().synthesis.replay) r["replay"] = nullptr;
  return r;
}

void flatten(const json& value, const std::string& prefix, std::vector<std::pair<std::string, json>>& out) {
  if (value.is_object()) {
    for (auto it = value.begin(); it != value.end(); ++it) flatten(it.value(), prefix + "." + it.key(), out);
  } else if (value.is_array()) {
    for (std::size_t i = 0; i < value.size(); ++i) flatten(value[i], prefix + "." + std::to_string(i), out);
  } else {
    out.emplace_back(prefix, value);
  }
}

// Every column of a replay summary (a summary with a failure, so that failure.* are there).
std::vector<std::string> replay_columns() {
  SimulationSummary s;
  s.failure = Failure{};
  s.max_attitude_ratio = Eigen::Vector2d::Zero();  // two columns, empty without an attitude box
  std::vector<std::pair<std::string, json>> flat;
  flatten(to_json(s), "replay", flat);
  std::vector<std::string> names;
  for (const auto& f : flat) names.push_back(f.first);
  return names;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("", "cannot read " + path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

// ------------------------------------------------------------------------------------------

std::vector<json> parse_spec(const std::string& spec) {
  if (spec.empty()) throw InputError("", "--vary: empty SPEC (start:stop:count, log:start:stop:count or v1,v2,...)");
  const std::vector<std::string> colon = split(spec, ':');
  if (colon.size() == 3 || (colon.size() == 4 && colon[0] == "log")) {
    const bool log = colon.size() == 4;
    const std::size_t o = log ? 1 : 0;
    const double a = number_or_throw(colon[o], spec, "start");
    const double b = number_or_throw(colon[o + 1], spec, "stop");
    const std::size_t count = count_or_throw(colon[o + 2], spec);
    if (count == 1 && a != b) {
      throw InputError("", "--vary spec '" + spec + "': a count of 1 needs start == stop");
    }
    if (log && (a <= 0.0 || b <= 0.0)) {
      throw InputError("", "--vary spec '" + spec + "': log spacing needs start > 0 and stop > 0");
    }
    const bool integers = !log && is_integer_literal(colon[0]) && is_integer_literal(colon[1]);
    std::vector<json> values;
    values.reserve(count);
    for (std::size_t i = 0; i < count; ++i) {
      // Interpolation from both ends (not start + i step) hits both endpoints exactly.
      const double w = count == 1 ? 0.0 : static_cast<double>(i) / static_cast<double>(count - 1);
      double v;
      if (i == 0) {
        v = a;
      } else if (i + 1 == count) {
        v = b;
      } else if (log) {
        v = std::exp((1.0 - w) * std::log(a) + w * std::log(b));
      } else {
        v = (a * static_cast<double>(count - 1 - i) + b * static_cast<double>(i)) / static_cast<double>(count - 1);
      }
      // Rounded to 15 significant digits, so that 0.05:0.3:6 gives the decimals a user would
      // type (0.2, not 0.19999999999999998); the change is below 1e-15 relative.
      v = round15(v);
      if (integers && v == std::floor(v)) {
        values.emplace_back(static_cast<long long>(v));
      } else {
        values.emplace_back(v);
      }
    }
    return values;
  }
  if (colon.size() != 1) {
    throw InputError("", "--vary spec '" + spec + "': expected start:stop:count, log:start:stop:count or v1,v2,...");
  }
  std::vector<json> values;
  for (const std::string& item : split(spec, ',')) {
    if (item.empty()) throw InputError("", "--vary spec '" + spec + "': empty list item");
    values.push_back(literal(item));
  }
  return values;
}

Axis parse_vary(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos) throw InputError("", "--vary '" + text + "': expected KEY=SPEC");
  Axis axis{text.substr(0, eq), parse_spec(text.substr(eq + 1))};
  const std::string& key = axis.key;
  if (key.empty()) throw InputError("", "--vary '" + text + "': empty KEY");
  if (key.front() == '.' || key.back() == '.' || key.find("..") != std::string::npos) {
    throw InputError("", "--vary key '" + key + "': empty segment");
  }
  return axis;
}

Grid::Grid(std::vector<Axis> axes, bool zip) : axes_(std::move(axes)), zip_(zip) {
  if (axes_.empty()) throw InputError("", "sweep: no --vary given");
  for (std::size_t a = 0; a < axes_.size(); ++a) {
    for (std::size_t b = 0; b < a; ++b) {
      if (axes_[a].key == axes_[b].key) throw InputError("", "--vary key '" + axes_[a].key + "' given twice");
    }
  }
  if (zip_) {
    size_ = axes_[0].values.size();
    for (const Axis& axis : axes_) {
      if (axis.values.size() != size_) {
        throw InputError("", "--zip: '" + axes_[0].key + "' has " + std::to_string(size_) + " values but '" +
                                 axis.key + "' has " + std::to_string(axis.values.size()));
      }
    }
  } else {
    size_ = 1;
    for (const Axis& axis : axes_) {
      if (axis.values.size() > (std::size_t{1} << 40) / size_) throw InputError("", "sweep: the grid is too large");
      size_ *= axis.values.size();
    }
  }
}

std::vector<json> Grid::point(std::size_t index) const {
  std::vector<json> values(axes_.size());
  if (zip_) {
    for (std::size_t a = 0; a < axes_.size(); ++a) values[a] = axes_[a].values[index];
    return values;
  }
  // Mixed radix, the last axis fastest.
  for (std::size_t a = axes_.size(); a-- > 0;) {
    const std::size_t n = axes_[a].values.size();
    values[a] = axes_[a].values[index % n];
    index /= n;
  }
  return values;
}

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
                  {"max_outer", s.solver.max_outer}, {"max_newton", s.solver.max_newton},
                  {"newton_tol", s.solver.newton_tol}, {"reduce", s.solver.reduce},
                  {"linear_solver", to_string(s.solver.linear_solver)}}},
      {"replay", s.replay},
      {"warm", {{"block", options_.warm_block}, {"mu", options_.warm_mu}}},
      {"timeout", options_.timeout},
      {"replay_settings", {{"integrator", r.integrator}, {"rtol", r.rtol}, {"atol", r.atol}, {"step", r.step},
                           {"max_steps", r.max_steps}}}};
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

json SweepPlan::failed_record(std::size_t index, const std::string& error) const {
  json record = empty_record(*this, index);
  record["status"] = "error";
  record["error"] = error;
  return record;
}

std::size_t SweepPlan::anchor(std::size_t index) const {
  // Blocks never cross a row of the last axis: the first point of the next row is the far end
  // of the last one. Zip grids are one row.
  const std::size_t row = grid_.zip() ? grid_.size() : grid_.axes().back().values.size();
  const std::size_t within = index % row;
  return index - within % options_.warm_block;
}

PointRun SweepPlan::run_point(std::size_t index, const Eigen::VectorXd& warm_from) const {
  const auto start = std::chrono::steady_clock::now();
  PointRun run;
  json& record = run.record;
  record = empty_record(*this, index);
  try {
    Problem problem;
    try {
      problem = problem_from_json(point_document(index));
    } catch (const InputError& e) {
      record["status"] = "invalid";
      record["error"] = e.what();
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
    record["status"] = json(cert.status);
    record["t"] = cert.t;
    record["gamma"] = cert.decision.gamma;
    record["eps"] = std::vector<double>(cert.decision.epsilon.begin(),
                                        cert.decision.epsilon.begin() + cert.epsilon_count);
    record["M1"] = cert.lmi_data.M1;
    record["M2"] = cert.lmi_data.M2;
    record["warm"] = synthesis.result.info.warm_started;
    record["newton"] = synthesis.result.info.newton_iterations;
    if (cert.status == SolveStatus::Feasible) {
      record["L1_norm"] = spectral_norm(cert.gains.L1);
      record["L2_norm"] = spectral_norm(cert.gains.L2);
    }
    if (cert.status == SolveStatus::Inaccurate) record["error"] = "solver: inaccurate: " + cert.solver.message;
    if (options_.synthesis.replay && cert.replay) {
      record["replay"] = to_json(*cert.replay);
      if (cert.replay->failure) record["error"] = failure_text(*cert.replay->failure);
    }
    if (!options_.certs_dir.empty()) write_file_atomically(certificate_path(index), to_json(cert).dump(2) + "\n");
  } catch (const InputError& e) {
    record["status"] = "error";
    record["error"] = e.what();
  } catch (const std::exception& e) {
    record["status"] = "error";
    record["error"] = std::string("internal error: ") + e.what();
  }
  record["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return run;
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

namespace {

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

std::string death_text(int status) {
  if (WIFSIGNALED(status)) return "signal " + std::to_string(WTERMSIG(status)) + " (" + strsignal(WTERMSIG(status)) + ")";
  if (WIFEXITED(status)) return "exit code " + std::to_string(WEXITSTATUS(status));
  return "status " + std::to_string(status);
}

// Positions [first, last) of `indices` that share one anchor. cold: run without the anchor's
// solution (a worker died before it had solved the anchor; solving it again could kill the
// next one).
struct Block {
  std::size_t first = 0, last = 0;
  bool cold = false;
};

std::deque<Block> make_blocks(const SweepPlan& plan, const std::vector<std::size_t>& indices) {
  std::deque<Block> blocks;
  for (std::size_t k = 0; k < indices.size(); ++k) {
    if (k == 0 || plan.anchor(indices[k]) != plan.anchor(indices[k - 1])) {
      blocks.push_back({k, k + 1, false});
    } else {
      blocks.back().last = k + 1;
    }
  }
  return blocks;
}

// Runs a block in order: anchor_solved() once the start is known when the anchor is not one of
// the block's points, done(k, record) for each position k.
template <class Done, class AnchorSolved>
void run_block(const SweepPlan& plan, const std::vector<std::size_t>& indices, const Block& block, Done&& done,
               AnchorSolved&& anchor_solved) {
  Eigen::VectorXd start;
  std::size_t k = block.first;
  const std::size_t anchor = plan.anchor(indices[k]);
  if (anchor == indices[k]) {
    PointRun run = plan.run_point(anchor);
    start = std::move(run.x);
    done(k++, run.record);
  } else if (!block.cold) {
    start = plan.anchor_solution(anchor);
    anchor_solved();
  }
  for (; k < block.last; ++k) done(k, plan.run_point(indices[k], start).record);
}

// A worker process: it reads a block "first last cold" per line and answers "k record" for
// each of its points, and "A" when it has solved an anchor that is not one of them.
[[noreturn]] void worker_main(int fd, const SweepPlan& plan, const std::vector<std::size_t>& indices) {
  std::string pending;
  char buffer[256];
  for (;;) {
    std::string::size_type eol;
    while ((eol = pending.find('\n')) == std::string::npos) {
      const ssize_t got = ::read(fd, buffer, sizeof buffer);
      if (got < 0 && errno == EINTR) continue;
      if (got <= 0) _exit(0);  // no more blocks (or the parent is gone)
      pending.append(buffer, static_cast<std::size_t>(got));
    }
    std::istringstream line(pending.substr(0, eol));
    pending.erase(0, eol + 1);
    Block block;
    int cold = 0;
    line >> block.first >> block.last >> cold;
    block.cold = cold != 0;
    run_block(
        plan, indices, block,
        [&](std::size_t k, const json& record) {
          if (!send_all(fd, std::to_string(k) + " " + record.dump() + "\n")) _exit(3);
        },
        [&]() {
          if (!send_all(fd, "A\n")) _exit(3);
        });
  }
}

struct Worker {
  pid_t pid = -1;
  int fd = -1;
  std::string pending;         // read, not yet a whole line
  std::optional<Block> block;  // what it was sent, less the points it has answered
  bool anchor_solved = false;  // the block's start is known, or not needed (cold)
  std::chrono::steady_clock::time_point deadline;  // of the solve it is running (--timeout)
  bool timed_out = false;                          // killed for it
};

}  // namespace

void run_sweep(const SweepPlan& plan, const std::vector<std::size_t>& indices,
               const std::function<void(const json&)>& emit) {
  const std::size_t n = indices.size();
  std::deque<Block> queue = make_blocks(plan, indices);
  // Fewer blocks than workers: halve the largest until every worker has one (or the blocks are
  // single points). The second half's worker solves the anchor again; the records do not change.
  while (!queue.empty() && queue.size() < plan.options().jobs) {
    const auto largest = std::max_element(queue.begin(), queue.end(), [](const Block& a, const Block& b) {
      return a.last - a.first < b.last - b.first;
    });
    if (largest->last - largest->first < 2) break;
    const Block second{largest->first + (largest->last - largest->first) / 2, largest->last, false};
    largest->last = second.first;
    queue.insert(largest + 1, second);
  }
  const std::size_t jobs = std::min<std::size_t>(plan.options().jobs, queue.size());
  const double timeout = plan.options().timeout;
  using clock = std::chrono::steady_clock;
  const auto limit = std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(timeout));
  // A point that runs too long can only be stopped in a worker process: --timeout uses one even at -j 1.
  if (jobs <= 1 && timeout <= 0.0) {
    for (const Block& block : queue) {
      run_block(plan, indices, block, [&](std::size_t, const json& record) { emit(record); }, [] {});
    }
    return;
  }
  // The parent hands out one block at a time over each worker's socket, so it always knows
  // which point a worker is running: a worker that dies costs exactly that point (an error
  // record), the rest of its block goes to its replacement, and a slow block holds up no
  // static share of the others.
  std::vector<Worker> workers;
  std::vector<std::optional<json>> done(n);

  auto assign = [&](Worker& w) {
    w.block.reset();
    w.anchor_solved = false;
    if (queue.empty()) {
      ::shutdown(w.fd, SHUT_WR);  // no more blocks: the worker exits
      return;
    }
    w.block = queue.front();
    queue.pop_front();
    w.anchor_solved = w.block->cold;
    w.deadline = clock::now() + limit;
    // A dead worker is noticed on read.
    send_all(w.fd, std::to_string(w.block->first) + " " + std::to_string(w.block->last) + " " +
                       (w.block->cold ? "1" : "0") + "\n");
  };
  auto spawn = [&]() {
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
      for (const Worker& w : workers) ::close(w.fd);
      worker_main(sv[1], plan, indices);
    }
    ::close(sv[1]);
    Worker w;
    w.pid = pid;
    w.fd = sv[0];
    workers.push_back(std::move(w));
    assign(workers.back());
  };
  auto stop_all = [&]() {
    for (Worker& w : workers) {
      ::kill(w.pid, SIGTERM);
      ::close(w.fd);
      int status = 0;
      ::waitpid(w.pid, &status, 0);
    }
    workers.clear();
  };

  try {
    for (std::size_t w = 0; w < jobs; ++w) spawn();
    std::size_t emitted = 0;
    while (emitted < n) {
      std::vector<pollfd> fds;
      for (const Worker& w : workers) fds.push_back({w.fd, POLLIN, 0});
      if (fds.empty()) throw std::runtime_error("sweep: no worker process left");
      int wait_ms = -1;
      if (timeout > 0.0) {
        clock::time_point first = clock::time_point::max();
        for (const Worker& w : workers) {
          if (w.block && !w.timed_out) first = std::min(first, w.deadline);
        }
        if (first != clock::time_point::max()) {
          const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(first - clock::now()).count();
          wait_ms = static_cast<int>(std::clamp<long long>(left + 1, 0, 60000));
        }
      }
      if (::poll(fds.data(), fds.size(), wait_ms) < 0) {
        if (errno == EINTR) continue;
        throw std::runtime_error(std::string("poll: ") + std::strerror(errno));
      }
      for (std::size_t i = fds.size(); i-- > 0;) {
        if (!(fds[i].revents & (POLLIN | POLLHUP | POLLERR))) continue;
        Worker& w = workers[i];
        char buffer[1 << 16];
        const ssize_t got = ::read(w.fd, buffer, sizeof buffer);
        if (got < 0 && errno == EINTR) continue;
        if (got > 0) {
          w.pending.append(buffer, static_cast<std::size_t>(got));
          std::string::size_type eol;
          while ((eol = w.pending.find('\n')) != std::string::npos) {
            const std::string line = w.pending.substr(0, eol);
            w.pending.erase(0, eol + 1);
            w.anchor_solved = true;
            w.deadline = clock::now() + limit;  // the next solve starts
            if (line == "A") continue;
            const auto space = line.find(' ');
            const std::size_t k = std::stoul(line.substr(0, space));
            done[k] = json::parse(line.substr(space + 1));
            if (w.block) {
              w.block->first = k + 1;
              if (w.block->first == w.block->last) assign(w);
            }
          }
          continue;
        }
        // End of the socket: the worker finished, or it died (a crash inside the solver).
        int status = 0;
        ::waitpid(w.pid, &status, 0);
        ::close(w.fd);
        if (w.block && w.block->first < w.block->last) {
          const std::size_t k = w.block->first;
          const std::size_t anchor = plan.anchor(indices[k]);
          const std::string running = w.anchor_solved || anchor == indices[k]
                                          ? "this point"
                                          : "this point's warm-start anchor (point " + std::to_string(anchor) + ")";
          done[k] = plan.failed_record(
              indices[k], w.timed_out ? "timeout: the solve of " + running + " ran longer than --timeout " +
                                            detail::num6(timeout) +
                                            " s of wall time (a limit of this machine and its load: another run may finish it)"
                                      : "the worker process running " + running + " died: " + death_text(status));
          if (k + 1 < w.block->last) queue.push_front({k + 1, w.block->last, w.block->cold || !w.anchor_solved});
        }
        workers.erase(workers.begin() + static_cast<std::ptrdiff_t>(i));
      }
      if (timeout > 0.0) {
        // Killed, not yet reaped: its socket ends on a later poll, and the point it was
        // running becomes the timeout record there.
        const clock::time_point now = clock::now();
        for (Worker& w : workers) {
          if (w.block && !w.timed_out && now >= w.deadline) {
            ::kill(w.pid, SIGKILL);
            w.timed_out = true;
          }
        }
      }
      while (!queue.empty() && workers.size() < jobs) spawn();
      while (emitted < n && done[emitted]) {
        const json record = std::move(*done[emitted]);
        done[emitted].reset();
        ++emitted;
        emit(record);
      }
    }
  } catch (...) {
    stop_all();
    throw;
  }
  stop_all();
}

bool is_failure(const json& record) {
  const auto error = record.find("error");
  return error != record.end() && !error->is_null();
}

std::vector<std::string> csv_columns(const json& header) {
  std::vector<std::string> columns{"index"};
  for (const json& axis : header.at("axes")) columns.push_back(axis.at("key").get<std::string>());
  for (const char* c : {"status", "t", "gamma"}) columns.emplace_back(c);
  // Eight multiplier columns for either form (eps.6, eps.7 are empty for the paper form).
  for (int i = 0; i < kMaxEpsilon; ++i) columns.push_back("eps." + std::to_string(i));
  for (const char* c : {"M1", "M2", "L1_norm", "L2_norm", "warm", "newton", "seconds", "error"}) columns.emplace_back(c);
  if (header.at("replay").get<bool>()) {
    for (const std::string& c : replay_columns()) columns.push_back(c);
  }
  return columns;
}

std::string csv_field(const json& value) {
  std::string text;
  if (value.is_null()) return text;
  text = value.is_string() ? value.get<std::string>() : value.dump();
  if (text.find_first_of(",\"\n\r") == std::string::npos) return text;
  std::string quoted = "\"";
  for (char c : text) {
    if (c == '"') quoted += '"';
    quoted += c;
  }
  return quoted + "\"";
}

std::string csv_line(const json& record, const std::vector<std::string>& columns) {
  std::vector<std::pair<std::string, json>> flat;
  for (auto it = record.begin(); it != record.end(); ++it) {
    if (it.key() == "values") {
      for (auto v = it->begin(); v != it->end(); ++v) flat.emplace_back(v.key(), v.value());
    } else {
      flatten(it.value(), it.key(), flat);
    }
  }
  std::map<std::string, json> by_name(flat.begin(), flat.end());
  std::string line;
  for (std::size_t c = 0; c < columns.size(); ++c) {
    if (c) line += ',';
    const auto it = by_name.find(columns[c]);
    if (it != by_name.end()) line += csv_field(it->second);
  }
  return line + "\n";
}

std::vector<std::string> parse_csv_line(const std::string& line) {
  std::vector<std::string> fields(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        fields.back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        fields.back() += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      fields.emplace_back();
    } else {
      fields.back() += c;
    }
  }
  return fields;
}

std::string index_list(std::vector<std::size_t> indices, std::size_t limit) {
  std::sort(indices.begin(), indices.end());
  indices.erase(std::unique(indices.begin(), indices.end()), indices.end());
  std::string out;
  std::size_t items = 0;
  for (std::size_t i = 0; i < indices.size();) {
    std::size_t j = i;
    while (j + 1 < indices.size() && indices[j + 1] == indices[j] + 1) ++j;
    if (items == limit) return out + ", ...";
    out += (out.empty() ? "" : ", ") + std::to_string(indices[i]);
    if (j > i) out += "-" + std::to_string(indices[j]);
    ++items;
    i = j + 1;
  }
  return out;
}

Merged merge_shards(const std::vector<std::string>& paths) {
  if (paths.empty()) throw InputError("", "merge: no shard files given");
  Merged merged;
  std::string sweep;
  std::size_t points = 0;
  std::map<std::size_t, std::string> records;
  std::vector<std::size_t> duplicates;
  for (const std::string& path : paths) {
    std::istringstream in(read_text(path));
    std::string line;
    std::size_t number = 0;
    while (std::getline(in, line)) {
      ++number;
      if (line.empty()) continue;
      json j;
      try {
        j = json::parse(line);
      } catch (const json::parse_error&) {
        throw InputError("", path + ":" + std::to_string(number) + ": not a JSON line");
      }
      if (number == 1) {
        if (!j.is_object() || !j.contains("helisynth_sweep") || !j.contains("sweep_sha256") || !j.contains("points")) {
          throw InputError("", path + ": no sweep header on line 1 (not a helisynth sweep JSON Lines file)");
        }
        const std::string digest = j.at("sweep_sha256").get<std::string>();
        if (merged.header.is_null()) {
          merged.header = j;
          merged.header["shard"] = {0, 1};
          sweep = digest;
          points = j.at("points").get<std::size_t>();
        } else if (digest != sweep) {
          throw InputError("", path + ": from another sweep than " + paths.front() + " (sweep_sha256 " +
                                   digest.substr(0, 12) + " vs " + sweep.substr(0, 12) + ")");
        }
        continue;
      }
      const auto index = j.is_object() ? j.find("index") : j.end();
      if (index == j.end() || !index->is_number_unsigned()) {
        throw InputError("", path + ":" + std::to_string(number) + ": a record without an index");
      }
      const std::size_t i = index->get<std::size_t>();
      if (i >= points) {
        throw InputError("", path + ":" + std::to_string(number) + ": index " + std::to_string(i) +
                                 " outside the grid of " + std::to_string(points) + " points");
      }
      if (!records.emplace(i, line).second) duplicates.push_back(i);
    }
    if (number == 0) throw InputError("", path + ": empty (no sweep header)");
  }
  if (!duplicates.empty()) {
    throw InputError("", "merge: duplicate indices " + index_list(duplicates) + " (a point in more than one file)");
  }
  std::vector<std::size_t> missing;
  for (std::size_t i = 0; i < points; ++i) {
    if (!records.count(i)) missing.push_back(i);
  }
  if (!missing.empty()) {
    throw InputError("", "merge: missing indices " + index_list(missing) + " of " + std::to_string(points) +
                             " (a shard absent or unfinished)");
  }
  for (auto& r : records) merged.records.push_back(std::move(r.second));
  return merged;
}

}  // namespace helisynth
