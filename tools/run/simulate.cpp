#include "run/simulate.h"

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
#include "run/output.h"
#include "run/interrupt.h"
#include "run/progress.h"
#include "run/provenance.h"
#include "run/trajectory.h"
#include "run/figures.h"
#include "frame_sink.h"
#include "video.h"
#include "checkpoint.h"
#include "observe/snapshots.h"
#include "run/run_state.h"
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
// A file that cannot be written (a full disk) does not stop the others: the first failure goes
// into `error`.
void write_measurements(const MeasureResults& m, const SceneDef& scene,
                        const std::filesystem::path& out, Json& s, std::string& error) {
    auto write_file = [&](const std::filesystem::path& path, const std::string& content) {
        try {
            write_file_atomic(path, content);
        } catch (const std::exception& e) {
            if (error.empty()) error = e.what();
        }
    };
    if (scene.analysis.impulses) {
        if (!m.p_all.centre.empty())
            write_file(out / "impulse.csv",
                              histogram_csv("i", {"all", "frequent", "rare", "mixed"},
                                            {&m.p_all, &m.p_frequent, &m.p_rare, &m.p_mixed}));
        if (!m.p_wall.centre.empty())
            write_file(out / "impulse_wall.csv", histogram_csv("i", {"wall"}, {&m.p_wall}));
        if (!m.p_every.centre.empty())
            write_file(out / "impulse_every.csv", histogram_csv("i", {"every"}, {&m.p_every}));
        if (!m.speed_all.centre.empty())
            write_file(out / "velocity.csv",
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
        if (m.disk_collisions == 0)  // nothing measured (a run that ended in its discard): null, not 0
            s.set_null({"mean_impulse", "mean_impulse_error", "ratio_peak_min", "ratio_error", "i_peak", "small_impulse_slope",
                        "small_impulse_slope_error", "ratio_peak_min_frequent", "ratio_peak_min_rare", "mean_wall_impulse",
                        "mean_approach_speed", "impulse_fraction_below", "speed_fit"});
        // Not measured either: an error too few samples gave none (0), a ratio without P(I_min), a
        // slope without an impulse in its range.
        if (!(m.mean_impulse_error > 0)) s.set_null({"mean_impulse_error"});
        if (!(m.ratio.p_min > 0)) s.set_null({"ratio_peak_min", "ratio_error"});
        if (!(m.ratio.error > 0)) s.set_null({"ratio_error"});
        if (!(m.small_slope_error > 0)) s.set_null({"small_impulse_slope", "small_impulse_slope_error"});
        if (!(m.ratio_frequent.p_min > 0)) s.set_null({"ratio_peak_min_frequent"});
        if (!(m.ratio_rare.p_min > 0)) s.set_null({"ratio_peak_min_rare"});
    }
    s.add("tau_bar", m.tau_bar).add("frequent_fraction", m.frequent_fraction);
    if (!(m.tau_bar > 0)) s.set_null({"tau_bar", "frequent_fraction"});  // no window measured
    if (scene.analysis.clusters) {
        std::string csv = "s,count,p\n";
        double n = 0;
        for (std::size_t k = 1; k < m.cluster_count.size(); ++k) n += static_cast<double>(m.cluster_count[k]);
        for (std::size_t k = 1; k < m.cluster_count.size(); ++k)
            csv += std::to_string(k) + "," + std::to_string(m.cluster_count[k]) + "," +
                   format_double(n > 0 ? static_cast<double>(m.cluster_count[k]) / n : 0.0) + "\n";
        write_file(out / "clusters.csv", csv);
        s.add("mean_cluster_size", m.mean_cluster)
            .add("s_max", m.s_max)
            .add("s_max_error", m.s_max_error)
            .add("s_max_error_converged", m.s_max_error_plateau)
            .add("cluster_aspect", m.cluster_aspect)
            .add("aspect_clusters", m.aspect_clusters);
        if (n == 0) s.set_null({"mean_cluster_size", "s_max", "s_max_error", "cluster_aspect"});  // no cluster seen
        if (!(m.s_max_error > 0)) s.set_null({"s_max_error"});  // too few samples for an error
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

namespace {

// The resolved scene as written beside the results.
std::string resolved_toml(const SceneDef& scene) {
    return "# impulse: every parameter of this run as used; `impulse run` on this file reproduces it.\n" +
           scene_to_toml(scene);
}

std::string read_small_file(const std::filesystem::path& p, bool& ok) {
    std::error_code ec;
    ok = false;
    if (!std::filesystem::is_regular_file(p, ec) || std::filesystem::file_size(p, ec) > (1u << 20) || ec) return {};
    std::ifstream in(p, std::ios::binary);
    std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    ok = !in.bad();
    return s;
}

// A checkpoint resumes only in the folder of the run that wrote it: the folder's run.id, its
// scene.resolved.toml (the scene and seed) and its movie parts must be what the checkpoint says.
std::string check_run_folder(const std::filesystem::path& dir, const SceneDef& scene, const RunProgress& p) {
    const std::string where = (dir / "checkpoint.bin").string() + ": ";
    bool ok = false;
    std::string id = read_small_file(dir / kRunIdFile, ok);
    while (!id.empty() && (id.back() == '\n' || id.back() == '\r')) id.pop_back();
    if (!ok)
        return where + "this folder has no " + kRunIdFile + ": the checkpoint is not of a run made here";
    if (id != run_id_text(p.run_id))
        return where + "written by run " + run_id_text(p.run_id) + ", but this folder holds run " +
               (id.size() == 16 ? id : std::string("(unreadable run.id)")) +
               ": a checkpoint resumes only in the folder of its own run";
    if (without_comment_lines(read_small_file(dir / "scene.resolved.toml", ok)) != without_comment_lines(resolved_toml(scene)) || !ok)
        return where + "its scene (size, seed or another key) differs from this folder's scene.resolved.toml: "
                       "not this folder's run";
    for (std::size_t k = 0; k < p.parts.size(); ++k) {
        const PartDigest d = file_digest(dir / movie_part_name(static_cast<std::int32_t>(k)));
        if (d.size != p.parts[k].size || d.hash != p.parts[k].hash)
            return where + movie_part_name(static_cast<std::int32_t>(k)) +
                   " is missing or not the part this run wrote: the movie cannot be resumed";
    }
    return {};
}

// A reserve of disk space for summary.json, taken before the run and given back just before the
// summary is written: a disk that filled up during the run still takes the summary.
constexpr std::size_t kSummaryReserve = 64 << 10;
constexpr const char* kReserveFile = ".summary.reserve";

void take_reserve(const std::filesystem::path& dir) {
    std::error_code ec;
    {
        std::ofstream f(dir / kReserveFile, std::ios::binary | std::ios::trunc);
        const std::string zeros(kSummaryReserve, '\0');
        f.write(zeros.data(), static_cast<std::streamsize>(zeros.size()));
        f.flush();
        if (f) return;
    }
    std::filesystem::remove(dir / kReserveFile, ec);  // best effort: no reserve, then
}

}  // namespace

int simulate(const SceneDef& scene, const SimulateOptions& opt) {
    const auto t_start = std::chrono::steady_clock::now();
    // First of all: a signal during set-up (the GL context and the encoder take a while,
    // under the sanitizers most of a second) must still end in a summary marked interrupted.
    install_interrupt_handlers();
    // Everything that can refuse the run is checked before the output folder is created or
    // anything in it is touched: the scene, the options, and a checkpoint to resume from.
    const bool resuming = !opt.resume.empty();
    if ((opt.checkpoint_every > 0 || resuming) && scene.output.trajectory != "none") {
        std::cerr << "impulse: output.trajectory cannot be combined with checkpoints yet (the "
                     "trajectory file is not resumable)\n";
        return 2;
    }
    std::unique_ptr<Engine> engine;
    try {
        engine = std::make_unique<Engine>(scene);
    } catch (const ValidationFailure& f) {
        std::cerr << "impulse: " << f.error.message() << "\n";
        return 2;
    }
    Engine& eng = *engine;
    // Snapshots only when something consumes them (what a scene does not ask for costs nothing):
    // the renderer (movie, frames) and the trajectory writer, each through its own bounded queue.
    BoundedQueue<Snapshot> frame_queue(16), trajectory_queue(16);
    std::vector<BoundedQueue<Snapshot>*> queues;
    const bool renders = scene.output.movie || scene.output.frames;
    if (renders) queues.push_back(&frame_queue);
    if (scene.output.trajectory == "xyz") queues.push_back(&trajectory_queue);
    RunObservers obs = make_observers(scene, eng, queues);
    std::vector<Observer*>& observers = obs.list;
    FlowObserver* flow = obs.flow.get();
    VirialObserver* virial = obs.virial.get();
    Measurements* measure = obs.measure.get();
    SnapshotObserver* snapper = obs.snapper.get();

    // With checkpoints the movie is made in parts, one per checkpoint interval, joined at the end:
    // a resumed run then rebuilds exactly the parts an uninterrupted one makes. The interval is
    // part of the run (it splits the movie): a resumed run keeps its own.
    RunProgress progress_state;
    RunProgress& st = progress_state;
    st.checkpoint_every = opt.checkpoint_every;
    st.energy = eng.kinetic_energy() + eng.potential_energy();
    if (resuming) {
        try {
            CheckpointReader in(opt.resume);
            read_checkpoint_state(in, scene, scene.output.movie, st, eng, observers);
        } catch (const CheckpointError& e) {
            std::cerr << "impulse: " << (opt.out / "checkpoint.bin").string() << ": " << e.what() << "\n";
            return 2;
        }
        if (auto err = check_run_folder(opt.out, scene, st); !err.empty()) {
            std::cerr << "impulse: " << err << "\n";
            return 2;
        }
    }
    if (auto err = make_output_dir(opt.out); !err.empty()) {
        std::cerr << "impulse: " << err << "\n";
        return 2;
    }
    const std::int64_t checkpoint_every = st.checkpoint_every;
    std::int64_t& done = st.done;
    std::int64_t& discarded = st.discarded;
    double& energy = st.energy;
    std::int64_t& frames_before = st.frames_before;
    std::int64_t& pngs_before = st.pngs_before;
    std::int32_t& movie_part = st.movie_part;
    std::int64_t snapshot_waits = 0;
    const bool movie_parts = scene.output.movie && checkpoint_every > 0;
    try {
        // A new run that makes checkpoints gets its identity, which its checkpoints carry.
        if (!resuming && checkpoint_every > 0) {
            st.run_id = new_run_id();
            write_file_atomic(opt.out / kRunIdFile, run_id_text(st.run_id) + "\n");
        }
        if (!resuming) write_file_atomic(opt.out / "scene.resolved.toml", provenance_comments() + resolved_toml(scene));
    } catch (const std::exception& e) {
        std::cerr << "impulse: " << e.what() << "\n";
        return 1;
    }
    take_reserve(opt.out);

    std::unique_ptr<render::FrameSink> sink;
    auto start_sink = [&] {
        render::SinkOptions so;
        so.style = frame_style(scene.output);
        if (scene.output.movie) so.movie = opt.out / (movie_parts ? movie_part_name(movie_part) : "movie.mp4");
        if (scene.output.frames) so.frames_dir = opt.out / "frames";
        so.frame_every = static_cast<int>(scene.output.frame_every);
        so.first_index = frames_before;
        so.video.fps = static_cast<int>(scene.output.fps);
        so.video.preset = scene.output.video_preset.c_str();  // scene outlives the sink
        so.video.crf = static_cast<int>(scene.output.video_crf);
        frame_queue.reopen();
        sink = std::make_unique<render::FrameSink>(scene_view(scene, eng.geometry()), so, frame_queue);
    };
    int frame_width = 0, frame_height = 0;
    double render_seconds = 0;
    // Finishes the current sink (all frames written, the movie part closed) and counts what it
    // did, once (the sink is gone afterwards). Returns an error.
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
    if (renders) {
        try {
            start_sink();
        } catch (const std::exception& e) {
            std::error_code ec;
            std::filesystem::remove(opt.out / kReserveFile, ec);
            std::cerr << "impulse: cannot render frames: " << e.what()
                      << " (set output.movie = false and output.frames = false to run without)\n";
            return 1;
        }
    }
    std::unique_ptr<TrajectoryWriter> trajectory;
    if (scene.output.trajectory == "xyz")
        trajectory = std::make_unique<TrajectoryWriter>(opt.out / "trajectory.xyz", eng.geometry(),
                                                        trajectory_queue);
    // Writes checkpoint.bin at a chunk boundary: the render pipeline is drained first (frames
    // written, the movie part closed, its digest taken) and a new part started after.
    auto write_checkpoint = [&] {
        const bool had_sink = sink != nullptr;
        if (auto err = finish_sink(); !err.empty()) throw InvariantError("rendering: " + err);
        if (had_sink) {
            if (movie_parts) st.parts.push_back(file_digest(opt.out / movie_part_name(movie_part)));
            ++movie_part;
        }
        write_file_atomic(opt.out / "checkpoint.bin", checkpoint_bytes(scene_to_toml(scene), st, eng, observers));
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
    // Every output after the run is written even when one fails (a full disk, a file size
    // limit): the first failure becomes the run's error, and summary.json, written last into the
    // space reserved for it, says so.
    auto attempt = [&](const char* what, auto&& f) {
        try {
            f();
        } catch (const std::exception& e) {
            if (error.empty()) error = std::string(what) + e.what();
        }
    };
    Json s;  // the summary's fields after the status ones (completed, error, interrupted, signal)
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
            .add_measured("flow_velocity_error", v.error, v.error > 0)  // 0: too few windows for one
            .add("flow_velocity_error_converged", v.plateau)
            .add("flow_velocity_error_block", v.block_length * scene.analysis.window)
            .add("discharge_rate", flow->discharge_rate());
    }
    if (virial) {
        const BlockedEstimate z = virial->compressibility();
        s.add("compressibility", z.value)
            .add_measured("compressibility_error", z.error, z.error > 0)
            .add("collision_rate", virial->collision_rate())
            .add("virial_mean_impulse", virial->mean_impulse());
    }
    if (discarded < 0) s.set_null({"flow_velocity", "flow_velocity_error", "discharge_rate", "compressibility",
                                   "compressibility_error", "collision_rate", "virial_mean_impulse"});  // nothing measured
    std::optional<MeasureResults> measured;
    if (measure) {
        measured = measure->results();
        write_measurements(*measured, scene, opt.out, s, error);
    }
    // Tested where a steady state is the point (a hopper flow, an elastic box; not a cooling
    // box) and the measured run has at least kStationarityWindows windows.
    const std::int64_t measured_windows = (collisions - (discarded < 0 ? collisions : discarded)) / scene.analysis.window;
    const bool steady_scene = scene.scene.kind == SceneKind::Hopper || !dissipative(scene);
    if ((flow || measure) && steady_scene && measured_windows >= kStationarityWindows) {
        std::string unsteady;
        s.add("stationarity", stationarity_json(flow, measured ? &*measured : nullptr, unsteady));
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
            for (std::int32_t k = 0; k <= movie_part; ++k) parts.push_back(opt.out / movie_part_name(k));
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
        attempt("plots: ", [&] {
            if (scene.analysis.impulses && !m.p_all.centre.empty() && m.disk_collisions > 0)
                plots.emplace_back(impulse_plot(m, scene.analysis.i_min, "P(I), " + plot_title(scene)),
                                   opt.out / "impulse.png");
            if (scene.analysis.clusters && m.s_max > 0)
                plots.emplace_back(cluster_plot(m, "clusters of frequent colliders, " + plot_title(scene)),
                                   opt.out / "clusters.png");
            write_plots(plots);
        });
    }
    s.add("max_overlap", std::max(eng.max_overlap(), eng.measure_overlap()))
        .add("kinetic_energy", eng.kinetic_energy())
        .add("temperature", eng.temperature())
        .add("state_hash", hex64(eng.state_hash()));
    // The status goes first, and is decided last: after every output above was written.
    Json summary;
    summary.add("completed", error.empty() && signal == 0);
    if (!error.empty()) summary.add("error", error);
    summary.add("interrupted", signal != 0);
    if (signal != 0) summary.add("signal", signal);
    summary.append(s).add("provenance", provenance_json());
    std::error_code ec;
    std::filesystem::remove(opt.out / kReserveFile, ec);
    std::string summary_error;
    try {
        write_file_atomic(opt.out / "summary.json", summary.str() + "\n");
    } catch (const std::exception& e) {
        summary_error = e.what();
    }
    // A finished run needs its checkpoint no more; an interrupted one resumes from it.
    if (error.empty() && summary_error.empty() && signal == 0 && checkpoint_every > 0) {
        std::filesystem::remove(opt.out / "checkpoint.bin", ec);
        std::filesystem::remove(opt.out / kRunIdFile, ec);
    }

    if (!error.empty() || !summary_error.empty()) {
        std::cerr << "impulse: " << (error.empty() ? summary_error : error);
        if (summary_error.empty()) std::cerr << " (partial results in " << opt.out.string() << ")\n";
        else if (!error.empty()) std::cerr << "; and no summary: " << summary_error << "\n";
        else std::cerr << "\n";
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
    // It is read whole (the checksum covers all of it): a bound first. A checkpoint holds the
    // disks (about 100 bytes each), the fixed-size statistics (about 20 MB) and a line per movie
    // part, so 4 GiB is room for some 4e7 disks.
    constexpr std::uintmax_t kMaxCheckpoint = std::uintmax_t{4} << 30;
    if (!ec && size > kMaxCheckpoint)
        return f.string() + ": " + std::to_string(size) + " bytes; a checkpoint is at most 4 GiB (this is not one)";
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
