#include "interrupt.h"

#include <atomic>
#include <csignal>

namespace psfm::cli {
namespace {

std::atomic<bool> g_requested{false};
struct sigaction g_previous;

void OnInterrupt(int) {
  if (g_requested.load()) {
    // The second Ctrl-C: the default action, now.
    std::signal(SIGINT, SIG_DFL);
    std::raise(SIGINT);
    return;
  }
  g_requested.store(true);
}

}  // namespace

InterruptGuard::InterruptGuard() {
  g_requested.store(false);
  struct sigaction action {};
  action.sa_handler = OnInterrupt;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, &g_previous);
}

InterruptGuard::~InterruptGuard() { sigaction(SIGINT, &g_previous, nullptr); }

bool InterruptGuard::requested() const { return g_requested.load(); }

}  // namespace psfm::cli
