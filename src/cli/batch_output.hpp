#pragma once
// What sweep and clear share on the command line: --shard I/N, the output file (stdout, a device,
// or a regular file locked against a second writer and checked by --resume before it is cut and
// appended to), and the progress line on a terminal.
#include <chrono>
#include <cstddef>
#include <functional>
#include <memory>
#include <set>
#include <string>
#include <utility>

#include "helisynth/json_io.hpp"
#include "helisynth/sweep_file.hpp"

namespace helisynth::cli {

/// "I/N" with integers 0 <= I < N; InputError naming --shard otherwise.
std::pair<std::size_t, std::size_t> parse_shard(const std::string& text);

bool ends_with(const std::string& s, const std::string& suffix);

/// Whole lines, each with one write(2) (retried on a short write), so that an interrupted run
/// leaves complete lines only but perhaps a torn last one, which --resume drops.
class LineWriter {
 public:
  explicit LineWriter(int fd, std::string name) : fd_(fd), name_(std::move(name)) {}
  LineWriter(const LineWriter&) = delete;
  LineWriter& operator=(const LineWriter&) = delete;
  ~LineWriter();
  void write(const std::string& line);

 private:
  int fd_;
  std::string name_;
};

/// The output: stdout (empty path), a device or FIFO written as it is, or a regular file locked
/// (flock) and, with `resume`, checked by `scan` before it is changed, then cut to what is kept.
/// `head` is written unless the resumed file already has it; `done` gets the indices found.
std::unique_ptr<LineWriter> open_batch_output(const std::string& path, bool resume, const std::string& head,
                                              const std::function<ResumeScan(LineReader&)>& scan,
                                              std::set<std::size_t>& done);

/// Points done/total, rate, ETA and failures on one terminal line, at most ten times a second.
class Progress {
 public:
  Progress(bool enabled, std::size_t total, std::size_t already, std::string unit = "points",
           std::string failed = "failures");
  void add(bool failed);
  ~Progress();

 private:
  bool enabled_;
  std::size_t total_, done_, new_ = 0, failures_ = 0;
  std::string unit_, failed_;
  std::chrono::steady_clock::time_point start_, last_{};
};

}  // namespace helisynth::cli
