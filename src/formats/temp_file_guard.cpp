#include "formats/temp_file_guard.hpp"

#include <cerrno>
#include <climits>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <optional>
#include <random>

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include "helisynth/certificate.hpp"
#include "helisynth/error.hpp"

namespace helisynth::detail {
namespace {

constexpr std::size_t kMaxPath = 4096;

// Written only with SIGINT and SIGTERM blocked; read by the handler.
struct Registry {
  char paths[kMaxGuardedFiles][kMaxPath];
  volatile std::sig_atomic_t used[kMaxGuardedFiles];
  int guards = 0;
  struct sigaction previous_int {};
  struct sigaction previous_term {};
};
Registry registry;  // NOLINT: see the class comment in the header

extern "C" void remove_and_reraise(int sig) {
  for (int i = 0; i < kMaxGuardedFiles; ++i) {
    if (registry.used[i]) ::unlink(registry.paths[i]);  // async-signal-safe
  }
  struct sigaction dfl {};
  dfl.sa_handler = SIG_DFL;
  sigemptyset(&dfl.sa_mask);
  ::sigaction(sig, &dfl, nullptr);
  ::raise(sig);  // delivered when the handler returns (the signal is blocked inside it)
}

class BlockSignals {
 public:
  BlockSignals() {
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGTERM);
    ::pthread_sigmask(SIG_BLOCK, &set, &old_);
  }
  ~BlockSignals() { ::pthread_sigmask(SIG_SETMASK, &old_, nullptr); }

 private:
  sigset_t old_;
};

}  // namespace

TempFileGuard::TempFileGuard(const std::string& path) {
  if (path.size() >= kMaxPath) return;
  const BlockSignals blocked;
  for (int i = 0; i < kMaxGuardedFiles; ++i) {
    if (registry.used[i]) continue;
    std::memcpy(registry.paths[i], path.c_str(), path.size() + 1);
    registry.used[i] = 1;
    slot_ = i;
    break;
  }
  if (slot_ < 0) return;
  if (registry.guards++ == 0) {
    struct sigaction action {};
    action.sa_handler = remove_and_reraise;
    sigemptyset(&action.sa_mask);
    sigaddset(&action.sa_mask, SIGINT);
    sigaddset(&action.sa_mask, SIGTERM);
    ::sigaction(SIGINT, &action, &registry.previous_int);
    ::sigaction(SIGTERM, &action, &registry.previous_term);
  }
}

TempFileGuard::~TempFileGuard() {
  if (slot_ < 0) return;
  const BlockSignals blocked;
  registry.used[slot_] = 0;
  if (--registry.guards == 0) {
    ::sigaction(SIGINT, &registry.previous_int, nullptr);
    ::sigaction(SIGTERM, &registry.previous_term, nullptr);
  }
}

// ---------------------------------------------------------------------------------------------
// The output policy (the header's comment).

namespace {

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw InputError("", "cannot write " + path + ": " + what);
}

std::string folder_of(const std::string& path) {
  const auto slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  return slash == 0 ? "/" : path.substr(0, slash);
}

std::string name_of(const std::string& path) { return path.substr(path.find_last_of('/') + 1); }

// The final target of `path` through any chain of symbolic links (a relative link target is
// relative to the link's folder); `path` itself when it is not a link or cannot be read (the
// open that follows reports why). Past 40 links it stops, and the open reports ELOOP.
std::string resolve_links(const std::string& path) {
  std::string p = path;
  for (int hops = 0; hops < 40; ++hops) {
    struct stat st {};
    if (::lstat(p.c_str(), &st) != 0 || !S_ISLNK(st.st_mode)) return p;
    char buf[PATH_MAX];
    const ssize_t n = ::readlink(p.c_str(), buf, sizeof buf);
    if (n < 0 || static_cast<std::size_t>(n) >= sizeof buf) return p;
    const std::string target(buf, static_cast<std::size_t>(n));
    p = target[0] == '/' ? target : folder_of(p) + "/" + target;
  }
  return p;
}

// How an output is written (the header's table), and where.
enum class Mode {
  Atomic,   // a temporary file beside `target`, renamed over it
  Stream,   // a character device or FIFO, opened as it is
  InPlace,  // a regular file behind a link whose target has no name to rename over
};

