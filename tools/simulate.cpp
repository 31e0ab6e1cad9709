#include "simulate.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <iostream>
#include <memory>
#include <optional>
#include <fstream>

#include "check.h"
#include "engine.h"
#include "observe/energy_watchdog.h"
#include "observe/flow.h"
#include "observe/measurements.h"
#include "observe/virial.h"
#include "output.h"
#include "interrupt.h"
#include "progress.h"
#include "trajectory.h"
#include "figures.h"
#include "frame_sink.h"
#include "video.h"
#include "checkpoint.h"
#include "observe/snapshots.h"
#include "scene_keys.h"

namespace impulse::cli {

namespace {

Json counts_json(const EventCounts& c) {
    Json v;
    v.add("cell", c.cell)
        .add("stale", c.stale)
        .add("graze", c.graze)
        .add("injection", c.injection)
        .add("inject_retry", c.inject_retry);
    Json j;
    j.add("disk", c.disk)
        .add("wall", c.wall)
        .add("sieve_reflect", c.sieve_reflect)
        .add("sieve_exit", c.sieve_exit)
        .add("virtual", v);
    return j;
}

// 64-bit hash as 16 hex digits: JSON numbers above 2^53 do not survive most readers.
std::string hex64(std::uint64_t h) {
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
    return buf;
}

// CSV of one or more histograms sharing bins: a header row, then one row per bin.
std::string histogram_csv(const std::string& x_name, const std::vector<std::string>& names,
                          const std::vector<const Histogram*>& h) {
    std::string out = x_name;
    for (const auto& n : names) out += ",count_" + n + ",p_" + n + ",err_" + n;
    out += "\n";
    const std::size_t bins = h.front()->centre.size();
    for (std::size_t k = 0; k < bins; ++k) {
        out += format_double(h.front()->centre[k]);
        for (const Histogram* x : h) {
            const bool have = k < x->count.size();
            out += "," + (have ? format_double(x->count[k]) : std::string("0")) + "," +
                   (have ? format_double(x->density[k]) : std::string("0")) + "," +
                   (have ? format_double(x->error[k]) : std::string("0"));
        }
        out += "\n";
    }
    return out;
}

// impulse.csv, impulse_wall.csv, velocity.csv, clusters.csv and the summary keys.
void write_measurements(const MeasureResults& m, const SceneDef& scene,
                        const std::filesystem::path& out, Json& s) {
    if (scene.analysis.impulses) {
        if (!m.p_all.centre.empty())
            write_file_atomic(out / "impulse.csv",
                              histogram_csv("i", {"all", "frequent", "rare", "mixed"},
                                            {&m.p_all, &m.p_frequent, &m.p_rare, &m.p_mixed}));
        if (!m.p_wall.centre.empty())
            write_file_atomic(out / "impulse_wall.csv", histogram_csv("i", {"wall"}, {&m.p_wall}));
        if (!m.p_every.centre.empty())
            write_file_atomic(out / "impulse_every.csv", histogram_csv("i", {"every"}, {&m.p_every}));
        if (!m.speed_all.centre.empty())
            write_file_atomic(out / "velocity.csv",
                              histogram_csv("v", {"all", "rare_on_frequent"},
                                            {&m.speed_all, &m.speed_rare_on_frequent}));
        s.add("mean_impulse", m.mean_impulse)
            .add("mean_impulse_error", m.mean_impulse_error)
            .add("impulse_collisions", m.disk_collisions)
            .add("zero_impulses", m.zero_impulses)
            .add("ratio_peak_min", m.ratio.value)
            .add("ratio_error", m.ratio.error)
            .add("ratio_error_converged", m.ratio.error_plateau)
            .add("ratio_error_block", m.ratio.error_block)
            .add("i_peak", m.ratio.i_peak)
            .add("small_impulse_slope", m.small_slope)
            .add("small_impulse_slope_error", m.small_slope_error)
            .add("ratio_peak_min_frequent", m.ratio_frequent.value)
            .add("ratio_peak_min_rare", m.ratio_rare.value)
            .add("mean_wall_impulse", m.mean_wall_impulse)
            .add("mean_approach_speed", m.mean_speed);
        Json below;
        const char* names[4] = {"1e-3", "1e-6", "1e-9", "1e-12"};
        for (int k = 0; k < 4; ++k) below.add(names[k], m.fraction_below[k]);
        s.add("impulse_fraction_below", below);
        Json fit;
        fit.add("v0", m.fit_v0).add("s", m.fit_s).add("v_star", m.fit_v_star)
            .add("data", m.fit_on_rare_on_frequent ? "rare_on_frequent" : "all");
        s.add("speed_fit", fit);
    }
    s.add("tau_bar", m.tau_bar).add("frequent_fraction", m.frequent_fraction);
    if (scene.analysis.clusters) {
        std::string csv = "s,count,p\n";
        double n = 0;
        for (std::size_t k = 1; k < m.cluster_count.size(); ++k) n += static_cast<double>(m.cluster_count[k]);
        for (std::size_t k = 1; k < m.cluster_count.size(); ++k)
            csv += std::to_string(k) + "," + std::to_string(m.cluster_count[k]) + "," +
                   format_double(n > 0 ? static_cast<double>(m.cluster_count[k]) / n : 0.0) + "\n";
        write_file_atomic(out / "clusters.csv", csv);
        s.add("mean_cluster_size", m.mean_cluster)
            .add("s_max", m.s_max)
            .add("s_max_error", m.s_max_error)
            .add("s_max_error_converged", m.s_max_error_plateau)
            .add("cluster_aspect", m.cluster_aspect)
            .add("aspect_clusters", m.aspect_clusters);
    }
}

// The run's own stationarity check: first against second half of the measured run for v_f, <I>,
// the ratio and S_max, each half with its own blocked error. |z| above kStationarityZ for any of
// them marks the run as not stationary: a transient was measured. With four quantities at
// |z| < 3, a stationary run raises a false alarm about once in a hundred runs.
constexpr double kStationarityZ = 3.0;
constexpr std::int64_t kStationarityWindows = 100;

Json stationarity_json(const FlowObserver* flow, const MeasureResults* m, std::string& unsteady) {
    Json j;
    auto item = [&](const char* name, const HalfComparison& h) {
        if (h.first.error <= 0 || h.second.error <= 0) return;  // too short to compare
        Json x;
        x.add("first_half", h.first.value)
            .add("first_half_error", h.first.error)
            .add("second_half", h.second.value)
            .add("second_half_error", h.second.error)
            .add("z", h.z);
        j.add(name, x);
        if (std::fabs(h.z) > kStationarityZ) {
            char b[160];
            std::snprintf(b, sizeof b, "%s%s %.4g -> %.4g, z = %+.1f", unsteady.empty() ? "" : "; ", name,
                          h.first.value, h.second.value, h.z);
            unsteady += b;
        }
    };
    j.add("threshold_z", kStationarityZ);
    if (flow) item("flow_velocity", flow->flow_velocity_halves());
    if (m) {
        item("mean_impulse", m->mean_impulse_halves);
        item("ratio_peak_min", m->ratio_halves);
        item("s_max", m->s_max_halves);
    }
    return j;
}

render::FrameStyle frame_style(const OutputDef& o) {
    render::FrameStyle st;
    st.width = static_cast<int>(o.width);
    st.height = static_cast<int>(o.height);
    st.antialias = o.antialias == FrameAntialias::None    ? render::Antialias::None
                   : o.antialias == FrameAntialias::Msaa4 ? render::Antialias::Msaa4
                                                          : render::Antialias::Smooth;
    st.colour_by = o.colour_by == FrameColour::Speed     ? render::ColourBy::Speed
                   : o.colour_by == FrameColour::Impulse ? render::ColourBy::Impulse
                                                         : render::ColourBy::Class;
    st.colour_max = o.colour_max;
    return st;
}

render::SceneView scene_view(const SceneDef& scene, const Geometry& g) {
    render::SceneView v;
    v.lo = g.lo;
    v.hi = g.hi;
    v.walls = g.walls;
    v.periodic = g.periodic;
    v.diameter = scene.particles.diameter;
    // Speeds in units of sqrt(g d); a box without gravity uses its thermal speed sqrt(T/m).
    v.speed_scale = scene.physics.gravity > 0
                        ? std::sqrt(scene.physics.gravity * scene.particles.diameter)
                        : std::sqrt(scene.particles.temperature / scene.particles.mass);
    return v;
}

std::string plot_title(const SceneDef& scene) {
    char buf[160];
    if (scene.scene.kind == SceneKind::Hopper)
        std::snprintf(buf, sizeof buf, "hopper opening %.4g d, μ = %.3g, p = %.3g", scene.hopper.opening,
                      scene.physics.restitution, scene.hopper.sieve_reflect);
    else
        std::snprintf(buf, sizeof buf, "box N = %lld, η = %.3g, μ = %.3g",
                      static_cast<long long>(scene.particles.count), scene.particles.packing_fraction,
                      scene.physics.restitution);
    return buf;
}

}  // namespace

MeasureConfig measure_config(const SceneDef& s) {
    MeasureConfig c;
    c.impulses = s.analysis.impulses;
    c.clusters = s.analysis.clusters;
    c.link_by_contact = s.analysis.cluster_link == ClusterLink::Contact;
    c.contact_distance = s.analysis.contact_distance;
    c.frequent_factor = s.analysis.frequent_factor;
    c.frequent_by_count = s.analysis.frequent_rule == FrequentRule::Count;
    c.i_min = s.analysis.i_min;
    c.expected_collisions = s.run.events - s.run.discard;
    const bool log = s.analysis.bins == BinScale::Log;
    c.bins = Bins{log, log ? 1e-4 : 0.0, s.analysis.i_max, static_cast<int>(s.analysis.bin_count)};
    return c;
}

int simulate(const SceneDef& scene, const SimulateOptions& opt) {
    const auto t_start = std::chrono::steady_clock::now();
    // First of all: a signal during set-up (the GL context and the encoder take a while,
    // under the sanitizers most of a second) must still end in a summary marked interrupted.
    install_interrupt_handlers();
    std::unique_ptr<Engine> engine;
    try {
        engine = std::make_unique<Engine>(scene);
    } catch (const ValidationFailure& f) {
        std::cerr << "impulse: " << f.error.message() << "\n";
        return 2;
    }
    if (auto err = make_output_dir(opt.out); !err.empty()) {
        std::cerr << "impulse: " << err << "\n";
        return 2;
    }
    if ((opt.checkpoint_every > 0 || !opt.resume.empty()) && scene.output.trajectory != "none") {
        std::cerr << "impulse: output.trajectory cannot be combined with checkpoints yet (the "
                     "trajectory file is not resumable)\n";
        return 2;
    }
    write_file_atomic(opt.out / "scene.resolved.toml",
                      "# impulse: every parameter of this run as used; `impulse run` on this file "
                      "reproduces it.\n" + scene_to_toml(scene));

    Engine& eng = *engine;
    std::vector<Observer*> observers;
    std::unique_ptr<FlowObserver> flow;
    std::unique_ptr<VirialObserver> virial;
    if (scene.scene.kind == SceneKind::Hopper && scene.analysis.flow) {
        const double top = eng.geometry().funnel_top;
        flow = std::make_unique<FlowObserver>(top + scene.analysis.flow_window_bottom,
                                              top + scene.analysis.flow_window_top);
        observers.push_back(flow.get());
    }
    if (scene.scene.kind == SceneKind::Box) {
        virial = std::make_unique<VirialObserver>();
        observers.push_back(virial.get());
    }
    std::unique_ptr<Measurements> measure;
    if (scene.analysis.impulses || scene.analysis.clusters) {
        measure = std::make_unique<Measurements>(measure_config(scene), eng.size());
        observers.push_back(measure.get());
    }
    // Snapshots only when something consumes them (what a scene does not ask for costs nothing):
    // the renderer (movie, frames) and the trajectory writer, each through its own bounded queue.
    BoundedQueue<Snapshot> frame_queue(16), trajectory_queue(16);
    std::vector<BoundedQueue<Snapshot>*> queues;
    std::unique_ptr<render::FrameSink> sink;
    const bool renders = scene.output.movie || scene.output.frames;
    // With checkpoints the movie is made in parts, one per checkpoint interval, joined at the end:
    // a resumed run then rebuilds exactly the parts an uninterrupted one makes.
    std::int64_t checkpoint_every = opt.checkpoint_every;
    if (!opt.resume.empty()) {  // the interval is part of the run (it splits the movie): keep it
        CheckpointReader peek(opt.resume);
        try {
            peek.str();
            peek.str();
            peek.section("simulate.v2");
            peek.pod(checkpoint_every);
        } catch (const CheckpointError& e) {
            std::cerr << "impulse: " << (opt.out / "checkpoint.bin").string() << ": " << e.what() << "\n";
            return 2;
        }
    }
    const bool movie_parts = scene.output.movie && checkpoint_every > 0;
    std::int64_t frames_before = 0, pngs_before = 0, snapshot_waits = 0;
    std::int32_t movie_part = 0;
    auto part_name = [](std::int32_t k) {
        char b[32];
        std::snprintf(b, sizeof b, "movie.part%03d.mp4", static_cast<int>(k));
        return std::string(b);
    };
    auto start_sink = [&] {
        render::SinkOptions so;
        so.style = frame_style(scene.output);
        if (scene.output.movie) so.movie = opt.out / (movie_parts ? part_name(movie_part) : "movie.mp4");
        if (scene.output.frames) so.frames_dir = opt.out / "frames";
        so.frame_every = static_cast<int>(scene.output.frame_every);
        so.first_index = frames_before;
        so.video.fps = static_cast<int>(scene.output.fps);
        so.video.preset = scene.output.video_preset.c_str();  // scene outlives the sink
        so.video.crf = static_cast<int>(scene.output.video_crf);
        frame_queue.reopen();
        sink = std::make_unique<render::FrameSink>(scene_view(scene, eng.geometry()), so, frame_queue);
    };
    // Finishes the sink's part (all frames written, the movie part closed). Returns an error.
    int frame_width = 0, frame_height = 0;
    double render_seconds = 0;
    // Finishes the current sink and counts what it did, once (the sink is gone afterwards).
    auto finish_sink = [&]() -> std::string {
        if (!sink) return {};
        std::string err = sink->finish();
        frames_before += sink->frames();
        pngs_before += sink->png_frames();
        snapshot_waits += frame_queue.waits();
        render_seconds += sink->render_seconds();
        frame_width = sink->width();
        frame_height = sink->height();
        sink.reset();
        return err;
    };

    // Resuming: the state saved by a checkpoint of this scene, after the engine was built.
    CheckpointReader resume(opt.resume);
    std::int64_t done = 0;
    std::int64_t discarded = -1;  // collisions discarded, once the discard is over
    double energy = eng.kinetic_energy() + eng.potential_energy();
    if (!opt.resume.empty()) {
        try {
            resume.str();  // magic, already checked by read_checkpoint
            resume.str();  // the scene, already parsed by the caller
            resume.section("simulate.v2");
            resume.pod(checkpoint_every);
            resume.pod(done);
            resume.pod(discarded);
            resume.pod(energy);
            resume.pod(frames_before);
            resume.pod(pngs_before);
            resume.pod(movie_part);
            eng.load(resume);
        } catch (const CheckpointError& e) {
            std::cerr << "impulse: " << (opt.out / "checkpoint.bin").string() << ": " << e.what() << "\n";
            return 2;
        }
    }
    if (renders) {
        try {
            start_sink();
        } catch (const std::exception& e) {
            std::cerr << "impulse: cannot render frames: " << e.what()
                      << " (set output.movie = false and output.frames = false to run without)\n";
            return 1;
        }
        queues.push_back(&frame_queue);
    }
    std::unique_ptr<TrajectoryWriter> trajectory;
    if (scene.output.trajectory == "xyz") {
        trajectory = std::make_unique<TrajectoryWriter>(opt.out / "trajectory.xyz", eng.geometry(),
                                                        trajectory_queue);
        queues.push_back(&trajectory_queue);
    }
    std::unique_ptr<SnapshotObserver> snapper;
    if (!queues.empty()) {
        snapper = std::make_unique<SnapshotObserver>(
            scene.output.snapshot_every, queues, measure.get(),
            scene.output.colour_by == FrameColour::Impulse);
        observers.push_back(snapper.get());  // after the measurements: classes are fresh
    }
    if (!opt.resume.empty()) {
        try {
            for (Observer* o : observers) o->load(resume);
            resume.end();
        } catch (const CheckpointError& e) {
            std::cerr << "impulse: " << (opt.out / "checkpoint.bin").string() << ": " << e.what() << "\n";
            return 2;
        }
    }
    // Writes checkpoint.bin at a chunk boundary: the render pipeline is drained first (frames
    // written, the movie part closed) and a new part started after.
    auto write_checkpoint = [&] {
        const bool had_sink = sink != nullptr;
        if (auto err = finish_sink(); !err.empty()) throw InvariantError("rendering: " + err);
        if (had_sink) ++movie_part;
        CheckpointWriter w;
        w.str(kCheckpointMagic);
        w.str(scene_to_toml(scene));
        w.section("simulate.v2");
        w.pod(checkpoint_every);
        w.pod(done);
        w.pod(discarded);
        w.pod(energy);
        w.pod(frames_before);
        w.pod(pngs_before);
        w.pod(movie_part);
        eng.save(w);
        for (const Observer* o : observers) o->save(w);
        w.section("end");
        write_file_atomic(opt.out / "checkpoint.bin", w.bytes());
        if (renders) start_sink();
    };
    std::int64_t next_checkpoint = checkpoint_every > 0 ? (done / checkpoint_every + 1) * checkpoint_every : -1;

    // Chunks of whole windows, so the split into progress chunks never changes a result.
    const std::int64_t chunk = scene.analysis.window * 100;
    std::string error;
    Progress progress(opt.progress, "[run]", scene.run.events);
    const auto t_sim = std::chrono::steady_clock::now();
    // The energy watchdog, where nothing is re-injected (engine/observe/energy_watchdog.h).
    const bool injects = scene.scene.kind == SceneKind::Hopper && scene.hopper.sieve_reflect < 1;
    EnergyWatchdog watchdog(energy, dissipative(scene),
                            static_cast<double>(eng.size()) * scene.particles.mass * scene.particles.diameter *
                                scene.physics.gravity);
    auto check_energy = [&] {
        if (injects) return;
        watchdog.check(eng.kinetic_energy() + eng.potential_energy(), eng.kinetic_energy(), eng.time(),
                       eng.counts().collisions());
        energy = watchdog.energy();
    };
    try {
        auto after_chunk = [&] {
            check_energy();
            progress.update(done, eng.time());
            if (next_checkpoint > 0 && done >= next_checkpoint && done < scene.run.events && !interrupt_signal()) {
                write_checkpoint();
                while (next_checkpoint <= done) next_checkpoint += checkpoint_every;
            }
        };
        // The discard: whole chunks up to run.discard, then window by window until the time and
        // replacement criteria are met too (a window is the finest step that leaves results
        // unchanged by where the steps fall).
        auto discarding = [&] {
            return !discard_complete(scene.run, disks_leave(scene), done, eng.time(), eng.counts().sieve_exit, eng.size());
        };
        while (discarded < 0 && discarding() && done < scene.run.events && !interrupt_signal()) {
            const std::int64_t n = done < scene.run.discard ? std::min(chunk, scene.run.discard - done)
                                                            : scene.analysis.window;
            eng.run(n);
            done += n;
            after_chunk();
        }
        if (discarded < 0 && !interrupt_signal()) {
            if (discarding())
                throw InvariantError("the discard (run.discard, discard_time, discard_replacements) was not over after "
                                     "all run.events = " + std::to_string(scene.run.events) +
                                     " collisions, at simulated time " + format_double(eng.time()) +
                                     ": nothing was measured; raise run.events");
            discarded = done;
        }
        while (done < scene.run.events && !interrupt_signal()) {
            const std::int64_t n = std::min(chunk, scene.run.events - done);
            eng.run(n, observers);
            done += n;
            after_chunk();
        }
    } catch (const InvariantError& e) {  // StallError included
        error = e.what();
    } catch (const std::exception& e) {  // a checkpoint or movie part that cannot be written
        error = e.what();
    }
    const int signal = interrupt_signal();
    progress.finish();
    const double sim_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t_sim).count();

