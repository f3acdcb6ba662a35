// helisynth sweep: a parameter study, one record per grid point, streamed in grid order.
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

#include "cli/commands.hpp"
#include "cli/common_options.hpp"
#include "helisynth/error.hpp"
#include "helisynth/json.hpp"
#include "helisynth/json_io.hpp"
#include "helisynth/problem.hpp"
#include "helisynth/sweep.hpp"
#include "formats/temp_file_guard.hpp"

namespace helisynth::cli {
namespace {

using nlohmann::json;

struct SweepCliOptions {
  std::string problem;
  std::vector<std::string> vary;
  bool zip = false;
  bool replay = false;
  unsigned jobs = 0;  // 0: every hardware thread
  std::string shard;
  std::string output;
  bool resume = false;
  bool check = false;
  std::string certs;
  std::size_t warm_block = SweepOptions{}.warm_block;
  double timeout = 0.0;
  std::size_t max_points = kDefaultMaxPoints;
  std::optional<Objective> objective;
  SolverSettings solver;
  double max_input_mb = default_max_input_mb();
  bool quiet = false;
};

// A key that LMI (31) does not read (MODEL.md section 3): the controller and the scenario only
// enter the replay, the problem's own gains are replaced by the synthesised ones, and the name
// and description are text. Everything else (airframe, lmi) may change t*.
bool outside_lmi(const std::string& key) {
  const std::string top = key.substr(0, key.find('.'));
  return top == "controller" || top == "scenario" || top == "gains" || top == "name" || top == "description";
}

// One log line when no varied key can change t*.
std::string outside_lmi_note(const std::vector<Axis>& axes, bool replay) {
  std::string keys;
  for (const Axis& a : axes) {
    if (!outside_lmi(a.key)) return "";
    keys += (keys.empty() ? "" : ", ") + a.key;
  }
  if (keys.empty()) return "";
  return "helisynth sweep: note: every varied key (" + keys + ") is outside LMI (31), so t* cannot change from " +
         "point to point" +
         (replay ? std::string(" (only the replay differs)") : std::string("; add --replay to see their effect on the closed loop")) +
         "\n";
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::pair<std::size_t, std::size_t> parse_shard(const std::string& text) {
  const auto slash = text.find('/');
  auto number = [&](const std::string& s) -> std::size_t {
    if (s.empty() || s.size() > 9 || s.find_first_not_of("0123456789") != std::string::npos) {
      throw InputError("", "--shard '" + text + "': expected I/N with integers 0 <= I < N");
    }
    return static_cast<std::size_t>(std::stoul(s));
  };
  if (slash == std::string::npos) throw InputError("", "--shard '" + text + "': expected I/N");
  return {number(text.substr(0, slash)), number(text.substr(slash + 1))};
}

// Whole lines, each with one write(2) (retried on a short write), so that an interrupted sweep
// leaves complete lines only but perhaps a torn last one, which --resume drops.
class LineWriter {
 public:
  explicit LineWriter(int fd, std::string name) : fd_(fd), name_(std::move(name)) {}
  LineWriter(const LineWriter&) = delete;
  LineWriter& operator=(const LineWriter&) = delete;
  ~LineWriter() {
    if (fd_ > 2) ::close(fd_);
  }
  void write(const std::string& line) {
    std::size_t done = 0;
    while (done < line.size()) {
      const ssize_t n = ::write(fd_, line.data() + done, line.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) throw InputError("", "cannot write " + name_ + ": " + std::strerror(errno));
      done += static_cast<std::size_t>(n);
    }
  }

 private:
  int fd_;
  std::string name_;
};

// --certs: the folder exists and takes a file, before any solve (else every solved point would
// become an error record).
void prepare_certs_dir(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw InputError("", "--certs: cannot create " + dir + ": " + ec.message());
  std::string probe = dir + "/.helisynth-probe-XXXXXX";
  const int fd = ::mkstemp(probe.data());
  if (fd < 0) throw InputError("", "--certs: cannot write in " + dir + ": " + std::strerror(errno));
  ::close(fd);
  ::unlink(probe.c_str());
}

// The output: stdout, a device or FIFO written as it is, or a regular file locked against a
// second writer (flock), checked by --resume before it is changed, then cut to what is kept.
// `done`: the indices --resume found.
std::unique_ptr<LineWriter> open_output(const SweepCliOptions& o, const SweepPlan& plan, bool csv,
                                        std::set<std::size_t>& done) {
  const std::string head = file_head(plan.header(), csv);
  if (o.output.empty()) {
    auto out = std::make_unique<LineWriter>(STDOUT_FILENO, "stdout");
    out->write(head);
    return out;
  }
  const std::string& path = o.output;
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode)) {
    if (o.resume) throw InputError("", "--resume: " + path + " is not a regular file");
    const int fd = ::open(path.c_str(), O_WRONLY | O_CLOEXEC | O_NOCTTY);
    if (fd < 0) throw InputError("", "cannot write " + path + ": " + std::strerror(errno));
    auto out = std::make_unique<LineWriter>(fd, path);
    out->write(head);
    return out;
  }
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOCTTY, 0644);
  if (fd < 0) throw InputError("", "cannot write " + path + ": " + std::strerror(errno));
  auto out = std::make_unique<LineWriter>(fd, path);  // closes fd on a throw
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    throw InputError("", "-o " + path + ": " +
                             (errno == EWOULDBLOCK ? std::string("another process is writing it (a second sweep on one output?)")
                                                   : std::string("cannot lock it: ") + std::strerror(errno)) +
                             "; the file is left as it is");
  }
  bool fresh = true;
  std::uintmax_t keep = 0;
  if (o.resume) {
    LineReader in = LineReader::from_fd(fd, path);
    ResumeScan scan = scan_for_resume(in, plan, csv);
    fresh = scan.fresh;
    keep = fresh ? 0 : scan.keep_bytes;
    done = std::move(scan.done);
  }
  if (::ftruncate(fd, static_cast<off_t>(keep)) != 0 || ::lseek(fd, 0, SEEK_END) < 0) {
    throw InputError("", "cannot write " + path + ": " + std::strerror(errno));
  }
  if (fresh) out->write(head);
  return out;
}

