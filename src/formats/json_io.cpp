// Reading JSON files: what reaches the typed readers is a regular file of bounded size, parsed
// into a document without duplicate keys and of bounded depth.
#include "helisynth/json_io.hpp"

#include <cerrno>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "helisynth/error.hpp"

namespace helisynth {
namespace {

using nlohmann::json;

// One reference token of a JSON pointer, escaped by nlohmann (RFC 6901: "~" -> "~0", "/" -> "~1").
std::string pointer_token(const std::string& key) { return (json::json_pointer() / key).to_string().substr(1); }

std::string file_kind(mode_t mode) {
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

class Fd {
 public:
  explicit Fd(int fd) : fd_(fd) {}
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  int get() const { return fd_; }

 private:
  int fd_;
};

std::string read_text_file(const std::string& path, const ReadLimits& limits) {
  const auto fail = [&path](const std::string& why) {
    return InputError("", "cannot read " + path + ": " + why);
  };
  // O_NONBLOCK: opening a FIFO without a writer would otherwise block forever; the file type is
  // checked on the open descriptor, so nothing can be swapped in between.
  const Fd fd(::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY));
  if (fd.get() < 0) throw fail(std::strerror(errno));
  struct stat st {};
  if (::fstat(fd.get(), &st) != 0) throw fail(std::strerror(errno));
  if (S_ISDIR(st.st_mode)) throw fail(std::strerror(EISDIR));
  if (!S_ISREG(st.st_mode)) {
    throw fail("not a regular file (" + file_kind(st.st_mode) + "); give a file");
  }
  const auto too_large = [&](const std::string& size) {
    return fail(size + ", over the input limit of " + std::to_string(limits.max_bytes) +
                " bytes (raise it with --max-input-mb)");
  };
  if (static_cast<std::uintmax_t>(st.st_size) > limits.max_bytes) {
    throw too_large(std::to_string(st.st_size) + " bytes");
  }
  std::string text;
  text.reserve(static_cast<std::size_t>(st.st_size));
  char buffer[1 << 16];
  for (;;) {
    const ssize_t got = ::read(fd.get(), buffer, sizeof buffer);
    if (got < 0) {
      if (errno == EINTR) continue;
      throw fail(std::strerror(errno));
    }
    if (got == 0) break;
    text.append(buffer, static_cast<std::size_t>(got));
    // The file may grow while it is read.
    if (text.size() > limits.max_bytes) throw too_large("more than " + std::to_string(limits.max_bytes) + " bytes");
  }
  return text;
}

// "[json.exception.parse_error.101] parse error at line 1, column 9: syntax error ..." becomes
// " (line 1, column 9): syntax error ...".
std::string parse_error_detail(const std::string& what) {
  std::string text = what;
  if (const std::size_t close = text.find("] ");
      text.rfind("[json.exception.", 0) == 0 && close != std::string::npos) {
    text = text.substr(close + 2);
  }
  const std::string lead = "parse error at ";
  if (text.rfind(lead, 0) == 0) {
    const std::size_t colon = text.find(": ");
    if (colon != std::string::npos) {
      return " (" + text.substr(lead.size(), colon - lead.size()) + "): " + text.substr(colon + 2);
    }
  }
  return ": " + text;
}

std::string quoted_token(const std::string& what) {
  const std::size_t first = what.find('\'');
  const std::size_t last = what.rfind('\'');
  return first != std::string::npos && last > first ? what.substr(first + 1, last - first - 1)
                                                    : std::string("a number");
}

// Builds the document from the parser's SAX events, keeping the JSON pointer of the value being
// read, and refuses what the parser would accept silently: a key repeated in one object
// (nlohmann keeps the last, so a file showing "M1": 0.2 could mean 0.01) and nesting beyond
// kMaxNestingDepth. nlohmann's parser callback would do the same, but its end_object scans the
// enclosing container for discarded values, which makes an array of n objects cost O(n^2)
// (200000 {} took 9.4 s); SAX events cost O(1) each.
class DocumentBuilder : public nlohmann::json_sax<json> {
 public:
  json take() { return std::move(root_); }

  bool null() override { return add(json(nullptr)); }
  bool boolean(bool v) override { return add(json(v)); }
  bool number_integer(number_integer_t v) override { return add(json(v)); }
  bool number_unsigned(number_unsigned_t v) override { return add(json(v)); }
  bool number_float(number_float_t v, const string_t&) override { return add(json(v)); }
  bool string(string_t& v) override { return add(json(std::move(v))); }
  bool binary(binary_t& v) override { return add(json::binary(std::move(v))); }

  bool start_object(std::size_t) override { return open(json::object()); }
  bool start_array(std::size_t) override { return open(json::array()); }
  bool end_object() override { return close(); }
  bool end_array() override { return close(); }

