#include "core/stop.hpp"

#include <signal.h>
#include <unistd.h>

#include <atomic>

namespace fgs::core {

namespace {
std::atomic<int> g_signal{0};
std::atomic<bool> g_quiet{false};
static_assert(std::atomic<int>::is_always_lock_free, "the flag is set from a signal handler");

void on_signal(int sig) {
  if (g_signal.exchange(sig) != 0) {
    // Second signal: leave now, the way the signal would have without a handler.
    ::signal(sig, SIG_DFL);
    ::raise(sig);
    return;
  }
  if (g_quiet.load()) return;
  static const char note[] =
      "\nfgscaffold: stopping at the next clean point (send the signal again to stop at once)\n";
  [[maybe_unused]] const ssize_t n = ::write(2, note, sizeof note - 1);
}
}  // namespace

void install_stop_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;  // a read or write in progress goes on; the loop checks the flag
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

void quiet_stop_note() { g_quiet.store(true); }

int stop_signal() { return g_signal.load(); }
void request_stop(int signal) { g_signal.store(signal); }
void clear_stop() { g_signal.store(0); }

}  // namespace fgs::core