// Points done/total, rate, ETA and failures on one terminal line, at most ten times a second.
class Progress {
 public:
  Progress(bool enabled, std::size_t total, std::size_t already)
      : enabled_(enabled), total_(total), done_(already), start_(std::chrono::steady_clock::now()) {}
  void add(bool failed) {
    ++done_;
    ++new_;
    failures_ += failed ? 1 : 0;
    if (!enabled_) return;
    const auto now = std::chrono::steady_clock::now();
    if (done_ < total_ && now - last_ < std::chrono::milliseconds(100)) return;
    last_ = now;
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    const double rate = elapsed > 0 ? static_cast<double>(new_) / elapsed : 0.0;
    const double eta = rate > 0 ? static_cast<double>(total_ - done_) / rate : 0.0;
    constexpr int kWidth = 30;
    const int filled = total_ ? static_cast<int>(kWidth * done_ / total_) : kWidth;
    char line[160];
    std::snprintf(line, sizeof line, "\r[%s%s] %zu/%zu  %.1f points/s  ETA %ld:%02ld  failures %zu",
                  std::string(static_cast<std::size_t>(filled), '#').c_str(),
                  std::string(static_cast<std::size_t>(kWidth - filled), '.').c_str(), done_, total_, rate,
                  static_cast<long>(eta) / 60, static_cast<long>(eta) % 60, failures_);
    std::cerr << line << std::flush;
  }
  ~Progress() {
    if (enabled_ && new_ > 0) std::cerr << "\n";
  }

 private:
  bool enabled_;
  std::size_t total_, done_, new_ = 0, failures_ = 0;
  std::chrono::steady_clock::time_point start_, last_{};
};

int run_sweep_command(const SweepCliOptions& o) {
  detail::check_outputs({{"-o", o.output}}, {{"problem", o.problem}});
  const json base = read_json_file(o.problem, input_limits(o.max_input_mb));
  const Problem problem = problem_from_json(base);
  if (o.replay && !(problem.controller && problem.scenario)) {
    throw InputError("", "--replay: " + o.problem + " has no controller and scenario to replay");
  }
  if (o.resume && o.output.empty()) throw InputError("", "--resume needs -o OUT (the file to resume)");

  std::vector<Axis> axes;
  for (const std::string& v : o.vary) axes.push_back(parse_vary(v, o.max_points));
  if (!o.quiet) std::cerr << outside_lmi_note(axes, o.replay);
  SweepOptions options;
  options.synthesis.objective = o.objective;
  options.synthesis.solver = o.solver;
  options.synthesis.replay = o.replay;
  options.jobs = o.jobs ? o.jobs : std::max(1u, std::thread::hardware_concurrency());
  if (!o.shard.empty()) std::tie(options.shard_index, options.shard_count) = parse_shard(o.shard);
  options.certs_dir = o.certs;
  options.warm_block = o.warm_block;
  options.timeout = o.timeout;
  const SweepPlan plan(base, Grid(std::move(axes), o.zip, o.max_points), options);

  // Points are loaded, before any solve, until one is valid: a key or value that no point
  // accepts is a usage error. The rest are loaded once, by the workers (--check loads them all
  // here), and invalid ones become records, counted on stderr at the end.
  const std::vector<std::size_t> mine = plan.indices();
  std::size_t invalid = 0;
  std::string first_invalid;
  for (const std::size_t i : mine) {
    try {
      problem_from_json(plan.point_document(i));
      if (!o.check) break;
    } catch (const InputError& e) {
      if (invalid++ == 0) first_invalid = "point " + std::to_string(i) + ": " + e.what();
    }
  }
  if (!mine.empty() && invalid == mine.size()) {
    throw InputError("", "every point of the sweep is invalid; " + first_invalid);
  }

  if (o.check) {
    if (invalid > 0 && !o.quiet) std::cerr << "helisynth sweep: first invalid " << first_invalid << "\n";
    std::cout << "helisynth sweep: " << plan.grid().size() << " points, " << mine.size() << " in this shard, "
              << invalid << " invalid\n";
    return kExitOk;
  }

  const bool csv = ends_with(o.output, ".csv");
  const std::vector<std::string> columns = csv_columns(plan.header());
  if (!o.certs.empty()) prepare_certs_dir(o.certs);
  std::set<std::size_t> done;
  const std::unique_ptr<LineWriter> out = open_output(o, plan, csv, done);

  std::vector<std::size_t> todo;
  for (const std::size_t i : mine) {
    if (!done.count(i)) todo.push_back(i);
  }
  invalid = 0;
  first_invalid.clear();
  {
    Progress progress(!o.quiet && ::isatty(STDERR_FILENO) == 1, mine.size(), mine.size() - todo.size());
    run_sweep(plan, todo, [&](const json& record) {
      out->write(csv ? csv_line(record, columns) : record.dump() + "\n");
      progress.add(is_failure(record));
      if (record["status"] == "invalid" && invalid++ == 0) {
        first_invalid = "point " + std::to_string(record["index"].get<std::size_t>()) + ": " +
                        record["error"].get<std::string>();
      }
    });
  }
  if (invalid > 0 && !o.quiet) {
    std::cerr << "helisynth sweep: " << invalid << " of " << todo.size() << " points run were invalid (recorded "
              << "with their error); first: " << first_invalid << "\n";
  }
  return kExitOk;
}

}  // namespace