  bool key(string_t& k) override {
    Frame& frame = frames_.back();
    frame.key = k;
    if (frame.value->contains(k)) {
      throw InputError(pending_pointer(),
                       "duplicate key \"" + k + "\" (each key may appear once per object)");
    }
    return true;
  }

  bool parse_error(std::size_t, const std::string&,
                   const nlohmann::detail::exception& e) override {
    // 406: a number literal too large for a double (e.g. 1e400), reported without a position.
    if (e.id == 406) {
      throw InputError(pending_pointer(), "number " + quoted_token(e.what()) +
                                              " overflows a double (must be finite)");
    }
    const auto* parse = dynamic_cast<const json::parse_error*>(&e);
    throw InputError("", "malformed JSON at byte " + std::to_string(parse ? parse->byte : 0) +
                             parse_error_detail(e.what()));
  }

 private:
  struct Frame {
    json* value;
    std::string key;  // objects: the key of the value being read
  };

  // Places `v` where the parser is and returns where it went.
  json* place(json&& v) {
    if (frames_.empty()) {
      root_ = std::move(v);
      return &root_;
    }
    Frame& frame = frames_.back();
    if (frame.value->is_array()) {
      frame.value->push_back(std::move(v));
      return &frame.value->back();
    }
    json& slot = (*frame.value)[frame.key];
    slot = std::move(v);
    return &slot;
  }
  bool add(json&& v) {
    place(std::move(v));
    return true;
  }
  bool open(json&& container) {
    if (frames_.size() >= static_cast<std::size_t>(kMaxNestingDepth)) {
      throw InputError(pending_pointer(), "nested deeper than " +
                                              std::to_string(kMaxNestingDepth) + " levels");
    }
    json* where = place(std::move(container));
    frames_.push_back({where, {}});
    return true;
  }
  bool close() {
    frames_.pop_back();
    return true;
  }

  // The pointer of the value the parser is reading (not yet placed).
  std::string pending_pointer() const {
    std::string path;
    for (std::size_t i = 0; i < frames_.size(); ++i) {
      const Frame& frame = frames_[i];
      const bool innermost = i + 1 == frames_.size();
      if (frame.value->is_array()) {
        // An enclosing array's current entry is its last one; the innermost one's is next.
        const std::size_t size = frame.value->size();
        path += "/" + std::to_string(innermost ? size : size - 1);
      } else {
        path += "/" + pointer_token(frame.key);
      }
    }
    return path;
  }

  json root_;
  std::vector<Frame> frames_;
};

}  // namespace

nlohmann::json parse_json_text(const std::string& text) {
  // nlohmann stops at a NUL byte as if the text ended there, so whatever follows would be
  // ignored; no JSON text contains one (inside strings control characters must be escaped).
  if (const std::size_t nul = text.find('\0'); nul != std::string::npos) {
    throw InputError("", "NUL byte at byte " + std::to_string(nul + 1) +
                             " (a JSON text cannot contain one)");
  }
  DocumentBuilder builder;
  try {
    json::sax_parse(text, &builder);
  } catch (const json::exception& e) {
    throw InputError("", std::string("malformed JSON: ") + e.what());
  }
  return builder.take();
}

nlohmann::json read_json_file(const std::string& path, const ReadLimits& limits) {
  return parse_json_text(read_text_file(path, limits));
}

namespace {

[[noreturn]] void refuse_lines(const std::string& name, const std::string& why) {
  throw InputError("", "cannot read " + name + ": " + why);
}

std::string over_limit(const std::string& size, std::uintmax_t limit) {
  return size + ", over the limit of " + std::to_string(limit) + " bytes";
}

}  // namespace

LineReader LineReader::open(const std::string& path, const LineLimits& limits) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  if (fd < 0) refuse_lines(path, std::strerror(errno));
  try {
    LineReader reader = from_fd(fd, path, limits);
    reader.owns_fd_ = true;
    return reader;
  } catch (...) {
    ::close(fd);
    throw;
  }
}

LineReader LineReader::from_fd(int fd, const std::string& name, const LineLimits& limits) {
  struct stat st {};
  std::string why;
  if (::fstat(fd, &st) != 0) {
    why = std::strerror(errno);
  } else if (S_ISDIR(st.st_mode)) {
    why = std::strerror(EISDIR);
  } else if (!S_ISREG(st.st_mode)) {
    why = "not a regular file (" + file_kind(st.st_mode) + "); give a file";
  } else if (static_cast<std::uintmax_t>(st.st_size) > limits.max_bytes) {
    why = over_limit(std::to_string(st.st_size) + " bytes", limits.max_bytes);
  }
  if (!why.empty()) {
    refuse_lines(name, why);
  }
  LineReader reader;
  reader.fd_ = fd;
  reader.name_ = name;
  reader.limits_ = limits;
  return reader;
}

