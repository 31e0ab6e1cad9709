// impulse sweep [SCENE.toml] --vary KEY=V1,V2,... [--vary ...] [--set KEY=VALUE]... [--jobs J]
//               [--shard I/N] [--out DIR] [--quiet]
// impulse merge DIR
// A sweep runs one self-contained `run` folder per point of the cartesian product of the
// --vary lists, J points at a time on local cores (threads; each point is an independent engine).
// A point whose summary.json says "completed": true is not run again, so an interrupted sweep
// resumes where it stopped. --shard I/N runs only the points with index % N == I (0-based), so a
// scheduler's job array (Slurm, GNU parallel) can spread one sweep over many machines; every
// shard writes the same plan (sweep.json) and `impulse merge DIR` combines the finished points
// into sweep.csv. An unsharded sweep merges by itself at the end.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <regex>
#include <sstream>

#include "cli/commands.h"
#include "run/interrupt.h"
#include "run/output.h"
#include "run/scene_file.h"
#include "scene_keys.h"
#include "run/simulate.h"
#include "run/sweep.h"

namespace impulse::cli {

namespace {

namespace fs = std::filesystem;

struct SweepArgs {
    SceneSource src;
    std::vector<std::string> vary;
    int jobs = 0;
    std::string shard;
    std::string out = "sweep";
    bool quiet = false;
    std::string events, seed;  // as text, read by the scene's parser as run's are
};

int sweep_command(const SweepArgs& a) {
    // Parse --vary and --shard; check every point's scene before anything is written.
    std::vector<Vary> vary;
    for (const auto& v : a.vary) {
        const auto eq = v.find('=');
        if (eq == std::string::npos || eq == 0 || eq + 1 == v.size()) {
            std::cerr << "impulse: --vary " << v << ": expected KEY=V1,V2,...\n";
            return 2;
        }
        Vary x{v.substr(0, eq), {}};
        std::stringstream ss(v.substr(eq + 1));
        for (std::string item; std::getline(ss, item, ',');) x.values.push_back(item);
        if (v.back() == ',') x.values.emplace_back();  // "k=8," ends in an empty value: refused below
        if (!find_scene_key(x.key)) {
            std::cerr << "impulse: --vary " << x.key << ": " << unknown_key_reason(x.key) << "\n";
            return 2;
        }
        vary.push_back(x);
    }
    if (vary.empty()) {
        std::cerr << "impulse: sweep needs at least one --vary KEY=V1,V2,...\n";
        return 2;
    }
    if (const std::string bad = check_grid(vary); !bad.empty()) {
        std::cerr << "impulse: --vary: " << bad << "\n";
        return 2;
    }
    int shard = 0, shards = 1;
    if (!a.shard.empty()) {
        std::smatch m;
        // At most 9 digits each, so that stoi cannot overflow.
        if (!std::regex_match(a.shard, m, std::regex("([0-9]{1,9})/([0-9]{1,9})")) ||
            (shards = std::stoi(m[2])) < 1 || (shard = std::stoi(m[1])) >= shards) {
            std::cerr << "impulse: --shard " << a.shard << ": expected I/N with 0 <= I < N\n";
            return 2;
        }
    }
    const auto points = points_of(vary);
    std::vector<SceneDef> scenes;
    std::string note;  // printed once the folder and its plan are accepted: a refusal is one line
    for (const auto& p : points) {
        SceneSource src = a.src;
        src.sets.insert(src.sets.end(), p.sets.begin(), p.sets.end());
        SceneResult r = load_scene(src);
        if (!r.error.empty()) {
            std::cerr << "impulse: point " << p.name << ": " << r.error << "\n";
            return 2;
        }
        // Once, not per point: the points share the run length unless run.events is varied.
        if (scenes.empty() && !a.quiet) note = r.note;
        scenes.push_back(r.scene);
    }
    const fs::path out = a.out;
    if (auto err = make_output_dir(out); !err.empty()) {
        std::cerr << "impulse: " << err << "\n";
        return 2;
    }
    if (auto err = write_sweep_plan(out, a.src.file, a.src.sets, vary); !err.empty()) {
        std::cerr << "impulse: " << err << "\n";
        return 2;
    }
    if (!note.empty()) std::cerr << "impulse: " << note << "\n";

    std::vector<std::size_t> todo;
    int skipped = 0;
    for (std::size_t k = 0; k < points.size(); ++k) {
        if (static_cast<int>(k % static_cast<std::size_t>(shards)) != shard) continue;
        if (completed(out / points[k].name)) {
            ++skipped;
            continue;
        }
        todo.push_back(k);
    }
    if (!a.quiet)
        std::cout << "impulse: sweep of " << points.size() << (points.size() == 1 ? " point" : " points")
                  << (shards > 1 ? " (shard " + a.shard + ")" : "") << ": " << todo.size()
                  << " to run, " << skipped << " already done\n";
    std::vector<fs::path> dirs;
    std::vector<std::string> labels;
    for (const auto& p : points) {
        dirs.push_back(out / p.name);
        labels.push_back(p.name);
    }
    const int failed = run_points(scenes, dirs, labels, todo, a.jobs, a.quiet);
    if (int sig = interrupt_signal()) return 128 + sig;
    if (shards == 1) merge(out, a.quiet);
    return failed ? 1 : 0;
}

}  // namespace

void add_sweep_command(CLI::App& app, int& exit_code) {
    auto a = std::make_shared<SweepArgs>();
    CLI::App* s = app.add_subcommand("sweep", "Run a scene over a grid of values of scene keys");
    s->add_option("scene", a->src.file, "scene file (TOML); default: the paper's hopper");
    s->add_option("--vary", a->vary, "a key and its values, e.g. --vary hopper.opening=4,6,8 (repeatable: grid)")
        ->required()
        ->type_name("KEY=V1,V2,...");
    s->add_option("--set", a->src.sets, "override a scene key for every point (repeatable)")
        ->type_name("KEY=VALUE");
    CLI::Option* events = s->add_option("--events", a->events, "collisions per point, discarded ones included (run.events; default 2e6)");
    CLI::Option* seed = s->add_option("--seed", a->seed, "random seed of every point (run.seed; default 1)");
    s->add_option("--jobs,-j", a->jobs, "points run at once (default: the number of cores)")
        ->check(CLI::Range(1, 1024));
    s->add_option("--shard", a->shard, "run only the I-th of N parts (0-based), e.g. 0/4");
    s->add_option("--out", a->out, "sweep folder (default sweep)");
    s->add_flag("--quiet,-q", a->quiet, "print nothing but errors");
    s->callback([a, events, seed, &exit_code] {
        // As `run` does: after the --set list, so that the shorthand wins.
        if (events->count()) a->src.sets.push_back("run.events=" + a->events);
        if (seed->count()) a->src.sets.push_back("run.seed=" + a->seed);
        exit_code = sweep_command(*a);
    });

    auto dir = std::make_shared<std::string>();
    CLI::App* m = app.add_subcommand("merge", "Combine the finished points of a sweep into sweep.csv");
    m->add_option("dir", *dir, "the sweep folder")->required();
    m->callback([dir, &exit_code] {
        const int missing = merge(*dir, false);
        exit_code = missing < 0 ? 2 : 0;
    });
}

}  // namespace impulse::cli
