// impulse bench events|effects|render|accuracy|convergence|errors|memory [--out DIR] [--repeats N] [--quick]
//   [--jobs J] [--seeds N] [--openings D1,D2,...]
// (render: cmd_bench_render.cpp, accuracy: cmd_bench_accuracy.cpp, convergence and errors:
// cmd_bench_convergence.cpp, memory: cmd_bench_memory.cpp)
// Collisions per second of the engine alone (nothing rendered), median of N runs:
//   (a) the paper's hopper with the impulse observer and the flow velocity on, nothing rendered;
//   (b) elastic disks in a periodic box at packing fraction 0.5, N = 500 ... 1e6.
// Each timed run starts from an equilibrated state (the warm-up is not timed). Figures go to
// stdout as a markdown table and to DIR/bench_events.csv with the machine they came from; after
// the table, how long (a)'s end-of-run results and P(v) fit took of its timed part.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <thread>

#include "analysis/speed_fit.h"
#include "bench/bench_table.h"
#include "bench/hopper_observers.h"
#include "cli/commands.h"
#include "engine.h"
#include "observe/flow.h"
#include "observe/measurements.h"
#include "observe/snapshots.h"
#include "frame_sink.h"
#include "run/output.h"
#include "run/stages.h"

namespace impulse::cli {

namespace {

struct Case {
    std::string name;
    SceneDef scene;
    std::int64_t warmup, timed;
    bool observe;
    double target;  // the collisions/s this project set itself as a target, 0 if none
};

// Collisions per second by the clock and by this thread's CPU time (the engine and its observers
// run on the calling thread). On a loaded machine the CPU-time rate scatters far less: the wall
// rate counts the time the thread waited for a core.
struct Rate {
    double wall, cpu;
    double end_s = 0, total_s = 0;  // the end-of-run results and P(v) fit, and the whole timed part
};

Rate time_case(const Case& c) {
    Engine eng(c.scene);
    std::unique_ptr<HopperObservers> hopper;
    std::vector<Observer*> obs;
    if (c.observe) {  // the impulse observer (frequent/rare split) and the flow velocity
        hopper = std::make_unique<HopperObservers>(eng, c.timed);
        obs = {&hopper->flow, &hopper->impulses};
    }
    eng.run(c.warmup);
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = thread_cpu_seconds();
    eng.run(c.timed, obs);
    const auto t1 = std::chrono::steady_clock::now();
    if (hopper) {  // histograms, ratio and the P(v) fit: part of the cost
        MeasureResults m = hopper->impulses.results();
        analysis::fit_speed_model(m);
    }
    const auto t2 = std::chrono::steady_clock::now();
    const double s = std::chrono::duration<double>(t2 - t0).count();
    const double cpu = thread_cpu_seconds() - c0;
    return {static_cast<double>(c.timed) / s, static_cast<double>(c.timed) / cpu,
            std::chrono::duration<double>(t2 - t1).count(), s};
}

int bench_events(const std::filesystem::path& out, int repeats, bool quick) {
    std::vector<Case> cases;
    {
        SceneDef s;  // the paper's hopper
        cases.push_back({"hopper N=500 (paper), impulse observer on", s, 150000, quick ? 200000 : 1000000,
                         true, 3.5e6});
    }
    const std::vector<std::int64_t> sizes =
        quick ? std::vector<std::int64_t>{500, 4096} : std::vector<std::int64_t>{500, 4096, 65536, 1000000};
    for (std::int64_t n : sizes) {
        SceneDef s;
        s.scene.kind = SceneKind::Box;
        s.particles.count = n;
        s.particles.packing_fraction = 0.5;
        s.physics.gravity = 0;
        s.physics.restitution = 1.0;
        const std::int64_t timed = quick ? 200000 : std::max<std::int64_t>(1000000, 2 * n);
        // N = 1e6's target is half the N = 4096 rate of the same run (memory locality), set below.
        const double target = n == 4096 ? 3.0e6 : 0.0;
        cases.push_back({"box N=" + std::to_string(n) + " eta=0.5 elastic", s, std::max<std::int64_t>(n, 100000),
                         timed, false, target});
    }
    if (auto err = make_output_dir(out); !err.empty()) {
        std::cerr << "impulse: " << err << "\n";
        return 2;
    }
    const std::string machine = machine_description();
    std::cout << "impulse bench events: collisions per second, median of " << repeats
              << " runs\nmachine: " << machine << "\n\n"
              << "| case | median collisions/s | min | max | median by CPU time | target | median / target |\n"
              << "|---|---|---|---|---|---|---|\n";
    std::string csv =
        "case,median_per_s,min_per_s,max_per_s,median_cpu_per_s,target_per_s,repeats,timed_collisions,machine\n";
    Rate box4096{0, 0};
    std::string end_note;
    for (auto c : cases) {
        if (c.scene.particles.count == 1000000 && box4096.wall > 0) c.target = 0.5 * box4096.wall;
        std::vector<double> rates, cpu_rates, end_s, total_s;
        for (int r = 0; r < repeats; ++r) {
            const Rate rate = time_case(c);
            rates.push_back(rate.wall);
            cpu_rates.push_back(rate.cpu);
            end_s.push_back(rate.end_s);
            total_s.push_back(rate.total_s);
        }
        if (c.observe)  // (a), the one case with observers
            end_note = "\nhopper: the end-of-run results and P(v) fit took " +
                       std::to_string(std::lround(1e3 * median(end_s))) + " ms of the case's " +
                       std::to_string(std::lround(1e3 * median(total_s))) + " ms (medians)\n";
        const double med = median(rates), med_cpu = median(cpu_rates);
        if (c.scene.scene.kind == SceneKind::Box && c.scene.particles.count == 4096) box4096 = {med, med_cpu};
        const double lo = *std::min_element(rates.begin(), rates.end());
        const double hi = *std::max_element(rates.begin(), rates.end());
        char line[512];
        std::snprintf(line, sizeof line, "| %s | %.3g | %.3g | %.3g | %.3g | %s | %s |\n", c.name.c_str(), med, lo,
                      hi, med_cpu,
                      c.target > 0 ? std::to_string(c.target / 1e6).substr(0, 4).append("M").c_str() : "-",
                      c.target > 0 ? std::to_string(med / c.target).substr(0, 4).c_str() : "-");
        std::cout << line << std::flush;
        std::snprintf(line, sizeof line, "\"%s\",%.6g,%.6g,%.6g,%.6g,%.6g,%d,%lld,\"%s\"\n", c.name.c_str(), med,
                      lo, hi, med_cpu, c.target, repeats, static_cast<long long>(c.timed), machine.c_str());
        csv += line;
        if (c.scene.particles.count == 1000000 && box4096.wall > 0)
            std::cout << "\nN=1000000 against N=4096: " << std::to_string(med / box4096.wall).substr(0, 4)
                      << " by the clock, " << std::to_string(med_cpu / box4096.cpu).substr(0, 4)
                      << " by CPU time (target 0.5)\n";
    }
    std::cout << end_note;
    write_file_atomic(out / "bench_events.csv", csv);
    std::cout << "\nwrote " << (out / "bench_events.csv").string() << "\n";
    return 0;
}

// impulse bench effects: the paper's hopper with each observer off and on. Rounds interleave
// the cases (none, flow, impulses, clusters, all) so slow drifts of the machine hit them alike;
// each case's median is compared with the median of "none" from the same rounds.

struct ObserverCase {
    std::string name;
    bool flow, impulses, clusters;
    int snapshots = 0;  // 0 none, 1 to a consumer that drops them, 2 rendered into a movie
};

const std::vector<ObserverCase> kObserverCases = {
    {"none", false, false, false},
    {"flow velocity", true, false, false},
    {"impulses (frequent/rare split)", false, true, false},
    {"clusters (with classification)", false, false, true},
    {"all observers", true, true, true},
    {"snapshots every 1000 (a consumer thread that drops them)", false, false, false, 1},
    {"snapshots rendered into movie.mp4 (the default run's frame and encoder)", false, false, false, 2}};

// Collisions per second of `timed` collisions of the paper's hopper after its discard, with the
// case's observers; the end-of-run work (results, the P(v) fit, the movie's finish) is timed too.
double observer_case_rate(const ObserverCase& oc, std::int64_t timed, const std::filesystem::path& out) {
    SceneDef s;
    Engine eng(s);
    eng.run(s.run.discard);
    std::vector<Observer*> obs;
    HopperObservers hopper(eng, timed, oc.impulses, oc.clusters);
    if (oc.flow) obs.push_back(&hopper.flow);
    if (oc.impulses || oc.clusters) obs.push_back(&hopper.impulses);
    BoundedQueue<Snapshot> queue(16);
    SnapshotObserver snapper(1000, {&queue});
    std::thread drop;
    std::unique_ptr<render::FrameSink> sink;
    if (oc.snapshots == 1) drop = std::thread([&] { while (queue.pop()) {} });
    if (oc.snapshots == 2) {
        render::SceneView view;
        view.lo = eng.geometry().lo;
        view.hi = eng.geometry().hi;
        view.walls = eng.geometry().walls;
        render::SinkOptions so;  // as `impulse run` makes them for the default scene
        so.style = frame_style(s.output);
        so.video.fps = static_cast<int>(s.output.fps);
        so.video.preset = s.output.video_preset.c_str();  // s outlives the sink
        so.video.crf = static_cast<int>(s.output.video_crf);
        so.movie = out / "bench-effects-movie.mp4";
        make_output_dir(out);
        sink = std::make_unique<render::FrameSink>(view, so, queue);
    }
    if (oc.snapshots) obs.push_back(&snapper);
    const auto t0 = std::chrono::steady_clock::now();
    eng.run(timed, obs);
    queue.close();
    if (drop.joinable()) drop.join();
    if (sink) {
        sink->finish();
        std::filesystem::remove(out / "bench-effects-movie.mp4");
    }
    if (oc.impulses || oc.clusters) {  // the end-of-run work
        MeasureResults m = hopper.impulses.results();
        analysis::fit_speed_model(m);
    }
    const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return static_cast<double>(timed) / sec;
}

// Prints the observer table; returns the CSV's header and its rows.
std::string observer_table(const std::vector<std::vector<double>>& rates, int repeats, std::int64_t timed,
                           const std::string& machine) {
    const double base = median(rates[0]);
    std::cout << "impulse bench effects: paper hopper, collisions/s with each observer, median of "
              << repeats << " interleaved rounds\nmachine: " << machine << "\n\n"
              << "| observers | median collisions/s | ratio to none |\n|---|---|---|\n";
    std::string csv = "case,median_per_s,ratio_to_none,repeats,timed_collisions,machine\n";
    for (std::size_t c = 0; c < kObserverCases.size(); ++c) {
        const double m = median(rates[c]);
        char line[256];
        std::snprintf(line, sizeof line, "| %s | %.3g | %.2f |\n", kObserverCases[c].name.c_str(), m, m / base);
        std::cout << line << std::flush;
        std::snprintf(line, sizeof line, "\"%s\",%.6g,%.4f,%d,%lld,\"%s\"\n", kObserverCases[c].name.c_str(), m,
                      m / base, repeats, static_cast<long long>(timed), machine.c_str());
        csv += line;
    }
    return csv;
}

// Scene effects: each switched off and on (the rest as the paper's hopper). Gravity, the
// periodic box and the collapse remedy are template parameters of the loop (an effect that is
// off is not compiled into it); wall friction and the sieve are run-time values of the wall rule.
struct Variant {
    std::string effect, off_name, on_name;
    SceneDef off, on;
};

std::vector<Variant> scene_variants() {
    std::vector<Variant> variants;
    SceneDef on, off;
    off.physics.wall_tangential = 1.0;
    variants.push_back({"tangential wall friction", "beta_w = 1", "beta_w = 0.9", off, on});
    off = SceneDef{};
    off.hopper.sieve_reflect = 1.0;
    variants.push_back({"sieve exits and re-injection", "p = 1 (nothing leaves)", "p = 0.4", off, on});
    off = SceneDef{};
    off.physics.regularise = Regularise::Cutoff;
    variants.push_back({"collapse remedy TC (against the cutoff)", "cutoff 1e-4", "TC 1e-4", off, on});
    SceneDef box;
    box.scene.kind = SceneKind::Box;
    box.physics.gravity = 0;
    box.physics.restitution = 1;
    // g = 1e-9: the gravity loop (parabolic flights, quadratic event times) with practically
    // the same motion, so the ratio is the cost of the effect's code, not of other physics.
    SceneDef box_g = box;
    box_g.physics.gravity = 1e-9;
    variants.push_back({"gravity loop (elastic box N=500)", "g = 0", "g = 1e-9", box, box_g});
    return variants;
}

// Collisions per second of `timed` unobserved collisions after the scene's warm-up.
double scene_rate(const SceneDef& sc, std::int64_t timed) {
    Engine eng(sc);
    eng.run(sc.scene.kind == SceneKind::Box ? 100000 : sc.run.discard);
    const auto t0 = std::chrono::steady_clock::now();
    eng.run(timed);
    return static_cast<double>(timed) /
           std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Runs the variants in interleaved rounds, prints their table; returns their CSV rows.
std::string variant_table(int repeats, std::int64_t timed, const std::string& machine) {
    const std::vector<Variant> variants = scene_variants();
    std::vector<std::vector<double>> off_rate(variants.size()), on_rate(variants.size());
    for (int r = 0; r < repeats; ++r)
        for (std::size_t v = 0; v < variants.size(); ++v) {
            off_rate[v].push_back(scene_rate(variants[v].off, timed));
            on_rate[v].push_back(scene_rate(variants[v].on, timed));
        }
    std::cout << "\nScene effects, nothing observed (median of " << repeats << " interleaved rounds):\n\n"
              << "| effect | off | collisions/s off | on | collisions/s on | on / off |\n|---|---|---|---|---|---|\n";
    std::string csv;
    for (std::size_t v = 0; v < variants.size(); ++v) {
        const double a = median(off_rate[v]), b = median(on_rate[v]);
        char line[512];
        std::snprintf(line, sizeof line, "| %s | %s | %.3g | %s | %.3g | %.2f |\n", variants[v].effect.c_str(),
                      variants[v].off_name.c_str(), a, variants[v].on_name.c_str(), b, b / a);
        std::cout << line << std::flush;
        std::snprintf(line, sizeof line, "\"effect: %s (%s -> %s)\",%.6g,%.4f,%d,%lld,\"%s\"\n",
                      variants[v].effect.c_str(), variants[v].off_name.c_str(), variants[v].on_name.c_str(), b, b / a,
                      repeats, static_cast<long long>(timed), machine.c_str());
        csv += line;
    }
    return csv;
}

int bench_effects(const std::filesystem::path& out, int repeats, bool quick) {
    const std::int64_t timed = quick ? 200000 : 1000000;
    std::vector<std::vector<double>> rates(kObserverCases.size());
    for (int r = 0; r < repeats; ++r)
        for (std::size_t c = 0; c < kObserverCases.size(); ++c)
            rates[c].push_back(observer_case_rate(kObserverCases[c], timed, out));
    if (auto err = make_output_dir(out); !err.empty()) {
        std::cerr << "impulse: " << err << "\n";
        return 2;
    }
    const std::string machine = machine_description();
    std::string csv = observer_table(rates, repeats, timed, machine);
    csv += variant_table(repeats, timed, machine);
    write_file_atomic(out / "bench_effects.csv", csv);
    std::cout << "\nwrote " << (out / "bench_effects.csv").string() << "\n";
    return 0;
}

}  // namespace

void add_bench_command(CLI::App& app, int& exit_code) {
    struct Args {
        std::string which;
        std::string out = "bench";
        int repeats = 5;
        bool quick = false;
        int jobs = 0, seeds = 0;
        std::vector<double> openings;
        std::vector<std::string> remedies;
        std::int64_t events = 0;
    };
    auto args = std::make_shared<Args>();
    CLI::App* bench = app.add_subcommand("bench", "Benchmarks that print measured figures");
    bench->add_option("which", args->which,
                      "events: engine collisions per second; effects: the cost of each observer; "
                      "render: frames per second of the renderer, PNG and MP4; accuracy: what accuracy costs in time; "
                      "convergence: the collapse remedies' bias against none over seeds; errors: reported errors "
                      "against the seed scatter; memory: peak memory and checkpoint size of run and live at 1e6 "
                      "and 1e8 collisions")
        ->required()
        ->check(CLI::IsMember({"events", "effects", "render", "accuracy", "convergence", "errors", "memory"}));
    bench->add_option("--out", args->out, "folder for the CSV results (default bench)");
    bench->add_option("--repeats", args->repeats, "timed runs per case; the median is reported (default 5)")
        ->check(CLI::Range(1, 1000));
    bench->add_flag("--quick", args->quick, "short runs and small sizes only (a smoke test, not a figure)");
    CLI::Option* jobs = bench->add_option("--jobs,-j", args->jobs,
                                          "convergence, errors: runs at once (default: the hardware threads)")
                            ->check(CLI::Range(1, 1024));
    CLI::Option* seeds =
        bench->add_option("--seeds", args->seeds,
                          "convergence, errors: seeds 1..N per case (default 4 and 16; --quick 2 and 4)")
            ->check(CLI::Range(2, 10000));
    CLI::Option* openings =
        bench->add_option("--openings", args->openings,
                          "convergence, errors: hopper openings in d (default 7,9,14.5 and 9,14.5; --quick 9,14.5)")
            ->delimiter(',')
            ->check(CLI::Validator(
                [](std::string& v) {
                    try {
                        if (std::stod(v) > 0) return std::string();
                    } catch (const std::exception&) {
                    }
                    return v.substr(0, 100) + " is not a positive number of disk diameters";
                },
                "POSITIVE"));
    CLI::Option* remedies =
        bench->add_option("--remedies", args->remedies,
                          "convergence: only these remedies (tc:T, cutoff:V, none; none is always run as the reference)")
            ->delimiter(',');
    CLI::Option* events =
        bench->add_option("--events", args->events, "errors: collisions in all per run (default: the scene's run.events)")
            ->check(CLI::Range(std::int64_t{200000}, std::int64_t{1000000000}));
    bench->callback([args, &exit_code, jobs, seeds, openings, remedies, events] {
        const bool stats = args->which == "convergence" || args->which == "errors";
        if ((remedies->count() && args->which != "convergence") || (events->count() && args->which != "errors") ||
            (!stats && (jobs->count() || seeds->count() || openings->count()))) {
            std::cerr << "impulse: bench " << args->which
                      << ": --jobs, --seeds and --openings are for bench convergence and bench errors, "
                         "--remedies for bench convergence, --events for bench errors\n";
            exit_code = 2;
            return;
        }
        if (stats) {
            StatBenchOptions o;
            o.out = args->out;
            o.quick = args->quick;
            o.jobs = args->jobs;
            o.seeds = args->seeds;
            o.openings = args->openings;
            o.remedies = args->remedies;
            o.events = args->events;
            exit_code = args->which == "convergence" ? bench_convergence(o) : bench_errors(o);
            return;
        }
        exit_code = args->which == "events"   ? bench_events(args->out, args->repeats, args->quick)
                    : args->which == "memory" ? bench_memory(args->out, args->quick)
                    : args->which == "render" ? bench_render(args->out, args->repeats, args->quick)
                    : args->which == "accuracy" ? bench_accuracy(args->out, args->repeats, args->quick)
                                              : bench_effects(args->out, args->repeats, args->quick);
    });
}

}  // namespace impulse::cli
