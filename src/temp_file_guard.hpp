#pragma once
// Internal: removal of a temporary output file when SIGINT or SIGTERM ends the process while
// it is being written (write_file_atomically, simulate's CSV writer). The target file is
// never partial (it appears by rename); this keeps the temporary one from staying behind.
#include <string>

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

}  // namespace helisynth::detail
