#pragma once
// Internal: the one output policy of every writer (docs/RELIABILITY.md, "Outputs, decided
// claims and labels"), and the removal of a temporary output file when SIGINT or SIGTERM ends
// the process while it is being written.
//
// What is at an output path decides how it is written:
//   nothing, or a regular file   atomically: a temporary file in the same folder, fsynced,
//                                then renamed over the path (a regular file keeps its mode);
//   a symbolic link              through it: its final target is written by these same rules,
//                                in the target's folder; the link itself is kept;
//   a character device, a FIFO   streamed to: opened for writing, never created, truncated,
//                                renamed over nor removed (as root, `-o /dev/null` once
//                                replaced the machine's /dev/null with a regular file);
//   a regular file behind a link whose target has no name (/dev/stdout of a redirected
//                                shell, /proc/self/fd/N): written in place through the link;
//   anything else                refused with InputError (exit 2): a directory, a socket, a
//                                block device (writing one would overwrite a disk).
// And no output may be one of the command's own inputs, nor another of its outputs
// (check_outputs, which every command calls before it starts).
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace helisynth::detail {

/// While alive, a SIGINT or SIGTERM unlinks `path` and then ends the process by the same
/// signal (default action, so the exit status still says which). Signals are blocked while
/// the guard registers and unregisters, so there is no moment when the file exists unguarded
/// once the constructor has returned.
///
/// The registry is the one piece of process-wide state in the library: a signal handler can
/// reach nothing else. It holds at most kMaxGuardedFiles paths; beyond that a guard is inert.
class TempFileGuard {
 public:
  explicit TempFileGuard(const std::string& path);
  TempFileGuard(const TempFileGuard&) = delete;
  TempFileGuard& operator=(const TempFileGuard&) = delete;
  ~TempFileGuard();

 private:
  int slot_ = -1;
};

inline constexpr int kMaxGuardedFiles = 8;

/// One output, written by the policy above. The constructor resolves the path and opens the
/// temporary file (or the device or FIFO; a FIFO's open waits for its reader, as a shell's
/// `>` does); write() appends; commit() makes the file appear (rename) or ends the stream.
/// Destroyed uncommitted, the temporary file is removed and a regular target is left as it was
/// (a stream cannot be taken back: a device or FIFO may have received part of the bytes).
/// Every error is an InputError("", "cannot write <path>: ...").
class OutputFile {
 public:
  explicit OutputFile(const std::string& path);
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;
  ~OutputFile();

  void write(std::string_view bytes);
  void commit();
  /// True when the output is written as it is (a character device, a FIFO, a file behind an
  /// unnamed link), not renamed into place.
  bool streamed() const { return stream_; }

 private:
  std::string path_;    // as the user gave it, for messages
  std::string target_;  // the file whose content is replaced: symbolic links resolved
  std::string tmp_;     // the temporary file beside target_; empty when there is none
  int fd_ = -1;
  bool stream_ = false;
  bool committed_ = false;
  std::optional<TempFileGuard> guard_;  // released after the destructor removed tmp_
};

/// For a writer that appends as it goes and is read back by --resume (sweep's records): the
/// same classification, but a regular file or new path is opened in place (truncated when
/// `truncate`, else appended to), not atomically. Returns the descriptor (O_CLOEXEC).
int open_output_in_place(const std::string& path, bool truncate);

/// An option's name and the path given to it ("--junit", "out.xml"); an empty path (stdout,
/// or an option not given) is skipped.
struct NamedPath {
  std::string option;
  std::string path;
};

/// Before any work: throws InputError (exit 2) when an output is of a kind the policy refuses
/// (a directory, a socket, a block device), or when an output whose target is a regular file
/// or a new path is the same file as one of `inputs` or as another of `outputs`: same st_dev
/// and st_ino (through symbolic links and hard links), or, for a path that does not exist
/// yet, the same folder and name. Outputs that are devices or FIFOs are streams, which
/// replace nothing. (The writers classify the path again when they open it.)
void check_outputs(const std::vector<NamedPath>& outputs, const std::vector<NamedPath>& inputs);

}  // namespace helisynth::detail
