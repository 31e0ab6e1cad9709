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
#include <atomic>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <regex>
#include <sstream>
#include <thread>

#include "commands.h"
#include "interrupt.h"
#include "output.h"
#include "scene_file.h"
#include "scene_keys.h"
#include "simulate.h"

namespace impulse::cli {

namespace {

namespace fs = std::filesystem;

struct Vary {
    std::string key;
    std::vector<std::string> values;
};

struct Point {
    std::string name;               // folder name: key=value[,key=value]
    std::vector<std::string> sets;  // key=value overrides
};

std::vector<Point> points_of(const std::vector<Vary>& vary) {
    std::vector<Point> pts{{"", {}}};
    for (const auto& v : vary) {
        std::vector<Point> next;
        for (const auto& p : pts)
            for (const auto& value : v.values) {
                Point q = p;
                q.name += (q.name.empty() ? "" : ",") + v.key + "=" + value;
                q.sets.push_back(v.key + "=" + value);
                next.push_back(q);
            }
        pts = next;
    }
    return pts;
}

std::string slurp(const fs::path& p) {
    std::ifstream in(p);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

// A top-level scalar of summary.json as text ("" if absent).
std::string summary_field(const std::string& json, const std::string& key) {
    std::smatch m;
    if (std::regex_search(json, m, std::regex("\n  \"" + key + "\": ([^,\n]*)"))) return m[1];
    return "";
}

bool completed(const fs::path& dir) {
    return summary_field(slurp(dir / "summary.json"), "completed") == "true";
}

const std::vector<std::string> kColumns = {
    "flow_velocity", "flow_velocity_error", "discharge_rate", "mean_impulse", "ratio_peak_min",
    "ratio_error",   "s_max",               "s_max_error",    "frequent_fraction",
    "cluster_aspect", "regularised_fraction", "events",        "events_per_second"};

// sweep.csv from the plan and whatever points have finished. Returns the number missing.
int merge(const fs::path& dir, bool quiet) {
    const std::string plan = slurp(dir / "sweep.json");
    if (plan.empty()) {
        std::cerr << "impulse: " << (dir / "sweep.json").string() << ": no sweep plan here\n";
        return -1;
    }
    std::vector<Vary> vary;
    const std::regex vre("\\{\"key\": \"([^\"]+)\", \"values\": \\[([^\\]]*)\\]\\}");
    for (std::sregex_iterator it(plan.begin(), plan.end(), vre), end; it != end; ++it) {
        Vary v{(*it)[1], {}};
        const std::string list = (*it)[2];
        const std::regex sre("\"([^\"]*)\"");
        for (std::sregex_iterator s(list.begin(), list.end(), sre); s != end; ++s) v.values.push_back((*s)[1]);
        vary.push_back(v);
    }
    std::string csv;
    for (const auto& v : vary) csv += v.key + ",";
    for (std::size_t k = 0; k < kColumns.size(); ++k) csv += kColumns[k] + (k + 1 < kColumns.size() ? "," : "\n");
    int missing = 0;
    for (const auto& p : points_of(vary)) {
        const fs::path d = dir / p.name;
        if (!completed(d)) {
            ++missing;
            continue;
        }
        const std::string s = slurp(d / "summary.json");
        for (const auto& set : p.sets) csv += set.substr(set.find('=') + 1) + ",";
        for (std::size_t k = 0; k < kColumns.size(); ++k)
            csv += summary_field(s, kColumns[k]) + (k + 1 < kColumns.size() ? "," : "\n");
    }
    write_file_atomic(dir / "sweep.csv", csv);
    if (!quiet)
        std::cout << "impulse: wrote " << (dir / "sweep.csv").string()
                  << (missing ? " (" + std::to_string(missing) + " points not finished yet)" : "")
                  << "\n";
    return missing;
}

struct SweepArgs {
    SceneSource src;
    std::vector<std::string> vary;
    int jobs = 0;
    std::string shard;
    std::string out = "sweep";
    bool quiet = false;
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
        for (std::string item; std::getline(ss, item, ',');)
            if (!item.empty()) x.values.push_back(item);
        if (!find_scene_key(x.key)) {
            std::cerr << "impulse: --vary " << x.key << ": unknown key\n";
            return 2;
        }
        vary.push_back(x);
    }
    if (vary.empty()) {
        std::cerr << "impulse: sweep needs at least one --vary KEY=V1,V2,...\n";
        return 2;
    }
    int shard = 0, shards = 1;
    if (!a.shard.empty()) {
        std::smatch m;
        if (!std::regex_match(a.shard, m, std::regex("([0-9]+)/([0-9]+)")) ||
            (shards = std::stoi(m[2])) < 1 || (shard = std::stoi(m[1])) >= shards) {
            std::cerr << "impulse: --shard " << a.shard << ": expected I/N with 0 <= I < N\n";
            return 2;
        }
    }
    const auto points = points_of(vary);
    std::vector<SceneDef> scenes;
    for (const auto& p : points) {
        SceneSource src = a.src;
        src.sets.insert(src.sets.end(), p.sets.begin(), p.sets.end());
        SceneResult r = load_scene(src);
        if (!r.error.empty()) {
            std::cerr << "impulse: point " << p.name << ": " << r.error << "\n";
            return 2;
        }
        scenes.push_back(r.scene);
    }
    const fs::path out = a.out;
    if (auto err = make_output_dir(out); !err.empty()) {
        std::cerr << "impulse: " << err << "\n";
        return 2;
    }
    Json plan;
    {
        std::string v = "[";
        for (std::size_t k = 0; k < vary.size(); ++k) {
            v += (k ? ", " : "") + std::string("{\"key\": ") + json_quote(vary[k].key) + ", \"values\": [";
            for (std::size_t i = 0; i < vary[k].values.size(); ++i)
                v += (i ? ", " : "") + json_quote(vary[k].values[i]);
            v += "]}";
        }
        v += "]";
        std::string base = a.src.file.empty() ? "(embedded default)" : a.src.file;
        std::string text = "{\n  \"scene\": " + json_quote(base) + ",\n  \"set\": [";
        for (std::size_t k = 0; k < a.src.sets.size(); ++k) text += (k ? ", " : "") + json_quote(a.src.sets[k]);
        text += "],\n  \"vary\": " + v + ",\n  \"points\": " + std::to_string(points.size()) + "\n}\n";
        write_file_atomic(out / "sweep.json", text);
    }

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
        std::cout << "impulse: sweep of " << points.size() << " points"
                  << (shards > 1 ? " (shard " + a.shard + ")" : "") << ": " << todo.size()
                  << " to run, " << skipped << " already done\n";
    install_interrupt_handlers();
    const int jobs = a.jobs > 0 ? a.jobs : std::max(1u, std::thread::hardware_concurrency());
    std::atomic<std::size_t> next{0};
    std::atomic<int> failed{0};
    std::mutex print;
    auto worker = [&] {
        for (std::size_t n; (n = next++) < todo.size() && !interrupt_signal();) {
            const std::size_t k = todo[n];
            SimulateOptions opt;
            opt.out = out / points[k].name;
            const int rc = simulate(scenes[k], opt);
            std::lock_guard<std::mutex> lock(print);
            if (rc != 0) ++failed;
            if (!a.quiet) std::cout << "  " << points[k].name << (rc == 0 ? ": done" : ": failed") << std::endl;
        }
    };
    std::vector<std::thread> pool;
    for (int j = 0; j < std::min<int>(jobs, static_cast<int>(todo.size())); ++j) pool.emplace_back(worker);
    for (auto& t : pool) t.join();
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
    s->add_option("--jobs,-j", a->jobs, "points run at once (default: the number of cores)")
        ->check(CLI::Range(1, 1024));
    s->add_option("--shard", a->shard, "run only the I-th of N parts (0-based), e.g. 0/4");
    s->add_option("--out", a->out, "sweep folder (default sweep)");
    s->add_flag("--quiet,-q", a->quiet, "print nothing but errors");
    s->callback([a, &exit_code] { exit_code = sweep_command(*a); });

    auto dir = std::make_shared<std::string>();
    CLI::App* m = app.add_subcommand("merge", "Combine the finished points of a sweep into sweep.csv");
    m->add_option("dir", *dir, "the sweep folder")->required();
    m->callback([dir, &exit_code] {
        const int missing = merge(*dir, false);
        exit_code = missing < 0 ? 2 : 0;
    });
}

}  // namespace impulse::cli
