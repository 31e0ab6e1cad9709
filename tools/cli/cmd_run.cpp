// impulse run [SCENE.toml] [--set KEY=VALUE]... [--events N] [--seed S] [--out DIR] [--quiet]
//             [--checkpoint-every N] | --resume DIR | --continue DIR --events N
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <regex>
#include <vector>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "run/scene_file.h"
#include "scene_keys.h"
#include "run/simulate.h"
#include "run/sweep.h"

namespace impulse::cli {

namespace {

// `--continue DIR --events N`: the finished run in DIR and its final state, the scene with
// run.events = N. Every refusal is one line, and nothing in DIR is touched by it.
std::string continue_scene(const std::filesystem::path& dir, const std::string& events, SceneDef& scene,
                           std::string& bytes) {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (fs::exists(dir / "checkpoint.bin", ec))
        return dir.string() + " holds an interrupted run (checkpoint.bin): finish it with impulse run --resume " +
               dir.string() + ", then continue it";
    // The status is decided last: a finished run's summary.json says so (read as JSON: a damaged
    // or cut-off file is not a finished run's).
    bool finished = false;
    try {
        finished = completed(dir);
    } catch (const std::runtime_error& e) {
        return quoted_part(e.what(), 200);
    }
    if (!finished)
        return dir.string() + ": no finished run here (no summary.json saying \"completed\": true)";
    if (!fs::exists(dir / kFinalStateFile, ec))
        return (dir / kFinalStateFile).string() +
               ": no final state: a run keeps one when it completes at the end of a whole analysis.window "
               "of its measured collisions (see README, impulse run --continue)";
    std::string toml;
    if (auto err = read_checkpoint(dir, toml, bytes, kFinalStateFile); !err.empty()) return err;
    const std::string name = (dir / kFinalStateFile).string();
    SceneResult done = load_scene_text(toml, name);
    if (!done.error.empty()) return done.error;
    // N through the scene's own parser (run.events), as --events is for a new run; compared with
    // the collisions done first (with the discard out of the way: an N below it is refused for
    // being below what was done, not for the discard).
    SceneResult probe = load_scene_text(toml, name, {"run.events=" + events, "run.discard=0"});
    if (!probe.error.empty()) return probe.error;
    if (probe.scene.run.events <= done.scene.run.events)
        return "--events " + events + ": the run in " + dir.string() + " did " +
               std::to_string(done.scene.run.events) +
               " collisions; --events is the new total and must be more";
    SceneResult more = load_scene_text(toml, name, {"run.events=" + events});
    if (!more.error.empty()) return more.error;
    scene = more.scene;
    return {};
}

}  // namespace

std::string scene_keys_help() {
    const SceneDef defaults;
    std::string s = "Scene keys (TOML sections; override any with --set section.key=value):\n";
    for (const auto& k : scene_keys()) {
        std::string line = "  " + k.name;
        line.resize(std::max<std::size_t>(line.size() + 1, 34), ' ');
        std::string def = k.get(defaults);
        line += def;
        line.resize(std::max<std::size_t>(line.size() + 1, 46), ' ');
        s += line + "[" + k.unit + "] " + k.help + "\n";
    }
    return s;
}

namespace {

struct RunArgs {
    SceneSource src;
    // As text: the scene's own parser reads them (run.events, run.seed), so an overflow or a
    // negative seed is refused as it is in a scene file, never wrapped or capped.
    std::string events, seed;
    std::string out = "out";
    bool quiet = false;
    bool force = false;
    std::int64_t checkpoint_every = 0;
    std::string resume, extend;
    std::string trajectory;
};

// The options whose presence (not only their value) decides what a run may be combined with.
struct RunOptions {
    CLI::Option *events, *seed, *trajectory, *every, *out, *force;
};

// A usage error in one line: exit code 2.
int refuse(const std::string& message) {
    std::cerr << "impulse: " << message << "\n";
    return 2;
}

// The run's end in one line for a person, from summary.json (so it says only what was written):
// the headline numbers that were measured, with their errors where there are errors, and where
// the files are. Null (unmeasured) values are left out rather than shown as 0.
std::string human_summary(const std::filesystem::path& out) {
    nlohmann::json j;
    try {
        j = nlohmann::json::parse(std::ifstream(out / "summary.json"));
    } catch (const std::exception&) {
        return "";
    }
    auto num = [&](const char* k) { return j.contains(k) && j[k].is_number(); };
    auto g = [](double x) {
        char b[32];
        std::snprintf(b, sizeof b, "%.3g", x);
        return std::string(b);
    };
    auto value = [&](const char* label, const char* k, const char* err) {
        if (!num(k)) return std::string();
        std::string t = std::string(", ") + label + " " + g(j[k].get<double>());
        if (err && num(err)) t += " \u00b1 " + g(j[err].get<double>());
        return t;
    };
    std::string s = "done: ";
    if (num("events")) s += std::to_string(j["events"].get<std::int64_t>()) + " collisions";
    if (num("wall_seconds")) {
        const double w = j["wall_seconds"].get<double>();
        char b[32];
        std::snprintf(b, sizeof b, w < 10 ? " in %.1f s" : " in %.0f s", w);
        s += b;
    }
    std::string m = value("v_f", "flow_velocity", "flow_velocity_error") + value("<I>", "mean_impulse", nullptr) +
                    value("ratio", "ratio_peak_min", "ratio_error") + value("S_max", "s_max", "s_max_error");
    if (num("frames") && j["frames"].get<std::int64_t>() > 0) m += ", " + std::to_string(j["frames"].get<std::int64_t>()) + " frames";
    if (!m.empty()) s += ";" + m.substr(1);
    std::string files;
    for (const char* f : {"summary.json", "impulse.png", "movie.mp4"})
        if (std::filesystem::exists(out / f)) files += (files.empty() ? "" : ", ") + std::string(f);
    s += "; results in " + out.string() + "/ (" + files + ")";
    return s;
}

// Every kind of run ends alike: simulate, and name the summary unless quiet.
int simulate_and_report(const SceneDef& scene, SimulateOptions& opt, bool quiet) {
    opt.progress = !quiet && isatty(STDERR_FILENO);
    opt.keep_final_state = true;
    const int code = simulate(scene, opt);
    if (code == 0 && !quiet) {
        std::cout << "impulse: wrote " << (opt.out / "summary.json").string() << "\n";
        if (const std::string h = human_summary(opt.out); !h.empty()) std::cerr << "impulse: " << h << "\n";
    }
    return code;
}

// --continue DIR --events N: the finished run's scene with the new total, from its final state.
int continue_run(const RunArgs& a, const RunOptions& o) {
    if (!a.resume.empty() || !a.src.file.empty() || !a.src.sets.empty() || o.seed->count() ||
        o.trajectory->count() || o.every->count() || o.out->count() || o.force->count())
        return refuse("--continue extends the run in its folder with its own scene: only "
                      "--events N (and --quiet) with it");
    if (!o.events->count()) return refuse("--continue DIR needs --events N, the new total of collisions");
    SimulateOptions opt;
    opt.out = a.extend;
    SceneDef scene;
    if (auto err = continue_scene(opt.out, a.events, scene, opt.resume); !err.empty()) return refuse(err);
    opt.extend = true;
    return simulate_and_report(scene, opt, a.quiet);
}

// --resume DIR: the scene and the checkpoint interval come from DIR/checkpoint.bin.
int resume_run(const RunArgs& a, const RunOptions& o) {
    if (!a.src.file.empty() || !a.src.sets.empty() || o.events->count() || o.seed->count() ||
        o.trajectory->count() || o.force->count())
        return refuse("--resume takes the scene from the checkpoint: no scene, --set, "
                      "--events, --seed or --force with it");
    std::string toml, bytes;
    if (auto err = read_checkpoint(a.resume, toml, bytes); !err.empty()) return refuse(err);
    SceneResult res = load_scene_text(toml, (std::filesystem::path(a.resume) / "checkpoint.bin").string());
    if (!res.error.empty()) return refuse(res.error);
    SimulateOptions opt;
    opt.out = a.resume;
    opt.resume = std::move(bytes);
    // The interval comes from the checkpoint: it is part of the run (it splits the movie).
    return simulate_and_report(res.scene, opt, a.quiet);
}

// What a run writes into its folder (README's output table): a new run with --force removes
// these, and only these, so that nothing of the previous run is left beside the new one.
bool is_run_output(const std::string& name) {
    static const std::regex known(
        "summary\\.json|scene\\.resolved\\.toml|impulse(_every|_wall)?\\.csv|velocity\\.csv|clusters\\.csv|"
        "(impulse|clusters)\\.(png|svg)|movie\\.mp4|movie\\.part[0-9]+\\.mp4|trajectory\\.(xyz|pvd)|"
        "checkpoint\\.bin|final\\.bin|run\\.id");
    return std::regex_match(name, known);
}

// The folder holds another run (its summary or its resolved scene): refuse, or with --force
// remove that run's files (frames/ and trajectory/ only of their own frame files) first.
std::string clear_previous_run(const std::filesystem::path& dir, bool force) {
    namespace fs = std::filesystem;
    std::error_code ec;
    const char* mark = nullptr;
    for (const char* f : {"summary.json", "scene.resolved.toml"})
        if (!mark && fs::exists(dir / f, ec)) mark = f;
    if (!mark) return {};
    if (!force)
        return dir.string() + " holds another run (" + mark + "); choose another --out or add --force to replace it";
    // Listed first, removed after: a folder is not changed while it is being read.
    std::vector<fs::path> doomed, folders;
    auto collect = [&](const fs::path& d, const std::regex& re) {
        if (!fs::is_directory(d, ec)) return;
        for (const auto& e : fs::directory_iterator(d, ec))
            if (e.is_regular_file(ec) && std::regex_match(e.path().filename().string(), re)) doomed.push_back(e.path());
    };
    for (const auto& e : fs::directory_iterator(dir, ec))
        if (e.is_regular_file(ec) && is_run_output(e.path().filename().string())) doomed.push_back(e.path());
    for (const char* d : {"frames", "trajectory", "trajectory.tmp"}) {
        collect(dir / d, std::regex(std::string(d) == "frames" ? "frame_[0-9]+\\.png" : "frame_[0-9]+\\.vtp"));
        folders.push_back(dir / d);
    }
    for (const auto& f : doomed)
        if (!fs::remove(f, ec)) return f.string() + ": cannot remove: " + ec.message();
    for (const auto& d : folders)
        if (fs::is_directory(d, ec) && fs::is_empty(d, ec)) fs::remove(d, ec);  // a folder with other files stays
    return {};
}

// A new run: the scene file (or the default) with --set, --events, --seed and --trajectory.
int new_run(const RunArgs& a, const RunOptions& o) {
    SceneSource src = a.src;
    if (o.events->count()) src.sets.push_back("run.events=" + a.events);
    if (o.seed->count()) src.sets.push_back("run.seed=" + a.seed);
    if (o.trajectory->count()) src.sets.push_back("output.trajectory=" + a.trajectory);
    SceneResult res = load_scene(src);
    if (!res.error.empty()) return refuse(res.error);
    if (auto err = clear_previous_run(a.out, a.force); !err.empty()) return refuse(err);
    SimulateOptions opt;
    if (!a.quiet) opt.note = res.note;
    opt.out = a.out;
    opt.checkpoint_every = a.checkpoint_every;
    return simulate_and_report(res.scene, opt, a.quiet);
}

}  // namespace

void add_run_command(CLI::App& app, int& exit_code) {
    auto args = std::make_shared<RunArgs>();
    CLI::App* run = app.add_subcommand(
        "run", "Simulate a scene (default: the paper's hopper) and write its results to --out");
    run->add_option("scene", args->src.file,
                    "scene file (TOML); without one, the embedded default: the paper's hopper");
    run->add_option("--set", args->src.sets,
                    "override a scene key, e.g. --set hopper.opening=5 (repeatable)")
        ->type_name("KEY=VALUE");
    RunOptions o;
    o.events = run->add_option("--events", args->events,
                    "collisions to simulate, discarded ones included (run.events; default 2e6)");
    o.seed = run->add_option("--seed", args->seed, "random seed (run.seed; default 1)");
    o.out = run->add_option("--out", args->out, "output folder (created; default out)");
    run->add_flag("--quiet,-q", args->quiet, "no progress line on stderr");
    o.force = run->add_flag("--force", args->force,
                                       "replace the run already in --out (only the files a run writes are removed)");
    o.trajectory = run->add_option("--trajectory", args->trajectory,
                    "write snapshots as a trajectory: xyz = extended XYZ for ASE and OVITO, vtp = VTK "
                    "PolyData series for ParaView (output.trajectory; default none)")
        ->check(CLI::IsMember({"none", "xyz", "vtp"}));
    o.every = run->add_option("--checkpoint-every", args->checkpoint_every,
                    "write OUT/checkpoint.bin every N collisions (rounded up to 1e5-collision chunks); "
                    "an interrupted run resumes from the last one (default 0: never)")
        ->type_name("N")
        ->check(CLI::Range(std::int64_t{1}, std::int64_t{1} << 60).description(""));  // the help says N, not the raw range
    run->add_option("--resume", args->resume,
                    "continue the run in DIR from DIR/checkpoint.bin, bit for bit as if it had never "
                    "stopped (its scene, seed and checkpoint interval come from the checkpoint)")
        ->type_name("DIR");
    run->add_option("--continue", args->extend,
                    "extend the finished run in DIR to --events N collisions in all (N: the new total), "
                    "from its final state DIR/final.bin, bit for bit as one run of N; a run keeps that "
                    "state when it completes at the end of a whole analysis.window")
        ->type_name("DIR");
    run->footer(scene_keys_help());
    run->callback([args, o, &exit_code] {
        exit_code = !args->extend.empty()   ? continue_run(*args, o)
                    : !args->resume.empty() ? resume_run(*args, o)
                                            : new_run(*args, o);
    });
}

}  // namespace impulse::cli
