#include "live/prompt.h"

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <system_error>

// libedit's readline.h uses FILE without including <stdio.h> itself.
#include <editline/readline.h>

#include "run/interrupt.h"

#include <poll.h>

namespace impulse::cli {

namespace {

std::atomic<int> g_sigint{0};
extern "C" void on_sigint(int) { g_sigint.store(1, std::memory_order_relaxed); }

// What the completion callbacks (plain C functions) complete from: the one LinePrompt alive.
const std::vector<std::string>* g_commands = nullptr;
const std::vector<std::string>* g_keys = nullptr;
const std::vector<std::string>* g_candidates = nullptr;

// The generator rl_completion_matches calls with state 0, 1, 2 ... until it returns NULL; each
// match is malloc'ed because libedit frees it.
extern "C" char* next_candidate(const char* text, int state) {
    static std::size_t i = 0;
    if (state == 0) i = 0;
    const std::size_t len = std::strlen(text);
    while (g_candidates && i < g_candidates->size()) {
        const std::string& c = (*g_candidates)[i++];
        if (c.compare(0, len, text) == 0) return strdup(c.c_str());
    }
    return nullptr;
}

extern "C" char** complete(const char* text, int start, int /*end*/) {
    // The words before the one being completed decide what it can be.
    std::istringstream before(std::string(rl_line_buffer, rl_line_buffer + start));
    std::vector<std::string> words;
    for (std::string w; before >> w;) words.push_back(w);
    if (!words.empty() && (words[0] == "save" || words[0] == "load" || words[0] == "frame" || words[0] == "plot")) {
        rl_attempted_completion_over = 0;
        return nullptr;  // libedit's own completion: file names
    }
    rl_attempted_completion_over = 1;  // no file names where a command or a key belongs
    if (words.empty()) g_candidates = g_commands;
    else if (words.size() == 1 && words[0] == "set") g_candidates = g_keys;
    else return nullptr;
    return rl_completion_matches(text, next_candidate);
}

// libedit reads through this: Ctrl-C or SIGTERM end the line being edited, and readline() then
// returns NULL, which read() tells apart from Ctrl-D by the flags. The flags are looked at before
// every wait for a key and at least every 100 ms while waiting: a signal that comes while
// libedit is busy between two reads (redrawing the line, under load) interrupts no read(), and
// would otherwise wait for the next key.
bool g_read_interrupted = false;
extern "C" int prompt_getc(FILE* in) {
    const int fd = fileno(in);
    for (;;) {
        if (g_sigint.load(std::memory_order_relaxed) || interrupt_signal()) {
            g_read_interrupted = true;
            return EOF;
        }
        pollfd p{fd, POLLIN, 0};
        const int ready = ::poll(&p, 1, 100);
        if (ready == 0 || (ready < 0 && errno == EINTR)) continue;  // look at the flags again
        if (ready < 0) return EOF;
        unsigned char c = 0;
        const ssize_t r = ::read(fd, &c, 1);
        if (r == 1) return c;
        if (r < 0 && errno == EINTR) continue;
        return EOF;
    }
}

}  // namespace

void install_prompt_sigint() {
    struct sigaction old {};
    if (sigaction(SIGINT, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) return;
    struct sigaction sa {};
    sa.sa_handler = on_sigint;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = 0;
    sigaction(SIGINT, &sa, nullptr);
}
bool prompt_sigint() { return g_sigint.load(std::memory_order_relaxed) != 0; }
void clear_prompt_sigint() { g_sigint.store(0, std::memory_order_relaxed); }

std::string default_history_file() {
    if (const char* h = std::getenv("IMPULSE_HISTORY")) return h;
    namespace fs = std::filesystem;
    if (const char* x = std::getenv("XDG_STATE_HOME"); x && *x) return (fs::path(x) / "impulse" / "history").string();
    if (const char* home = std::getenv("HOME"); home && *home)
        return (fs::path(home) / ".local" / "state" / "impulse" / "history").string();
    return "";
}

LinePrompt::LinePrompt(std::string prompt, std::vector<std::string> commands, std::vector<std::string> keys,
                       std::string history_file)
    : prompt_(std::move(prompt)), history_file_(std::move(history_file)) {
    static std::vector<std::string> cmds, ks;  // outlive the callbacks
    cmds = std::move(commands);
    ks = std::move(keys);
    g_commands = &cmds;
    g_keys = &ks;
    // Before the first readline(), which initialises libedit from these: our own read (so a
    // signal ends the line), no libedit signal handlers (they would re-send the signal to the
    // whole process group), our completion.
    rl_getc_function = prompt_getc;
    rl_catch_signals = 0;
    rl_attempted_completion_function = complete;
    rl_initialize();
    using_history();
    stifle_history(1000);
    if (!history_file_.empty()) read_history(history_file_.c_str());  // missing or unreadable: none
}

LinePrompt::~LinePrompt() {
    if (history_file_.empty()) return;
    std::error_code ec;
    std::filesystem::create_directories(std::filesystem::path(history_file_).parent_path(), ec);
    write_history(history_file_.c_str());  // unwritable: the history is simply not kept
}

PromptRead LinePrompt::read() {
    if (interrupt_signal()) return {};  // SIGTERM came during the last command
    g_read_interrupted = false;
    clear_prompt_sigint();
    char* line = readline(prompt_.c_str());
    PromptRead r;
    if (line) {
        r.kind = PromptRead::Line;
        r.text = line;
        std::free(line);
        if (r.text.find_first_not_of(" \t") != std::string::npos) add_history(r.text.c_str());
    } else if (g_read_interrupted && prompt_sigint() && !interrupt_signal()) {
        r.kind = PromptRead::Interrupted;
    }
    clear_prompt_sigint();
    return r;
}

}  // namespace impulse::cli
