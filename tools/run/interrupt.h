// SIGINT / SIGTERM: the handler only records the signal; long-running commands poll it between
// chunks of work (at most ~0.1 s apart), finish what they are doing, write their outputs marked
// as interrupted, and exit with 128 + the signal number (130, 143).
#pragma once
#include <csignal>

namespace impulse::cli {

// Installed first thing in main for the commands that poll it (run, sweep, paper, live), so
// that a signal at any moment after start-up ends in outputs marked interrupted; again by those
// commands themselves (harmless). A signal ignored on entry is left ignored.
void install_interrupt_handlers();
// The signal that asked us to stop, or 0.
int interrupt_signal();

}  // namespace impulse::cli
