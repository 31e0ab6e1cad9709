// Subcommands of the `impulse` executable, one file each. Each registers itself on the app and
// sets `exit_code` when it runs.
#pragma once
#include <CLI/CLI.hpp>

namespace impulse::cli {

void add_run_command(CLI::App& app, int& exit_code);
void add_bench_command(CLI::App& app, int& exit_code);
void add_model_command(CLI::App& app, int& exit_code);
void add_sweep_command(CLI::App& app, int& exit_code);
void add_diff_command(CLI::App& app, int& exit_code);

// The scene keys with unit, default and help, for --help footers and README.
std::string scene_keys_help();

}  // namespace impulse::cli
