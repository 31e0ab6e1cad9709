// impulse live [SCENE.toml] [--set KEY=VALUE]... [--out DIR] [--quiet]
// An interactive session on a running simulation, one command per line from the prompt or a
// pipe: run N collisions, set a parameter on the running system (the engine re-predicts every
// event: Engine::steer), print statistics, write a frame or a plot, save and load a checkpoint.
// While it runs, DIR/live.png is rewritten (atomically, at most 10 times a second) so any image
// viewer that reloads shows the flow. Statistics restart at every change of a parameter, so they
// always describe one set of parameters.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include "live/live_session.h"
#include "live/live_server.h"
#include "live/prompt.h"
#include "canvas.h"
#include "check.h"
#include "checkpoint.h"
#include "cli/commands.h"
#include "disk_renderer.h"
#include "engine.h"
#include "run/figures.h"
#include "gl_context.h"
#include "run/interrupt.h"
#include "observe/flow.h"
#include "observe/measurements.h"
#include "run/output.h"
#include "run/results_io.h"
#include "run/scene_file.h"
#include "scene_keys.h"

namespace impulse::cli {

namespace {

struct LiveArgs {
    SceneSource src;
    std::string out = "live";
    bool quiet = false;
    std::string serve;
    bool no_history = false;
    std::string events, seed;  // as text, read by the scene's parser as run's are
};

// The session on the scene, once everything that can refuse it is checked (before the folder
// is created, which is last). Empty, with `code` set, when it is refused.
std::unique_ptr<LiveSession> open_session(const LiveArgs& a, bool serving, int& code) {
    SceneResult res = load_scene(a.src);
    if (!res.error.empty()) {
        std::cerr << "impulse: " << res.error << "\n";
        code = 2;
        return nullptr;
    }
    res.scene.run.discard = 0;
    if (serving) {
        std::string host;
        int port = 0;
        if (auto err = parse_serve_address(a.serve, host, port); !err.empty()) {
            std::cerr << "impulse: " << err << "\n";
            code = 2;
            return nullptr;
        }
    }
    std::unique_ptr<LiveSession> session;
    try {
        session = std::make_unique<LiveSession>(res.scene, a.out);
    } catch (const ValidationFailure& f) {
        std::cerr << "impulse: " << f.error.message() << "\n";
        code = 2;
        return nullptr;
    } catch (const std::exception& e) {
        std::cerr << "impulse: " << e.what() << "\n";
        code = 1;
        return nullptr;
    }
    if (auto err = make_output_dir(a.out); !err.empty()) {
        std::cerr << "impulse: " << err << "\n";
        code = 2;
        return nullptr;
    }
    return session;
}

// On a terminal: libedit, and Ctrl-C stops a run or drops the line instead of ending the
// session; it completes the commands and the steerable keys.
std::unique_ptr<LinePrompt> terminal_prompt(const LiveArgs& a, LiveSession& session) {
    install_prompt_sigint();
    std::vector<std::string> keys;
    for (const SceneKey& k : scene_keys())
        if (std::find(kSteerableKeys.begin(), kSteerableKeys.end(), k.name) != kSteerableKeys.end())
            keys.push_back(k.name);
    auto prompt = std::make_unique<LinePrompt>(a.quiet ? "" : "impulse> ", kLiveCommands, keys,
                                               a.no_history ? "" : default_history_file());
    session.show_progress(!a.quiet && isatty(STDERR_FILENO));
    return prompt;
}

// The next command line: from the prompt, or from a pipe with std::getline, exactly as scripts
// have always been read. False at the end of input.
bool next_line(LinePrompt* prompt, std::string& line) {
    if (!prompt) return static_cast<bool>(std::getline(std::cin, line));
    while (true) {
        std::cout << std::flush;
        const PromptRead r = prompt->read();
        if (r.kind == PromptRead::Interrupted) {  // as a shell: the line is dropped
            std::cout << "^C\n";
            continue;
        }
        if (r.kind == PromptRead::End) {
            std::cout << "\n";  // the shell's prompt on a line of its own
            return false;
        }
        line = r.text;
        return true;
    }
}

// Runs the commands until the end of input, `quit` or a signal on a terminal. The exit code: 1
// when the system itself failed; from a pipe, a script with a bad line fails (exit 2) after
// running the rest.
int command_loop(LiveSession& session, LinePrompt* prompt, bool tty) {
    int bad = 0, line_no = 0;
    std::string line;
    while (next_line(prompt, line)) {
        ++line_no;
        try {
            std::string reply;
            const bool go_on = session.execute(line, reply);
            std::cout << reply;
            if (!go_on) break;
        } catch (const InvariantError& e) {  // StallError included: the system itself failed
            std::cerr << "impulse: " << e.what() << "\n";
            return 1;
        } catch (const std::exception& e) {
            ++bad;
            std::cerr << "impulse: " << (tty ? "" : "line " + std::to_string(line_no) + ": ") << e.what() << "\n";
        }
        std::cout << std::flush;
        if (prompt && interrupt_signal()) break;  // SIGTERM on a terminal: the session ends
    }
    return (!tty && bad > 0) ? 2 : 0;
}

int live_command(const LiveArgs& a, bool serving) {
    int code = 0;
    std::unique_ptr<LiveSession> session = open_session(a, serving, code);
    if (!session) return code;
    if (serving) {
        install_interrupt_handlers();
        return serve_live(*session, a.serve, a.out, a.quiet);
    }
    const bool tty = isatty(STDIN_FILENO);
    if (tty && !a.quiet)
        std::cout << "impulse live: " << (fs::path(a.out) / "live.png").string()
                  << " follows the simulation; type help for the commands\n";
    install_interrupt_handlers();
    std::unique_ptr<LinePrompt> prompt;
    if (tty) prompt = terminal_prompt(a, *session);
    return command_loop(*session, prompt.get(), tty);
}

}  // namespace

void add_live_command(CLI::App& app, int& exit_code) {
    auto a = std::make_shared<LiveArgs>();
    CLI::App* live = app.add_subcommand(
        "live", "Interactive session: steer a running simulation from a prompt or a pipe (try: help)");
    live->add_option("scene", a->src.file, "scene file (TOML); default: the paper's hopper");
    live->add_option("--set", a->src.sets, "override a scene key (repeatable)")->type_name("KEY=VALUE");
    CLI::Option* events = live->add_option("--events", a->events, "run.events of the scene (default 2e6)");
    CLI::Option* seed = live->add_option("--seed", a->seed, "random seed (run.seed; default 1)");
    live->add_option("--out", a->out, "folder for live.png (default live)");
    live->add_flag("--quiet,-q", a->quiet, "no prompt, banner or progress");
    live->add_flag("--no-history", a->no_history,
                   "on a terminal, keep no history file (default: $IMPULSE_HISTORY, else "
                   "$XDG_STATE_HOME/impulse/history or ~/.local/state/impulse/history)");
    CLI::Option* serve = live->add_option("--serve", a->serve,
                    "serve the browser view on HOST:PORT instead of reading commands (default 127.0.0.1:8765; "
                    "a public address only if you name one)")
        ->expected(0, 1)
        ->type_name("[HOST:PORT]");
    live->footer(kHelp);
    live->callback([a, serve, events, seed, &exit_code] {
        // As `run` does: after the --set list, so that the shorthand wins.
        if (events->count()) a->src.sets.push_back("run.events=" + a->events);
        if (seed->count()) a->src.sets.push_back("run.seed=" + a->seed);
        exit_code = live_command(*a, serve->count() > 0);
    });
}

}  // namespace impulse::cli
