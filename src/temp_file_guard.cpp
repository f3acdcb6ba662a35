#include "temp_file_guard.hpp"

#include <atomic>
#include <csignal>
#include <cstring>

#include <signal.h>
#include <unistd.h>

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

}  // namespace helisynth::detail
