// helisynth sweep: a parameter study, one record per grid point, streamed in grid order.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

#include "commands.hpp"
#include "helisynth/error.hpp"
#include "helisynth/json.hpp"
#include "helisynth/problem.hpp"
#include "helisynth/sweep.hpp"
#include "../temp_file_guard.hpp"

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
  std::optional<Objective> objective;
  SolverSettings solver;
};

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

std::string read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("", "cannot read " + path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// --resume: the indices already in `path`, after checking that it is this sweep's output and
// cutting a torn last line. A file without even a complete first line starts over.
std::set<std::size_t> resume_indices(const std::string& path, const SweepPlan& plan, bool csv, bool* fresh) {
  std::set<std::size_t> done;
  *fresh = true;
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return done;
  const std::string text = read_all(path);
  const auto last_newline = text.rfind('\n');
  if (last_newline == std::string::npos) return done;  // not even a header: start over
  if (last_newline + 1 != text.size()) std::filesystem::resize_file(path, last_newline + 1);
  *fresh = false;

  const json header = plan.header();
  const std::vector<std::string> columns = csv_columns(header);
  const std::vector<std::size_t> mine = plan.indices();
  const std::set<std::size_t> shard(mine.begin(), mine.end());
  std::istringstream in(text.substr(0, last_newline + 1));
  std::string line;
  std::size_t number = 0;
  auto fail = [&](const std::string& why) {
    throw InputError("", "--resume: " + path + ":" + std::to_string(number) + ": " + why);
  };
  while (std::getline(in, line)) {
    ++number;
    if (number == 1) {
      if (csv) {
        std::string expected;
        for (std::size_t c = 0; c < columns.size(); ++c) expected += (c ? "," : "") + csv_field(columns[c]);
        if (line != expected) fail("not the CSV header of this sweep (other keys or options)");
      } else {
        json j = json::parse(line, nullptr, false);
        if (j.is_discarded() || !j.is_object() || !j.contains("sweep_sha256")) fail("no sweep header");
        if (j.at("sweep_sha256") != header.at("sweep_sha256")) {
          fail("the output of another sweep (other problem, grid or options: sweep_sha256 differs)");
        }
        if (j.value("shard", json()) != header.at("shard")) fail("the output of another shard");
      }
      continue;
    }
    std::size_t index = 0;
    std::vector<json> values;
    if (csv) {
      const std::vector<std::string> fields = parse_csv_line(line);
      if (fields.size() != columns.size() || fields[0].empty() ||
          fields[0].find_first_not_of("0123456789") != std::string::npos) {
        fail("not a record of this sweep");
      }
      index = std::stoul(fields[0]);
      if (index >= plan.grid().size()) fail("index outside the grid");
      const std::vector<json> expected = plan.grid().point(index);
      for (std::size_t a = 0; a < expected.size(); ++a) {
        if (parse_csv_line(csv_field(expected[a]))[0] != fields[1 + a]) fail("values differ from the grid's point " + fields[0]);
      }
    } else {
      const json j = json::parse(line, nullptr, false);
      if (j.is_discarded() || !j.is_object() || !j.contains("index") || !j.at("index").is_number_unsigned()) {
        fail("not a record");
      }
      index = j.at("index").get<std::size_t>();
      if (index >= plan.grid().size()) fail("index outside the grid");
      const std::vector<json> expected = plan.grid().point(index);
      for (std::size_t a = 0; a < expected.size(); ++a) {
        if (j.at("values").value(plan.grid().axes()[a].key, json()) != expected[a]) {
          fail("values differ from the grid's point " + std::to_string(index));
        }
      }
    }
    if (!shard.count(index)) fail("index " + std::to_string(index) + " is not in this shard");
    done.insert(index);
  }
  return done;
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
  const json base = read_json_file(o.problem);
  const Problem problem = problem_from_json(base);
  if (o.replay && !(problem.controller && problem.scenario)) {
    throw InputError("", "--replay: " + o.problem + " has no controller and scenario to replay");
  }
  if (o.resume && o.output.empty()) throw InputError("", "--resume needs -o OUT (the file to resume)");

  std::vector<Axis> axes;
  for (const std::string& v : o.vary) axes.push_back(parse_vary(v));
  SweepOptions options;
  options.synthesis.objective = o.objective;
  options.synthesis.solver = o.solver;
  options.synthesis.replay = o.replay;
  options.jobs = o.jobs ? o.jobs : std::max(1u, std::thread::hardware_concurrency());
  if (!o.shard.empty()) std::tie(options.shard_index, options.shard_count) = parse_shard(o.shard);
  options.certs_dir = o.certs;
  options.warm_block = o.warm_block;
  options.timeout = o.timeout;
  const SweepPlan plan(base, Grid(std::move(axes), o.zip), options);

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
    if (invalid > 0) std::cerr << "helisynth sweep: first invalid " << first_invalid << "\n";
    std::cout << "helisynth sweep: " << plan.grid().size() << " points, " << mine.size() << " in this shard, "
              << invalid << " invalid\n";
    return kExitOk;
  }

  const bool csv = ends_with(o.output, ".csv");
  const json header = plan.header();
  const std::vector<std::string> columns = csv_columns(header);
  bool fresh = true;
  std::set<std::size_t> done;
  if (o.resume) done = resume_indices(o.output, plan, csv, &fresh);
  if (!o.certs.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(o.certs, ec);
    if (ec) throw InputError("", "--certs: cannot create " + o.certs + ": " + ec.message());
  }

  std::unique_ptr<LineWriter> out;
  if (o.output.empty()) {
    out = std::make_unique<LineWriter>(STDOUT_FILENO, "stdout");
  } else {
    out = std::make_unique<LineWriter>(detail::open_output_in_place(o.output, fresh), o.output);
  }
  if (fresh) {
    if (csv) {
      std::string row;
      for (std::size_t c = 0; c < columns.size(); ++c) row += (c ? "," : "") + csv_field(columns[c]);
      out->write(row + "\n");
    } else {
      out->write(header.dump() + "\n");
    }
  }

  std::vector<std::size_t> todo;
  for (const std::size_t i : mine) {
    if (!done.count(i)) todo.push_back(i);
  }
  invalid = 0;
  first_invalid.clear();
  {
    Progress progress(::isatty(STDERR_FILENO) == 1, mine.size(), mine.size() - todo.size());
    run_sweep(plan, todo, [&](const json& record) {
      out->write(csv ? csv_line(record, columns) : record.dump() + "\n");
      progress.add(is_failure(record));
      if (record["status"] == "invalid" && invalid++ == 0) {
        first_invalid = "point " + std::to_string(record["index"].get<std::size_t>()) + ": " +
                        record["error"].get<std::string>();
      }
    });
  }
  if (invalid > 0) {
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
      "Exit: 0 when every point has its record (point failures are records), 2 bad input or usage.");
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
  sub->add_flag("--resume", o->resume, "Skip the points already in OUT (which must be this sweep's output)");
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
  sub->add_option("--certs", o->certs, "Folder for each solved point's certificate (point-<index>.cert.json)");
  enum_option<Objective>(sub->add_option_function<Objective>(
      "--objective", [o](const Objective& objective) { o->objective = objective; },
      "feasibility, max-decay or analytic-center; default: the problem's lmi.objective"));
  sub->add_option("--gap-tol", o->solver.gap_tol, "Stop when the duality gap m*mu <= gap-tol * max(1,|t|)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  sub->callback([o, &run]() { run = [o]() { return run_sweep_command(*o); }; });
}

}  // namespace helisynth::cli