struct Resolved {
  std::string path;     // as given
  std::string target;   // symbolic links resolved
  std::string shown;    // the path for messages: "out.json" or "out.json (-> target)"
  Mode mode = Mode::Atomic;
  bool exists = false;  // a regular file is there (its permission bits are kept)
  mode_t bits = 0;
};

// What the path names is decided by stat (through every link, the kernel's own resolution,
// which also follows /proc's links such as /dev/stdout -> /proc/self/fd/1 -> pipe:[N]); the
// folder a temporary file goes to, by resolving the links by name.
Resolved classify(const std::string& path) {
  Resolved r;
  r.path = path;
  r.target = resolve_links(path);
  r.shown = r.target == path ? path : path + " (-> " + r.target + ")";
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    // A new file (its folder may be missing: the open says so), or a dangling link's target.
    if (errno == ENOENT && ::lstat(r.target.c_str(), &st) != 0 && errno == ENOENT) return r;
    fail(r.shown, errno == ENOENT ? "too many levels of symbolic links" : std::strerror(errno));
  }
  const char* what = nullptr;
  if (S_ISREG(st.st_mode)) {
    r.exists = true;
    r.bits = st.st_mode & 0777;
    struct stat named {};
    const bool same = ::lstat(r.target.c_str(), &named) == 0 && S_ISREG(named.st_mode) &&
                      named.st_dev == st.st_dev && named.st_ino == st.st_ino;
    if (!same) r.mode = Mode::InPlace;
  } else if (S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode)) {
    r.mode = Mode::Stream;
  } else if (S_ISDIR(st.st_mode)) {
    what = "is a directory";
  } else if (S_ISBLK(st.st_mode)) {
    what = "is a block device";
  } else if (S_ISSOCK(st.st_mode)) {
    what = "is a socket";
  } else {
    what = "is not a regular file";
  }
  if (what != nullptr) {
    fail(r.shown, std::string(what) + "; an output must be a regular file, a new path, a character device or a FIFO");
  }
  return r;
}

// A character device or FIFO opened for writing as it is (no O_CREAT, no O_TRUNC), or a
// regular file behind an unnamed link opened in place (truncated or appended to), through the
// path as given; checked
// to still be of that kind (it could have been swapped between the stat and the open).
int open_as_is(const Resolved& r, bool truncate) {
  const int flags = O_WRONLY | O_NOCTTY | O_CLOEXEC | (r.mode != Mode::InPlace ? 0 : truncate ? O_TRUNC : O_APPEND);
  int fd = -1;
  do {
    fd = ::open(r.path.c_str(), flags);
  } while (fd < 0 && errno == EINTR);
  if (fd < 0) fail(r.shown, std::strerror(errno));
  struct stat st {};
  const bool kind = ::fstat(fd, &st) == 0 && (r.mode == Mode::InPlace ? S_ISREG(st.st_mode)
                                                                      : S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode));
  if (!kind) {
    ::close(fd);
    fail(r.shown, "changed while it was being opened");
  }
  return fd;
}

void write_all(int fd, std::string_view bytes, const std::string& shown) {
  for (std::size_t done = 0; done < bytes.size();) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail(shown, std::strerror(errno));
    }
    done += static_cast<std::size_t>(n);
  }
}

}  // namespace

OutputFile::OutputFile(const std::string& path) : path_(path) {
  const Resolved r = classify(path);
  target_ = r.target;
  path_ = r.shown;
  if (r.mode != Mode::Atomic) {
    stream_ = true;
    fd_ = open_as_is(r, true);
    return;
  }
  // The temporary file is in the target's folder: rename is atomic only within a file system.
  // Its name is chosen here rather than by mkstemp so that the guard is registered before the
  // file exists: a SIGINT or SIGTERM at any moment leaves no temporary file behind.
  const std::string dir = folder_of(target_);
  std::random_device rd;
  int error = EEXIST;
  for (int attempt = 0; attempt < 16 && fd_ < 0 && error == EEXIST; ++attempt) {
    tmp_ = dir + "/.helisynth-" + std::to_string(::getpid()) + "-" + std::to_string(rd()) + ".tmp";
    guard_.reset();
    guard_.emplace(tmp_);
    fd_ = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    error = fd_ < 0 ? errno : 0;
  }
  if (fd_ < 0) {
    tmp_.clear();  // nothing was created
    fail(path_, std::strerror(error));
  }
  if (r.exists) (void)::fchmod(fd_, r.bits);  // the replaced file's, as an in-place write keeps them
}

