#include "tools/cli_signals.h"

#include <signal.h>
#include <unistd.h>

#include "io/atomic_file.h"

namespace eg::cli {

namespace {

extern "C" void on_stop_signal(int sig) {
  io::remove_temporary_files();
  ::_exit(128 + sig);
}

extern "C" void on_crash_signal(int sig) {
  io::remove_temporary_files();
  ::signal(sig, SIG_DFL);  // SA_RESETHAND did it already; die of the signal
  ::raise(sig);
}

void install(int sig, void (*handler)(int), int flags) {
  struct sigaction old {};
  if (::sigaction(sig, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) return;  // nohup & co.
  struct sigaction sa {};
  sa.sa_handler = handler;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = flags;
  ::sigaction(sig, &sa, nullptr);
}

// Sanitizers report crashes from their own handlers: leave those in place.
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kSanitized = true;
#elif defined(__has_feature)
constexpr bool kSanitized = __has_feature(address_sanitizer);
#else
constexpr bool kSanitized = false;
#endif

}  // namespace

void install_signal_handlers() {
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) install(sig, on_stop_signal, 0);
  if (!kSanitized)
    for (int sig : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT}) install(sig, on_crash_signal, SA_RESETHAND);
}

}  // namespace eg::cli
