// SIGINT / SIGTERM: the handler only records the signal; long-running commands poll it between
// chunks of work (at most ~0.1 s apart), finish what they are doing, write their outputs marked
// as interrupted, and exit with 128 + the signal number (130, 143).
#pragma once
#include <csignal>

namespace impulse::cli {

void install_interrupt_handlers();
// The signal that asked us to stop, or 0.
int interrupt_signal();

}  // namespace impulse::cli