OutputFile::~OutputFile() {
  if (fd_ >= 0) ::close(fd_);
  if (!committed_ && !tmp_.empty()) ::unlink(tmp_.c_str());
}

void OutputFile::write(std::string_view bytes) { write_all(fd_, bytes, path_); }

// fsynced before the rename so that a crash cannot leave a renamed but empty file; on any
// failure the temporary file is removed (destructor) and the target is as it was.
void OutputFile::commit() {
  if (streamed()) {
    const int rc = ::close(fd_);
    fd_ = -1;
    committed_ = true;
    if (rc != 0) fail(path_, std::strerror(errno));
    return;
  }
  if (::fsync(fd_) != 0) fail(path_, std::string("fsync: ") + std::strerror(errno));
  const int rc = ::close(fd_);
  fd_ = -1;  // closed either way: the destructor only removes tmp_
  if (rc != 0) fail(path_, std::strerror(errno));
  if (std::rename(tmp_.c_str(), target_.c_str()) != 0) fail(path_, std::strerror(errno));
  committed_ = true;
  // The rename itself is durable once the folder is synced; a failure here loses nothing
  // written, so it is not an error.
  const int dfd = ::open(folder_of(target_).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

int open_output_in_place(const std::string& path, bool truncate) {
  const Resolved r = classify(path);
  if (r.mode != Mode::Atomic) return open_as_is(r, truncate);
  const int flags = O_WRONLY | O_CREAT | O_CLOEXEC | O_NOCTTY | (truncate ? O_TRUNC : O_APPEND);
  int fd = -1;
  do {
    fd = ::open(r.target.c_str(), flags, 0644);
  } while (fd < 0 && errno == EINTR);
  if (fd < 0) fail(r.shown, std::strerror(errno));
  return fd;
}

namespace {

// A file's identity for check_outputs: st_dev and st_ino of a regular file, or, for
// an output path that does not exist yet, its folder's and its name.
struct Identity {
  dev_t dev = 0;
  ino_t ino = 0;
  std::string name;
  bool operator==(const Identity& o) const { return dev == o.dev && ino == o.ino && name == o.name; }
};

std::optional<Identity> identity(const std::string& path, bool output) {
  if (path.empty()) return std::nullopt;
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) {
    if (!S_ISREG(st.st_mode)) return std::nullopt;  // a stream, or refused when written
    return Identity{st.st_dev, st.st_ino, ""};
  }
  if (errno != ENOENT || !output) return std::nullopt;
  const std::string p = resolve_links(path);  // a new file, or a dangling link's target
  if (::stat(folder_of(p).c_str(), &st) != 0) return std::nullopt;
  return Identity{st.st_dev, st.st_ino, name_of(p)};
}

std::string named(const NamedPath& f) { return f.option + " " + f.path; }

}  // namespace

void check_outputs(const std::vector<NamedPath>& outputs, const std::vector<NamedPath>& inputs) {
  std::vector<std::pair<const NamedPath*, Identity>> seen;
  for (const NamedPath& in : inputs) {
    if (const auto id = identity(in.path, false)) seen.emplace_back(&in, *id);
  }
  const std::size_t input_count = seen.size();
  for (const NamedPath& out : outputs) {
    if (!out.path.empty()) classify(out.path);  // throws for a refused kind
    const auto id = identity(out.path, true);
    if (!id) continue;
    for (std::size_t i = 0; i < seen.size(); ++i) {
      if (!(seen[i].second == *id)) continue;
      throw InputError("", named(out) + " is the same file as " + named(*seen[i].first) +
                               (i < input_count ? ": an output may not replace one of the command's inputs"
                                                : ": two outputs may not be one file"));
    }
    seen.emplace_back(&out, *id);
  }
}

}  // namespace helisynth::detail

// The public entry point (helisynth/certificate.hpp), on the policy above.
namespace helisynth {

void write_file_atomically(const std::string& path, const std::string& text) {
  detail::OutputFile out(path);
  out.write(text);
  out.commit();
}

}  // namespace helisynth