    const EventCounts& c = eng.counts();
    const std::int64_t collisions = c.collisions();
    Json s;
    s.add("completed", error.empty() && signal == 0);
    if (!error.empty()) s.add("error", error);
    s.add("interrupted", signal != 0);
    if (signal != 0) s.add("signal", signal);
    s
        .add("events", collisions)
        .add("discarded_events", discarded < 0 ? collisions : discarded)
        .add("sim_time", eng.time())
        .add("wall_seconds",
             std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count())
        .add("events_per_second", sim_seconds > 0 ? static_cast<double>(collisions) / sim_seconds : 0.0)
        .add("seed", scene.run.seed)
        .add("effects", eng.effects())
        .add("counts", counts_json(c))
        .add("regularised_fraction",
             collisions > 0 ? static_cast<double>(c.regularised) / static_cast<double>(collisions) : 0.0);
    if (flow) {
        const BlockedEstimate v = flow->flow_velocity();
        s.add("flow_velocity", v.value)
            .add("flow_velocity_error", v.error)
            .add("flow_velocity_error_converged", v.plateau)
            .add("flow_velocity_error_block", v.block_length * scene.analysis.window)
            .add("discharge_rate", flow->discharge_rate());
    }
    if (virial) {
        const BlockedEstimate z = virial->compressibility();
        s.add("compressibility", z.value)
            .add("compressibility_error", z.error)
            .add("collision_rate", virial->collision_rate())
            .add("virial_mean_impulse", virial->mean_impulse());
    }
    std::optional<MeasureResults> measured;
    if (measure) {
        measured = measure->results();
        write_measurements(*measured, scene, opt.out, s);
    }
    // Tested where a steady state is the point (a hopper flow, an elastic box; not a cooling
    // box) and the measured run has at least kStationarityWindows windows.
    const std::int64_t measured_windows = (collisions - (discarded < 0 ? collisions : discarded)) / scene.analysis.window;
    const bool steady_scene = scene.scene.kind == SceneKind::Hopper || !dissipative(scene);
    if ((flow || measure) && steady_scene && measured_windows >= kStationarityWindows) {
        std::string unsteady;
        s.add("stationarity", stationarity_json(flow.get(), measured ? &*measured : nullptr, unsteady));
        s.add("stationary", unsteady.empty());
        if (!unsteady.empty() && error.empty() && signal == 0)
            std::cerr << "impulse: warning: the measured run is not stationary (first against second half: "
                      << unsteady << "); discard more (run.discard_replacements) or run longer\n";
    }
    if (snapper) s.add("snapshots", snapper->taken());
    if (renders) {
        if (auto err = finish_sink(); !err.empty() && error.empty()) error = "rendering: " + err;
        if (movie_parts && error.empty()) {
            std::vector<std::filesystem::path> parts;
            for (std::int32_t k = 0; k <= movie_part; ++k) parts.push_back(opt.out / part_name(k));
            try {
                render::concat_movies(parts, opt.out / "movie.mp4");
                if (signal == 0)
                    for (const auto& part : parts) std::filesystem::remove(part);
            } catch (const std::exception& e) {
                error = std::string("joining the movie parts: ") + e.what();
            }
        }
        s.add("frames", frames_before)
            .add("frame_width", frame_width)
            .add("frame_height", frame_height)
            .add("snapshot_waits", snapshot_waits)
            .add("render_seconds", render_seconds);
        if (scene.output.movie) s.add("movie", "movie.mp4");
        if (scene.output.frames) s.add("png_frames", pngs_before);
    } else {
        s.add("frames", std::int64_t{0});
    }
    if (trajectory) {
        if (auto err = trajectory->finish(); !err.empty() && error.empty()) error = err;
        s.add("trajectory_waits", trajectory_queue.waits()).add("trajectory", "trajectory.xyz");
    }
    if (measure && scene.output.plots) {
        const MeasureResults& m = *measured;
        std::vector<std::pair<render::PlotSpec, std::filesystem::path>> plots;
        try {
            if (scene.analysis.impulses && !m.p_all.centre.empty() && m.disk_collisions > 0)
                plots.emplace_back(impulse_plot(m, scene.analysis.i_min, "P(I), " + plot_title(scene)),
                                   opt.out / "impulse.png");
            if (scene.analysis.clusters && m.s_max > 0)
                plots.emplace_back(cluster_plot(m, "clusters of frequent colliders, " + plot_title(scene)),
                                   opt.out / "clusters.png");
            write_plots(plots);
        } catch (const std::exception& e) {
            if (error.empty()) error = std::string("plots: ") + e.what();
        }
    }
    s.add("max_overlap", std::max(eng.max_overlap(), eng.measure_overlap()))
        .add("kinetic_energy", eng.kinetic_energy())
        .add("temperature", eng.temperature())
        .add("state_hash", hex64(eng.state_hash()));
    write_file_atomic(opt.out / "summary.json", s.str() + "\n");
    // A finished run needs its checkpoint no more; an interrupted one resumes from it.
    if (error.empty() && signal == 0 && checkpoint_every > 0) std::filesystem::remove(opt.out / "checkpoint.bin");

