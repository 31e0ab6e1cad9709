#include "run/interrupt.h"

#include <atomic>

namespace impulse::cli {

namespace {
std::atomic<int> g_signal{0};
extern "C" void on_signal(int sig) { g_signal.store(sig, std::memory_order_relaxed); }
}  // namespace

void install_interrupt_handlers() {
    struct sigaction sa {};
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = 0;
    for (int sig : {SIGINT, SIGTERM}) {
        // A signal ignored on entry stays ignored (nohup, a shell's background job for SIGINT):
        // the caller asked for it, and honouring it only from some moment on would make the
        // outcome depend on when the signal came.
        struct sigaction old {};
        if (sigaction(sig, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) continue;
        sigaction(sig, &sa, nullptr);
    }
}

int interrupt_signal() { return g_signal.load(std::memory_order_relaxed); }

}  // namespace impulse::cli
