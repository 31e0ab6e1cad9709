// What the paper's commands share (`paper` and its studies): the points as scenes and folders,
// running what is not finished yet, reading a finished point back, and writing the figures.
#pragma once
#include <chrono>
#include <filesystem>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "plot.h"
#include "bench/bench_measure.h"
#include "run/results_io.h"
#include "scene.h"

namespace impulse::cli {

// The runs of one command: scene k runs into dirs[k], reported as labels[k].
struct PlannedRuns {
    std::vector<SceneDef> scenes;
    std::vector<std::filesystem::path> dirs;
    std::vector<std::string> labels;
};

// Loads the embedded scene with `sets` and appends it. On a bad set prints
// "impulse: WHAT: error" and returns false.
bool plan_run(PlannedRuns& runs, const std::vector<std::string>& sets, const std::filesystem::path& dir,
              const std::string& label, const std::string& what);

// The indices of the runs not finished yet, stably sorted by `first` when given.
std::vector<std::size_t> runs_to_do(const PlannedRuns& runs,
                                    const std::function<bool(std::size_t, std::size_t)>& first = {});

// The points run at once: `jobs`, or the number of cores when 0.
int jobs_used(int jobs);
double seconds_since(std::chrono::steady_clock::time_point start);

// What every command reads back from a finished point folder: summary.json (kept whole for
// fields only one command uses), the numbers all of them use, and impulse.csv.
struct PointRun {
    std::filesystem::path dir;
    std::string summary;
    double v_f = 0, v_err = 0, ratio = 0, ratio_err = 0, s_max = 0, s_max_err = 0;
    bool stationary = true;
    Columns impulse;
};
PointRun read_point_run(const std::filesystem::path& dir);

// Seed statistics over the runs that reported a value (the NaNs of those that did not are left out).
SeedStats finite_seed_stats(const std::vector<double>& values);

// A plot's Markdown image link with a link to its vector twin: "![alt](NAME.png) ([SVG](NAME.svg))"
// (write_plots writes both).
std::string plot_link(const std::string& alt, const std::string& png);

// Renders the figures; on failure prints "impulse: figures: why" and returns false.
using Figures = std::vector<std::pair<render::PlotSpec, std::filesystem::path>>;
bool write_figures(const Figures& figures);

}  // namespace impulse::cli
