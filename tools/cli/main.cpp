// impulse: event-driven simulation of dense granular flow through a 2D hopper.
// Exit codes: 0 success, 1 runtime failure, 2 bad usage or bad scene .
#include <algorithm>
#include <csignal>
#include <cstring>
#include <iostream>

#include "cli/commands.h"
#include "scene_keys.h"
#include "run/interrupt.h"
#include "run/provenance.h"

#ifndef IMPULSE_VERSION
#define IMPULSE_VERSION "dev"
#endif

int main(int argc, char** argv) {
    // Once, as given: summary.json and scene.resolved.toml say which command made them.
    impulse::cli::record_invocation(argc, argv, IMPULSE_VERSION);
    // Before anything else (parsing, the scene, the GL context): the long-running commands end
    // in outputs marked interrupted whenever SIGINT or SIGTERM comes.
    if (argc > 1)
        for (const char* c : {"run", "sweep", "paper", "live"})
            if (std::strcmp(argv[1], c) == 0) impulse::cli::install_interrupt_handlers();
    // A file size limit (ulimit -f) makes a write fail with EFBIG, reported like a full disk,
    // instead of killing the process before it can write its summary.
    std::signal(SIGXFSZ, SIG_IGN);
    CLI::App app{
        "impulse: exact event-driven simulation of inelastic hard disks flowing through a 2D "
        "hopper (Ferguson, Fisher & Chakraborty, EPL 66, 277 (2004)). Units: disk diameter = "
        "mass = g = 1."};
    app.set_version_flag("--version", std::string("impulse ") + IMPULSE_VERSION);
    app.require_subcommand(1);
    int exit_code = 0;
    impulse::cli::add_run_command(app, exit_code);
    impulse::cli::add_bench_command(app, exit_code);
    impulse::cli::add_sweep_command(app, exit_code);
    impulse::cli::add_model_command(app, exit_code);
    impulse::cli::add_diff_command(app, exit_code);
    impulse::cli::add_paper_command(app, exit_code);
    impulse::cli::add_live_command(app, exit_code);
    // A first word that names no command: CLI11 would only say "A subcommand is required",
    // without naming the word, so answer it here, with the nearest command when one is close.
    const auto subs = app.get_subcommands({});
    if (argc > 1 && argv[1][0] != '-' &&
        std::none_of(subs.begin(), subs.end(), [&](const CLI::App* s) { return s->check_name(argv[1]); })) {
        std::string best;
        std::size_t best_d = std::max<std::size_t>(2, std::strlen(argv[1]) / 3) + 1;
        for (const CLI::App* sub : subs)
            if (std::size_t d = impulse::edit_distance(argv[1], sub->get_name()); d < best_d) best_d = d, best = sub->get_name();
        std::cerr << "impulse: " << argv[1] << ": unknown command"
                  << (best.empty() ? "" : "; did you mean " + best + "?") << " (see impulse --help)\n";
        return 2;
    }
    // An option before any command (impulse --bogus): CLI11 again says only that a command is
    // required. --help and --version are the only options that stand alone.
    if (argc > 1 && argv[1][0] == '-' && std::strcmp(argv[1], "--help") != 0 && std::strcmp(argv[1], "-h") != 0 &&
        std::strcmp(argv[1], "--version") != 0) {
        std::cerr << "impulse: " << std::string(argv[1]).substr(0, 100) << ": not an option here; options come after a command (see impulse --help)\n";
        return 2;
    }
    if (argc > 2 && std::strcmp(argv[1], "--version") == 0) {
        std::cerr << "impulse: --version takes nothing after it\n";
        return 2;
    }
    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        std::cerr << "impulse: " << e.what() << " (see impulse --help)\n";
        return 2;
    } catch (const std::exception& e) {
        std::cerr << "impulse: " << e.what() << "\n";
        return 1;
    }
    return exit_code;
}
