// Subcommands of the `impulse` executable, one file each. Each registers itself on the app and
// sets `exit_code` when it runs.
#pragma once
#include <CLI/CLI.hpp>
#include <filesystem>
#include <string>
#include <vector>

namespace impulse::cli {

void add_run_command(CLI::App& app, int& exit_code);
void add_bench_command(CLI::App& app, int& exit_code);
void add_model_command(CLI::App& app, int& exit_code);
void add_sweep_command(CLI::App& app, int& exit_code);
void add_diff_command(CLI::App& app, int& exit_code);
void add_paper_command(CLI::App& app, int& exit_code);
void add_live_command(CLI::App& app, int& exit_code);

// impulse bench render (cmd_bench_render.cpp), dispatched by `bench`.
int bench_render(const std::filesystem::path& out, int repeats, bool quick);
int bench_accuracy(const std::filesystem::path& out, int repeats, bool quick);  // cmd_bench_accuracy.cpp
int bench_memory(const std::filesystem::path& out, bool quick);  // cmd_bench_memory.cpp

// impulse bench convergence and errors (cmd_bench_convergence.cpp).
struct StatBenchOptions {
    std::filesystem::path out = "bench";
    bool quick = false;
    int jobs = 0;                  // threads; 0: the hardware threads
    int seeds = 0;                 // 0: the part's default (convergence 4, errors 16; --quick 2 and 4)
    std::vector<double> openings;  // empty: the part's default
    std::vector<std::string> remedies;  // convergence: "tc:1e-6", "cutoff:1e-3", "none"; empty: all
    std::int64_t events = 0;            // errors: collisions in all per run; 0: the scene's
};
int bench_convergence(const StatBenchOptions& options);
int bench_errors(const StatBenchOptions& options);

// impulse paper --study NAME (cmd_paper_study.cpp): the studies by name, and one run.
const std::vector<std::string>& paper_studies();
int paper_study_command(const std::string& study, const std::filesystem::path& out, bool quick, int jobs, bool quiet);
// impulse paper --study choices (cmd_paper_choices.cpp): modelling choices side by side.
int paper_choices_command(const std::filesystem::path& out, bool quick, int jobs, bool quiet);

// The scene keys with unit, default and help, for --help footers and README.
std::string scene_keys_help();

}  // namespace impulse::cli
