#include "paper/paper_points.h"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <thread>

#include "run/figures.h"
#include "run/scene_file.h"
#include "run/sweep.h"

namespace impulse::cli {

namespace fs = std::filesystem;

bool plan_run(PlannedRuns& runs, const std::vector<std::string>& sets, const fs::path& dir, const std::string& label,
              const std::string& what) {
    SceneSource src;
    src.sets = sets;
    SceneResult r = load_scene(src);
    if (!r.error.empty()) {
        std::cerr << "impulse: " << what << ": " << r.error << "\n";
        return false;
    }
    runs.scenes.push_back(r.scene);
    runs.dirs.push_back(dir);
    runs.labels.push_back(label);
    return true;
}

std::vector<std::size_t> runs_to_do(const PlannedRuns& runs, const std::function<bool(std::size_t, std::size_t)>& first) {
    std::vector<std::size_t> todo;
    for (std::size_t k = 0; k < runs.dirs.size(); ++k)
        if (!completed(runs.dirs[k])) todo.push_back(k);
    if (first) std::stable_sort(todo.begin(), todo.end(), first);
    return todo;
}

int jobs_used(int jobs) { return jobs > 0 ? jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency())); }

double seconds_since(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

PointRun read_point_run(const fs::path& dir) {
    PointRun r;
    r.dir = dir;
    r.summary = slurp(dir / "summary.json");
    const std::string& s = r.summary;
    r.v_f = summary_number(s, "flow_velocity");
    r.v_err = summary_number(s, "flow_velocity_error");
    r.ratio = summary_number(s, "ratio_peak_min");
    r.ratio_err = summary_number(s, "ratio_error");
    r.s_max = summary_number(s, "s_max");
    r.s_max_err = summary_number(s, "s_max_error");
    r.stationary = summary_field(s, "stationary") != "false";
    r.impulse = read_csv(dir / "impulse.csv");
    return r;
}

SeedStats finite_seed_stats(const std::vector<double>& values) {
    std::vector<double> v;
    for (double e : values)
        if (std::isfinite(e)) v.push_back(e);
    return seed_stats(v);
}

std::string plot_link(const std::string& alt, const std::string& png) {
    const std::string stem = png.substr(0, png.rfind('.'));
    return "![" + alt + "](" + png + ") ([SVG](" + stem + ".svg))";
}

bool write_figures(const Figures& figures) {
    try {
        write_plots(figures);
    } catch (const std::exception& e) {
        std::cerr << "impulse: figures: " << e.what() << "\n";
        return false;
    }
    return true;
}

}  // namespace impulse::cli