LineReader LineReader::from_text(std::string text, const std::string& name, const LineLimits& limits) {
  if (text.size() > limits.max_bytes) refuse_lines(name, over_limit(std::to_string(text.size()) + " bytes", limits.max_bytes));
  LineReader reader;
  reader.name_ = name;
  reader.limits_ = limits;
  reader.buffer_ = std::move(text);
  reader.eof_ = true;
  return reader;
}

LineReader::LineReader(LineReader&& other) noexcept { *this = std::move(other); }

LineReader& LineReader::operator=(LineReader&& other) noexcept {
  if (this != &other) {
    if (owns_fd_ && fd_ >= 0) ::close(fd_);
    fd_ = std::exchange(other.fd_, -1);
    owns_fd_ = std::exchange(other.owns_fd_, false);
    name_ = std::move(other.name_);
    limits_ = other.limits_;
    buffer_ = std::move(other.buffer_);
    start_ = other.start_;
    offset_ = other.offset_;
    eof_ = other.eof_;
    complete_ = other.complete_;
    number_ = other.number_;
    complete_bytes_ = other.complete_bytes_;
  }
  return *this;
}

LineReader::~LineReader() {
  if (owns_fd_ && fd_ >= 0) ::close(fd_);
}

// Appends the next chunk of the file to buffer_; false at its end.
bool LineReader::fill() {
  if (eof_) return false;
  char chunk[1 << 16];
  for (;;) {
    const ssize_t got = ::pread(fd_, chunk, sizeof chunk, static_cast<off_t>(offset_));
    if (got < 0 && errno == EINTR) continue;
    if (got < 0) refuse_lines(name_, std::strerror(errno));
    if (got == 0) {
      eof_ = true;
      return false;
    }
    offset_ += static_cast<std::uintmax_t>(got);
    buffer_.erase(0, start_);
    start_ = 0;
    // The file may grow while it is read.
    if (offset_ > limits_.max_bytes) refuse_lines(name_, over_limit("more than " + std::to_string(limits_.max_bytes) + " bytes", limits_.max_bytes));
    buffer_.append(chunk, static_cast<std::size_t>(got));
    return true;
  }
}

bool LineReader::next(std::string& line) {
  std::size_t searched = 0;  // from start_
  std::size_t eol;
  while ((eol = buffer_.find('\n', start_ + searched)) == std::string::npos) {
    searched = buffer_.size() - start_;
    if (searched > limits_.max_line_bytes) {
      refuse_lines(name_, "line " + std::to_string(number_ + 1) + " is longer than " +
                              std::to_string(limits_.max_line_bytes) + " bytes");
    }
    if (!fill()) break;
  }
  if (eol == std::string::npos) {
    if (start_ == buffer_.size()) return false;
    line.assign(buffer_, start_, std::string::npos);
    buffer_.clear();
    start_ = 0;
    complete_ = false;
  } else {
    eol -= start_;
    if (eol > limits_.max_line_bytes) {
      refuse_lines(name_, "line " + std::to_string(number_ + 1) + " is longer than " +
                              std::to_string(limits_.max_line_bytes) + " bytes");
    }
    line.assign(buffer_, start_, eol);
    start_ += eol + 1;
    complete_ = true;
    complete_bytes_ += eol + 1;
  }
  ++number_;
  return true;
}

nlohmann::json parse_json_line(const std::string& line, const LineReader& where) {
  try {
    return parse_json_text(line);
  } catch (const InputError& e) {
    throw InputError("", where.name() + ":" + std::to_string(where.number()) + ": " +
                             (e.path().empty() ? e.reason() : std::string(e.what())));
  }
}

void require_nesting_depth(const nlohmann::json& doc, int max_depth) {
  // Depth-first with an explicit stack of (container, next child) frames.
  struct Frame {
    const json* value;
    std::size_t next;
    json::const_iterator it;
  };
  std::vector<Frame> stack;
  if (doc.is_structured()) stack.push_back({&doc, 0, doc.cbegin()});
  while (!stack.empty()) {
    Frame& top = stack.back();
    if (top.it == top.value->cend()) {
      stack.pop_back();
      continue;
    }
    const json& child = *top.it;
    ++top.it;
    ++top.next;
    if (!child.is_structured()) continue;
    if (static_cast<int>(stack.size()) >= max_depth) {
      std::string path;
      for (const Frame& f : stack) {
        // `next` counts the children already visited, so the current one is next - 1.
        auto it = f.it;
        --it;
        path += "/" + (f.value->is_object() ? pointer_token(it.key()) : std::to_string(f.next - 1));
      }
      throw InputError(path, "nested deeper than " + std::to_string(max_depth) + " levels");
    }
    stack.push_back({&child, 0, child.cbegin()});
  }
}

}  // namespace helisynth
