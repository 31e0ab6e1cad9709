// impulse run [SCENE.toml] [--set KEY=VALUE]... [--events N] [--seed S] [--out DIR] [--quiet]
//             [--checkpoint-every N] | --resume DIR | --continue DIR --events N
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "cli/commands.h"
#include "run/scene_file.h"
#include "scene_keys.h"
#include "run/simulate.h"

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
    std::ifstream in(dir / "summary.json");
    std::stringstream summary;
    summary << in.rdbuf();
    // The status comes first in summary.json and is decided last: a finished run says so.
    if (!in || summary.str().find("\"completed\": true") == std::string::npos)
        return dir.string() + ": no finished run here (no summary.json saying \"completed\": true)";
    if (!fs::exists(dir / kFinalStateFile, ec))
        return (dir / kFinalStateFile).string() +
               ": no final state: a run keeps one only with --checkpoint-every and when run.events falls "
               "on a checkpoint (see README, \"Continuing a finished run\")";
    std::string toml;
    if (auto err = read_checkpoint(dir, toml, bytes, kFinalStateFile); !err.empty()) return err;
    const std::string name = (dir / kFinalStateFile).string();
    SceneResult done = load_scene_text(toml, name);
    if (!done.error.empty()) return done.error;
    // N through the scene's own parser (run.events), as --events is for a new run.
    SceneResult more = load_scene_text(toml, name, {"run.events=" + events});
    if (!more.error.empty()) return more.error;
    if (more.scene.run.events <= done.scene.run.events)
        return "--events " + events + ": the run in " + dir.string() + " did " +
               std::to_string(done.scene.run.events) +
               " collisions; --events is the new total and must be more";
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

void add_run_command(CLI::App& app, int& exit_code) {
    struct Args {
        SceneSource src;
        // As text: the scene's own parser reads them (run.events, run.seed), so an overflow or a
        // negative seed is refused as it is in a scene file, never wrapped or capped.
        std::string events, seed;
        std::string out = "out";
        bool quiet = false;
        std::int64_t checkpoint_every = 0;
        std::string resume, extend;
        std::string trajectory;
    };
    auto args = std::make_shared<Args>();
    CLI::App* run = app.add_subcommand(
        "run", "Simulate a scene (default: the paper's hopper) and write its results to --out");
    run->add_option("scene", args->src.file,
                    "scene file (TOML); without one, the embedded default: the paper's hopper");
    run->add_option("--set", args->src.sets,
                    "override a scene key, e.g. --set hopper.opening=5 (repeatable)")
        ->type_name("KEY=VALUE");
    CLI::Option* events = run->add_option("--events", args->events,
                    "collisions to simulate, discarded ones included (run.events; default 2e6)");
    CLI::Option* seed = run->add_option("--seed", args->seed, "random seed (run.seed; default 1)");
    CLI::Option* out = run->add_option("--out", args->out, "output folder (created; default out)");
    run->add_flag("--quiet,-q", args->quiet, "no progress line on stderr");
    CLI::Option* trajectory = run->add_option("--trajectory", args->trajectory,
                    "write snapshots as a trajectory: xyz = extended XYZ for ASE and OVITO, vtp = VTK "
                    "PolyData series for ParaView (output.trajectory; default none)")
        ->check(CLI::IsMember({"none", "xyz", "vtp"}));
    CLI::Option* every = run->add_option("--checkpoint-every", args->checkpoint_every,
                    "write OUT/checkpoint.bin every N collisions (rounded up to 1e5-collision chunks); "
                    "an interrupted run resumes from the last one (default 0: never)")
        ->check(CLI::Range(std::int64_t{1}, std::int64_t{1} << 60));
    run->add_option("--resume", args->resume,
                    "continue the run in DIR from DIR/checkpoint.bin, bit for bit as if it had never "
                    "stopped (its scene, seed and checkpoint interval come from the checkpoint)")
        ->type_name("DIR");
    run->add_option("--continue", args->extend,
                    "extend the finished run in DIR to --events N collisions in all (N: the new total), "
                    "from its final state DIR/final.bin, bit for bit as one run of N; a run keeps that "
                    "state with --checkpoint-every when run.events falls on a checkpoint")
        ->type_name("DIR");
    run->footer(scene_keys_help());
    run->callback([args, events, seed, trajectory, every, out, &exit_code] {
        if (!args->extend.empty()) {
            if (!args->resume.empty() || !args->src.file.empty() || !args->src.sets.empty() || seed->count() ||
                trajectory->count() || every->count() || out->count()) {
                std::cerr << "impulse: --continue extends the run in its folder with its own scene: only "
                             "--events N (and --quiet) with it\n";
                exit_code = 2;
                return;
            }
            if (!events->count()) {
                std::cerr << "impulse: --continue DIR needs --events N, the new total of collisions\n";
                exit_code = 2;
                return;
            }
            SimulateOptions opt;
            opt.out = args->extend;
            SceneDef scene;
            if (auto err = continue_scene(opt.out, args->events, scene, opt.resume); !err.empty()) {
                std::cerr << "impulse: " << err << "\n";
                exit_code = 2;
                return;
            }
            opt.progress = !args->quiet && isatty(STDERR_FILENO);
            opt.extend = true;
            exit_code = simulate(scene, opt);
            if (exit_code == 0 && !args->quiet)
                std::cout << "impulse: wrote " << (opt.out / "summary.json").string() << "\n";
            return;
        }
        if (!args->resume.empty()) {
            if (!args->src.file.empty() || !args->src.sets.empty() || events->count() || seed->count() ||
                trajectory->count()) {
                std::cerr << "impulse: --resume takes the scene from the checkpoint: no scene, --set, "
                             "--events or --seed with it\n";
                exit_code = 2;
                return;
            }
            std::string toml, bytes;
            if (auto err = read_checkpoint(args->resume, toml, bytes); !err.empty()) {
                std::cerr << "impulse: " << err << "\n";
                exit_code = 2;
                return;
            }
            SceneResult res = load_scene_text(toml, (std::filesystem::path(args->resume) / "checkpoint.bin").string());
            if (!res.error.empty()) {
                std::cerr << "impulse: " << res.error << "\n";
                exit_code = 2;
                return;
            }
            SimulateOptions opt;
            opt.out = args->resume;
            opt.progress = !args->quiet && isatty(STDERR_FILENO);
            opt.resume = std::move(bytes);
            // The interval comes from the checkpoint: it is part of the run (it splits the movie).
            exit_code = simulate(res.scene, opt);
            if (exit_code == 0 && !args->quiet)
                std::cout << "impulse: wrote " << (opt.out / "summary.json").string() << "\n";
            return;
        }
        SceneSource src = args->src;
        if (events->count()) src.sets.push_back("run.events=" + args->events);
        if (seed->count()) src.sets.push_back("run.seed=" + args->seed);
        if (trajectory->count()) src.sets.push_back("output.trajectory=" + args->trajectory);
        SceneResult res = load_scene(src);
        if (!res.error.empty()) {
            std::cerr << "impulse: " << res.error << "\n";
            exit_code = 2;
            return;
        }
        SimulateOptions opt;
        opt.out = args->out;
        opt.progress = !args->quiet && isatty(STDERR_FILENO);
        opt.checkpoint_every = args->checkpoint_every;
        exit_code = simulate(res.scene, opt);
        if (exit_code == 0 && !args->quiet)
            std::cout << "impulse: wrote " << (opt.out / "summary.json").string() << "\n";
    });
}

}  // namespace impulse::cli