void setup_sweep(CLI::App& app, Runner& run) {
  auto o = std::make_shared<SweepCliOptions>();
  CLI::App* sub = app.add_subcommand(
      "sweep",
      "Synthesise (and replay) PROBLEM at every point of a grid of substitutions and write one record per\n"
      "point (JSON Lines with a header line, or CSV), in grid order whatever -j is, as points complete.\n"
      "  helisynth sweep problems/aerospace2023.json --vary lmi.M1=0:0.3:7 --vary lmi.M2=log:0.001:0.3:12 -o s.jsonl\n"
      "Exit: 0 when every point has its record (point failures are records), 2 bad input or usage (an output\n"
      "another sweep is writing, a --resume file that is not this sweep's, --certs that cannot be written,\n"
      "a grid over --max-points).");
  sub->add_option("problem", o->problem, "Base problem file (schemas/problem.schema.json)")->required();
  sub->add_option("--vary", o->vary,
                  "KEY=SPEC, repeatable. KEY: dotted path into the problem (lmi.M2, airframe.inertia.0,\n"
                  "lmi.epsilon.2.max; an array key such as lmi.lipschitz.rates sets every element).\n"
                  "SPEC: start:stop:count (inclusive linspace), log:start:stop:count, or v1,v2,...")
      ->required()
      ->allow_extra_args(false);
  sub->add_flag("--zip", o->zip, "Pair the --vary lists element by element instead of the Cartesian grid");
  sub->add_flag("--replay", o->replay, "Replay the closed loop of every feasible point (record 'replay')");
  sub->add_option("-j,--jobs", o->jobs, "Points solved in parallel (worker processes, each single-threaded; default: all cores)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--shard", o->shard, "I/N: run only the points with index % N == I (merge joins the shards)");
  sub->add_option("-o,--output", o->output, "Output file (.csv: CSV; else JSON Lines); default stdout");
  sub->add_flag("--resume", o->resume,
                "Skip the points already in OUT. OUT is read and checked first (its header's sweep digest\n"
                "and shard, every record); a file that is not this sweep's output is refused and left as it\n"
                "is. Then a torn last line is cut and the missing points are appended. One sweep at a time\n"
                "writes an -o file (a lock: a second is refused)");
  sub->add_flag("--check", o->check, "Check the keys and load every point, print the point count, solve nothing");
  sub->add_option("--warm-block", o->warm_block,
                  "K: each row of the last axis in blocks of K points; a block's first point is solved cold\n"
                  "and the others start from its solution (1: every point cold). Part of the sweep's identity")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  sub->add_option("--timeout", o->timeout,
                  "SECONDS: a point whose solve runs longer is killed and recorded as an error (wall time:\n"
                  "such a record depends on the machine and its load); default: no limit")
      ->check(CLI::PositiveNumber);
  sub->add_option("--max-points", o->max_points,
                  "Refuse a grid of more points than this (a typo in a count would otherwise allocate and\n"
                  "run for days); raise it explicitly for a larger study")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  sub->add_option("--certs", o->certs, "Folder for each solved point's certificate (point-<index>.cert.json)");
  enum_option<Objective>(sub->add_option_function<Objective>(
      "--objective", [o](const Objective& objective) { o->objective = objective; },
      "feasibility, max-decay or analytic-center; default: the problem's lmi.objective"));
  add_solver_options(sub, o->solver);
  add_input_limit_option(sub, o->max_input_mb, "a problem file");
  sub->add_flag("-q,--quiet", o->quiet,
                "No log on stderr: no progress line, no count of invalid points (their records carry the error);\n"
                "errors always print");
  sub->callback([o, &run]() { run = [o]() { return run_sweep_command(*o); }; });
}

}  // namespace helisynth::cli
