// The output and progress line of sweep and clear (batch_output.hpp).
#include "cli/batch_output.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <iostream>

#include "helisynth/error.hpp"

namespace helisynth::cli {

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

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

LineWriter::~LineWriter() {
  if (fd_ > 2) ::close(fd_);
}

void LineWriter::write(const std::string& line) {
  std::size_t done = 0;
  while (done < line.size()) {
    const ssize_t n = ::write(fd_, line.data() + done, line.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw InputError("", "cannot write " + name_ + ": " + std::strerror(errno));
    done += static_cast<std::size_t>(n);
  }
}

std::unique_ptr<LineWriter> open_batch_output(const std::string& path, bool resume, const std::string& head,
                                              const std::function<ResumeScan(LineReader&)>& scan,
                                              std::set<std::size_t>& done) {
  if (path.empty()) {
    auto out = std::make_unique<LineWriter>(STDOUT_FILENO, "stdout");
    out->write(head);
    return out;
  }
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode)) {
    if (resume) throw InputError("", "--resume: " + path + " is not a regular file");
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
                             (errno == EWOULDBLOCK ? std::string("another process is writing it (a second run on one output?)")
                                                   : std::string("cannot lock it: ") + std::strerror(errno)) +
                             "; the file is left as it is");
  }
  bool fresh = true;
  std::uintmax_t keep = 0;
  if (resume) {
    LineReader in = LineReader::from_fd(fd, path);
    ResumeScan found = scan(in);
    fresh = found.fresh;
    keep = fresh ? 0 : found.keep_bytes;
    done = std::move(found.done);
  }
  if (::ftruncate(fd, static_cast<off_t>(keep)) != 0 || ::lseek(fd, 0, SEEK_END) < 0) {
    throw InputError("", "cannot write " + path + ": " + std::strerror(errno));
  }
  if (fresh) out->write(head);
  return out;
}

Progress::Progress(bool enabled, std::size_t total, std::size_t already, std::string unit, std::string failed)
    : enabled_(enabled),
      total_(total),
      done_(already),
      unit_(std::move(unit)),
      failed_(std::move(failed)),
      start_(std::chrono::steady_clock::now()) {}

void Progress::add(bool failed) {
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
  char line[200];
  std::snprintf(line, sizeof line, "\r[%s%s] %zu/%zu  %.1f %s/s  ETA %ld:%02ld  %s %zu",
                std::string(static_cast<std::size_t>(filled), '#').c_str(),
                std::string(static_cast<std::size_t>(kWidth - filled), '.').c_str(), done_, total_, rate,
                unit_.c_str(), static_cast<long>(eta) / 60, static_cast<long>(eta) % 60, failed_.c_str(), failures_);
  std::cerr << line << std::flush;
}

Progress::~Progress() {
  if (enabled_ && new_ > 0) std::cerr << "\n";
}

}  // namespace helisynth::cli