    if (!error.empty()) {
        std::cerr << "impulse: " << error << " (partial results in " << opt.out.string() << ")\n";
        return 1;
    }
    if (signal != 0) {
        std::cerr << "impulse: interrupted by signal " << signal << " after " << collisions
                  << " events; results so far in " << opt.out.string() << "\n";
        return 128 + signal;
    }
    return 0;
}

std::string read_checkpoint(const std::filesystem::path& dir, std::string& scene_toml, std::string& bytes) {
    const std::filesystem::path f = dir / "checkpoint.bin";
    std::error_code ec;
    const auto st = std::filesystem::status(f, ec);
    if (ec || !std::filesystem::exists(st))
        return f.string() + ": no checkpoint here (run with --checkpoint-every N to make one)";
    // Only a regular file, and only as many bytes as it has: /dev/zero would be read for ever.
    if (!std::filesystem::is_regular_file(st)) return f.string() + ": not a regular file";
    const std::uintmax_t size = std::filesystem::file_size(f, ec);
    std::ifstream in(f, std::ios::binary);
    if (ec || !in) return f.string() + ": cannot read the checkpoint";
    bytes.assign(static_cast<std::size_t>(size), '\0');
    in.read(bytes.data(), static_cast<std::streamsize>(size));
    if (static_cast<std::uintmax_t>(in.gcount()) != size) return f.string() + ": cannot read the checkpoint";
    try {
        CheckpointReader r(bytes);
        if (r.str() != kCheckpointMagic) return f.string() + ": not an impulse checkpoint (or another version)";
        scene_toml = r.str();
    } catch (const CheckpointError& e) {
        return f.string() + ": " + e.what();
    }
    return {};
}

}  // namespace impulse::cli
