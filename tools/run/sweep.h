// Sweeps: the grid of points of --vary lists, the plan file every shard writes (sweep.json), and
// the merge of finished points into sweep.csv. Used by `sweep`, `merge` and `paper`.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

namespace impulse {
struct SceneDef;
}

namespace impulse::cli {

struct Vary {
    std::string key;
    std::vector<std::string> values;
};

struct Point {
    std::string name;               // folder name: key=value[,key=value]
    std::vector<std::string> sets;  // key=value overrides
};

// The cartesian product of the --vary lists, in order.
std::vector<Point> points_of(const std::vector<Vary>& vary);

// At most this many points in a grid: more is refused before anything is built.
inline constexpr double kMaxSweepPoints = 1e5;

// "" when the grid can be run, else why not (one line): a value that is empty or given twice
// for one key, a key varied twice, more than kMaxSweepPoints points.
std::string check_grid(const std::vector<Vary>& vary);

// Writes DIR/sweep.json: the base scene, the --set overrides and the grid. A folder that already
// holds the plan of another sweep is refused ("" when written, else why not): its finished points
// were run with other settings and would be taken as this sweep's.
std::string write_sweep_plan(const std::filesystem::path& dir, const std::string& scene_file,
                             const std::vector<std::string>& sets, const std::vector<Vary>& vary);

// Has the run in `dir` finished (summary.json says "completed": true)?
bool completed(const std::filesystem::path& dir);

// sweep.csv from the plan and whatever points have finished. Returns the number missing, -1 when
// DIR holds no plan.
int merge(const std::filesystem::path& dir, bool quiet);

// Runs scenes[k] into dirs[k] for every k in `todo`, `jobs` points at a time (threads; each an
// independent simulate()), printing "  LABEL: done" or ": failed" unless quiet. No new point starts
// after SIGINT/SIGTERM. Returns the number of points that failed. Used by `sweep` and `paper`.
int run_points(const std::vector<SceneDef>& scenes, const std::vector<std::filesystem::path>& dirs,
               const std::vector<std::string>& labels, const std::vector<std::size_t>& todo, int jobs, bool quiet);

// The columns of sweep.csv after the varied keys (summary.json fields of each point).
extern const std::vector<std::string> kSweepColumns;

}  // namespace impulse::cli
