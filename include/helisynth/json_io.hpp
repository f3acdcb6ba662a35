#pragma once
// Reading JSON files safely: regular files only, a size cap, no NUL bytes, no duplicate keys,
// bounded nesting. Every refusal is an InputError (exit 2) before anything recursive runs.
#include <cstdint>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

namespace helisynth {

/// Default cap on an input file's size. The largest legitimate input, a certificate of an
/// n = 32 problem with its dual matrices, is about 3 MB.
inline constexpr std::uintmax_t kDefaultMaxInputBytes = std::uintmax_t{64} << 20;

/// Cap on nesting depth (a scalar is depth 0, [] and {} depth 1). Problem files nest at most
/// 4 levels and certificates 7; recursive code (schema validation, serialisation, copies)
/// runs only on documents within this cap.
inline constexpr int kMaxNestingDepth = 64;

struct ReadLimits {
  std::uintmax_t max_bytes = kDefaultMaxInputBytes;
};

/// Reads and parses a JSON file. InputError ("" path, reason naming the file) when it is not a
/// regular file, is larger than limits.max_bytes, or cannot be read; otherwise the errors of
/// parse_json_text.
nlohmann::json read_json_file(const std::string& path, const ReadLimits& limits = {});

/// Parses JSON text. InputError for malformed JSON (path "" and the byte offset), a NUL byte,
/// a number that overflows a double, a duplicate object key or nesting deeper than
/// kMaxNestingDepth (those three name the JSON pointer).
nlohmann::json parse_json_text(const std::string& text);

/// InputError naming the pointer of the first value nested deeper than `max_depth`. Iterative,
/// so it is safe on any document.
void require_nesting_depth(const nlohmann::json& doc, int max_depth);

/// Default caps on a text file read line by line (a sweep's JSON Lines or CSV output, a shard):
/// the whole file (a million points with replay records of about 1.5 KB each is 1.5 GB), and one
/// line (a header lists every axis value: a million values is about 20 MB).
inline constexpr std::uintmax_t kDefaultMaxLinesFileBytes = std::uintmax_t{4} << 30;
inline constexpr std::uintmax_t kDefaultMaxLineBytes = kDefaultMaxInputBytes;

struct LineLimits {
  std::uintmax_t max_bytes = kDefaultMaxLinesFileBytes;
  std::uintmax_t max_line_bytes = kDefaultMaxLineBytes;
};

/// The lines of a text file, read safely and one at a time: a regular file only (checked on the
/// open descriptor, as read_json_file does), at most limits.max_bytes in all and
/// limits.max_line_bytes per line (InputError naming the file, and the line). Or the lines of a
/// text in memory (the fuzz targets, tests).
class LineReader {
 public:
  /// Opens `path` for reading.
  static LineReader open(const std::string& path, const LineLimits& limits = {});
  /// Reads `fd` (not owned, kept open) from offset 0, named `name` in messages.
  static LineReader from_fd(int fd, const std::string& name, const LineLimits& limits = {});
  static LineReader from_text(std::string text, const std::string& name, const LineLimits& limits = {});
  LineReader(LineReader&&) noexcept;
  LineReader& operator=(LineReader&&) noexcept;
  ~LineReader();

  /// The next line, without its newline; false at the end of the file.
  bool next(std::string& line);
  /// Whether the line last returned ended with a newline (false: the file ends inside it).
  bool complete() const { return complete_; }
  /// 1-based number of the line last returned.
  std::size_t number() const { return number_; }
  /// Bytes from the start of the file through the newline of the last complete line returned.
  std::uintmax_t complete_bytes() const { return complete_bytes_; }
  const std::string& name() const { return name_; }

 private:
  LineReader() = default;
  bool fill();

  int fd_ = -1;
  bool owns_fd_ = false;
  std::string name_;
  LineLimits limits_;
  std::string buffer_;        // read; returned up to start_
  std::size_t start_ = 0;
  std::uintmax_t offset_ = 0;  // bytes read from the file
  bool eof_ = false;
  bool complete_ = true;
  std::size_t number_ = 0;
  std::uintmax_t complete_bytes_ = 0;
};

/// One JSON Lines line parsed like a JSON file (parse_json_text), its errors prefixed with
/// "NAME:LINE: ".
nlohmann::json parse_json_line(const std::string& line, const LineReader& where);

}  // namespace helisynth
