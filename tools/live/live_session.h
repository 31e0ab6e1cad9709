// The session behind `impulse live`: one running engine with its statistics (since the last
// change of a parameter), a GL context for frames and plots, and the commands of the prompt.
// Used by the prompt/pipe loop (cmd_live.cpp) and the browser view (live_server.cpp); every call
// must come from the one thread that made the session (it owns the GL context).
#pragma once
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "canvas.h"
#include "check.h"
#include "checkpoint.h"
#include "disk_renderer.h"
#include "engine.h"
#include "run/figures.h"
#include "gl_context.h"
#include "run/interrupt.h"
#include "observe/flow.h"
#include "observe/measurements.h"
#include "run/output.h"
#include "run/results_io.h"
#include "run/simulate.h"
#include "run/scene_file.h"
#include "scene_keys.h"
#include "run/run_state.h"
#include "live/prompt.h"

namespace impulse::cli {

namespace fs = std::filesystem;

inline constexpr const char* kLiveMagic = "IMPULSE-LIVE-CHECKPOINT-1\n";

inline const char* kHelp =
    "commands (one per line; # starts a comment):\n"
    "  run [N]              simulate N collisions (default 10000); live.png follows\n"
    "  set KEY VALUE        change the running system: hopper.opening, hopper.sieve_reflect,\n"
    "                       physics.restitution, physics.gravity, physics.wall_tangential\n"
    "  stats                statistics since the last change: flow velocity, <I>, ratio, S_max ...\n"
    "  frame FILE.png       write the current state as a picture\n"
    "  plot FILE.png        write P(I) of the collisions since the last change (and FILE.svg)\n"
    "  save FILE            write a checkpoint of the running system\n"
    "  load FILE            continue from a checkpoint written by save\n"
    "  reset                restart the statistics\n"
    "  help                 this text\n"
    "  quit                 end the session (end of input does too)\n";

// The keys `set` takes (Engine::steer), for the prompt's completion.
inline const std::vector<std::string> kSteerableKeys{"hopper.opening", "hopper.sieve_reflect",
                                                     "physics.restitution", "physics.gravity",
                                                     "physics.wall_tangential"};
inline const std::vector<std::string> kLiveCommands{"run", "set", "stats", "frame", "plot", "save",
                                                    "load", "reset", "help", "quit", "exit"};

class LiveSession {
public:
    LiveSession(const SceneDef& scene, fs::path out) : out_(std::move(out)) { rebuild(scene); }

    // Returns false to end the session; throws std::runtime_error with a one-line message for a
    // bad command (nothing changed). What the command reports is appended to `reply`.
    bool execute(const std::string& line, std::string& reply) {
        reply_ = &reply;
        std::istringstream in(line);
        std::string cmd;
        if (!(in >> cmd) || cmd[0] == '#') return true;
        std::vector<std::string> args;
        for (std::string a; in >> a && a[0] != '#';) args.push_back(a);  // "# ..." comments out the rest
        // No word is longer than a path can be, so no error line quotes megabytes.
        for (const std::string& w : args)
            if (w.size() > 4096)
                throw std::runtime_error(cmd.substr(0, 100) + ": a word of " + std::to_string(w.size()) +
                                         " characters (at most 4096, the longest path)");
        auto need = [&](std::size_t n, const char* usage) {
            if (args.size() != n) throw std::runtime_error(std::string("usage: ") + usage);
        };
        if (cmd == "quit" || cmd == "exit") return false;
        if (cmd == "help") {
            say(kHelp);
        } else if (cmd == "run") {
            if (args.size() > 1) throw std::runtime_error("usage: run [N]");
            std::int64_t n = 10000;
            if (!args.empty()) n = parse_count(args[0]);
            run(n);
        } else if (cmd == "set") {
            need(2, "set KEY VALUE");
            // A misspelt key is unknown (with the nearest key that `set` takes), not a key that
            // cannot change.
            if (!find_scene_key(args[0]))
                throw std::runtime_error("set " + quoted_part(args[0]) + ": " + unknown_key_reason(args[0], kSteerableKeys));
            double v = 0;
            std::istringstream vs(args[1]);
            if (!(vs >> v) || !vs.eof() || !std::isfinite(v))
                throw std::runtime_error("set " + args[0] + ": expected a number, got '" + quoted_part(args[1]) + "'");
            if (auto err = engine_->steer(args[0], v); !err.empty()) throw std::runtime_error(err);
            reset_statistics();
            say("ok: " + args[0] + " = " + format_double(v) + "\n");
            write_live_image();
        } else if (cmd == "stats") {
            need(0, "stats");
            print_stats();
        } else if (cmd == "frame") {
            need(1, "frame FILE.png");
            render::Image img;
            draw(img);
            render::write_png(args[0], img);
            say("wrote " + args[0] + "\n");
        } else if (cmd == "plot") {
            need(1, "plot FILE.png");
            const MeasureResults m = measure_->results();
            if (m.disk_collisions == 0) throw std::runtime_error("plot: no collisions measured yet (run first)");
            // As a run's plots: the PNG and the same figure as SVG beside it.
            const render::PlotDrawing drawing =
                render::layout_plot(*canvas_, impulse_plot(m, engine_->scene().analysis.i_min, "P(I), live"));
            render::Image img;
            render::draw_plot(*canvas_, drawing, img);
            render::write_png(args[0], img);
            const std::string svg = std::filesystem::path(args[0]).replace_extension(".svg").string();
            write_file_atomic(svg, render::plot_svg(drawing));
            say("wrote " + args[0] + " and " + svg + "\n");
        } else if (cmd == "save") {
            need(1, "save FILE");
            CheckpointWriter w;
            w.str(kLiveMagic);
            w.str(scene_to_toml(engine_->scene()));
            engine_->save(w);
            w.section("end");
            write_file_atomic(args[0], w.bytes());
            say("saved " + args[0] + " at event " + std::to_string(engine_->counts().collisions()) + "\n");
        } else if (cmd == "load") {
            need(1, "load FILE");
            load(args[0]);
        } else if (cmd == "reset") {
            need(0, "reset");
            reset_statistics();
            say("statistics reset\n");
        } else {
            throw std::runtime_error("unknown command '" + quoted_part(cmd) + "' (try help)");
        }
        return true;
    }

    // For the browser view (live_server.cpp), all called on the simulation thread.
    // Runs n collisions without a report; live.png is left alone (the page asks for frames).
    void step(std::int64_t n) {
        std::vector<Observer*> obs{measure_.get()};
        if (engine_->scene().scene.kind == SceneKind::Hopper) obs.push_back(flow_.get());
        engine_->run(n, obs);
    }
    // The current state drawn (encode it with render::encode_png, on any thread).
    render::Image frame_image() {
        render::Image img;
        draw(img);
        return img;
    }
    // Statistics and parameters as one JSON object, with P(I) (since the last change) on 120 bins.
    Json stats_json() {
        const Engine& e = *engine_;
        const SceneDef& s = e.scene();
        const MeasureResults m = measure_->results();
        const BlockedEstimate v = flow_->flow_velocity();
        // A number that is not finite is null: so is what was not measured since the last change.
        constexpr double none = std::numeric_limits<double>::quiet_NaN();
        const bool flowed = flow_->measured_time() > 0, collided = m.disk_collisions > 0;
        Json j;
        j.add("event", e.counts().collisions())
            .add("time", e.time())
            .add("since_change", e.counts().collisions() - since_)
            .add("opening", s.hopper.opening)
            .add("sieve_reflect", s.hopper.sieve_reflect)
            .add("restitution", s.physics.restitution)
            .add("gravity", s.physics.gravity)
            .add("wall_tangential", s.physics.wall_tangential)
            .add("flow_velocity", flowed ? v.value : none)
            .add("flow_velocity_error", flowed ? v.error : none)
            .add("mean_impulse", collided ? m.mean_impulse : none)
            .add("ratio_peak_min", collided ? m.ratio.value : none)
            .add("ratio_error", collided ? m.ratio.error : none)
            .add("s_max", collided ? m.s_max : none)
            .add("frequent_fraction", collided ? m.frequent_fraction : none)
            .add("kinetic_energy", e.kinetic_energy());
        // P(I) merged into 120 bins of I/<I> in [0, 6] for the page's plot.
        std::vector<double> p(120, 0.0);
        std::vector<int> n(120, 0);
        for (std::size_t k = 0; k < m.p_all.centre.size() && k < m.p_all.density.size(); ++k) {
            const int b = static_cast<int>(m.p_all.centre[k] / 0.05);
            if (b >= 0 && b < 120) {
                p[b] += m.p_all.density[k];
                ++n[b];
            }
        }
        nlohmann::ordered_json p_i = nlohmann::ordered_json::array();
        for (int b = 0; b < 120; ++b) {
            const double x = n[b] ? p[b] / n[b] : 0.0;
            p_i.push_back(std::isfinite(x) ? nlohmann::ordered_json(x) : nlohmann::ordered_json(nullptr));
        }
        j.add("p_i", p_i);
        // What `set` takes, with its value now and its unit and help from the scene-key table:
        // the page makes its controls from this list.
        nlohmann::ordered_json steerable = nlohmann::ordered_json::array();
        for (const std::string& key : kSteerableKeys) {
            const SceneKey* k = find_scene_key(key);
            if (!k) continue;
            steerable.push_back({{"key", key}, {"value", std::stod(k->get(s))}, {"unit", k->unit}, {"help", k->help}});
        }
        j.add("steerable", steerable);
        return j;
    }
    // A one-line progress of `run N` on stderr, redrawn in place (a terminal session, not -q).
    void show_progress(bool on) { progress_ = on; }
    bool hopper() const { return engine_->scene().scene.kind == SceneKind::Hopper; }
    std::int64_t event() const { return engine_->counts().collisions(); }
    double time() const { return engine_->time(); }
    double flow_velocity() const { return flow_->flow_velocity().value; }

private:
    static std::int64_t parse_count(const std::string& s) {
        char* end = nullptr;
        const double v = std::strtod(s.c_str(), &end);
        if (end == s.c_str() || *end || !(v >= 1) || v > 1e12 || v != std::floor(v))
            throw std::runtime_error("run: N must be a whole number of collisions in [1, 1e12], not '" + quoted_part(s) + "'");
        return static_cast<std::int64_t>(v);
    }

    void rebuild(const SceneDef& scene) {
        engine_ = std::make_unique<Engine>(scene);
        if (!gl_) {
            gl_ = std::make_unique<render::GlContext>();
            canvas_ = std::make_unique<render::Canvas>();
        }
        reset_statistics();
    }

    void reset_statistics() {
        const SceneDef& s = engine_->scene();
        // The run's own analysis settings (one place: simulate.cpp's measure_config); a live
        // session has no planned length, so nothing is reserved for it.
        MeasureConfig mc = measure_config(s);
        mc.expected_collisions = 0;
        measure_ = std::make_unique<Measurements>(mc, engine_->size());
        const double top = engine_->geometry().funnel_top;
        flow_ = std::make_unique<FlowObserver>(top + s.analysis.flow_window_bottom, top + s.analysis.flow_window_top);
        since_ = engine_->counts().collisions();
        renderer_.reset();  // the walls may have moved
    }

    void run(std::int64_t n) {
        const auto t0 = std::chrono::steady_clock::now();
        auto last_image = t0;
        const std::int64_t window = engine_->scene().analysis.window;
        std::vector<Observer*> obs{measure_.get()};
        if (engine_->scene().scene.kind == SceneKind::Hopper) obs.push_back(flow_.get());
        std::int64_t done = 0;
        auto last_progress = t0;
        bool drawn = false;
        // SIGTERM ends the run (and the session); Ctrl-C on a terminal session only the run.
        auto stopped = [] { return interrupt_signal() != 0 || prompt_sigint(); };
        while (done < n && !stopped()) {
            const std::int64_t k = std::min(window, n - done);
            engine_->run(k, obs);
            done += k;
            const auto now = std::chrono::steady_clock::now();
            if (now - last_image > std::chrono::milliseconds(100)) {
                write_live_image();
                last_image = now;
            }
            // At most 4 times a second, after the first quarter second: short runs draw nothing.
            if (progress_ && now - last_progress > std::chrono::milliseconds(250)) {
                const double s = std::chrono::duration<double>(now - t0).count();
                std::fprintf(stderr, "\rrun: %lld/%lld collisions (%.0f%%), %.3g collisions/s \033[K",
                             static_cast<long long>(done), static_cast<long long>(n), 100.0 * static_cast<double>(done) / static_cast<double>(n),
                             static_cast<double>(done) / s);
                std::fflush(stderr);
                last_progress = now;
                drawn = true;
            }
        }
        if (drawn) std::fputs("\r\033[K", stderr);  // the reply takes its place
        write_live_image();
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        sayf("ran %lld collisions: event %lld, t = %.3f (%.3g collisions/s)%s\n", static_cast<long long>(done),
             static_cast<long long>(engine_->counts().collisions()), engine_->time(),
             s > 0 ? static_cast<double>(done) / s : 0.0, stopped() ? ", interrupted" : "");
    }

    void draw(render::Image& img) {
        if (!renderer_) {
            render::SceneView v;
            v.lo = engine_->geometry().lo;
            v.hi = engine_->geometry().hi;
            v.walls = engine_->geometry().walls;
            v.periodic = engine_->geometry().periodic;
            v.diameter = engine_->scene().particles.diameter;
            render::FrameStyle st;
            st.height = static_cast<int>(engine_->scene().output.height);
            st.width = static_cast<int>(engine_->scene().output.width);
            renderer_ = std::make_unique<render::DiskRenderer>(v, st);
        }
        Snapshot snap = engine_->snapshot(engine_->counts().collisions());
        measure_->classify(snap);
        renderer_->draw(*canvas_, snap, img);
    }

    void write_live_image() {
        render::Image img;
        draw(img);
        render::write_png(out_ / "live.png", img);
    }

    void print_stats() {
        const Engine& e = *engine_;
        const SceneDef& s = e.scene();
        const MeasureResults m = measure_->results();
        sayf("event %lld, t = %.4f, %lld collisions since the last change\n",
                    static_cast<long long>(e.counts().collisions()), e.time(),
                    static_cast<long long>(e.counts().collisions() - since_));
        if (s.scene.kind == SceneKind::Hopper) {
            const BlockedEstimate v = flow_->flow_velocity();
            sayf("parameters: opening %g, sieve_reflect %g, restitution %g, gravity %g, wall_tangential %g\n",
                        s.hopper.opening, s.hopper.sieve_reflect, s.physics.restitution, s.physics.gravity,
                        s.physics.wall_tangential);
            if (flow_->measured_time() > 0 && std::isfinite(v.value))
                sayf("flow_velocity %.4f +- %.4f\ndischarge_rate %.4f\n", v.value, v.error, flow_->discharge_rate());
            else
                say("flow_velocity not measured yet\ndischarge_rate not measured yet\n");
        }
        // Nothing measured since the last change (a load, a set, reset, or no run yet): say so,
        // rather than print the empty estimators' zeros as if they were results.
        if (m.disk_collisions > 0) {
            sayf("mean_impulse %.5g\nratio_peak_min %.4g +- %.3g\ns_max %.4g +- %.3g\nfrequent_fraction %.4f\n",
                 m.mean_impulse, m.ratio.value, m.ratio.error, m.s_max, m.s_max_error, m.frequent_fraction);
        } else {
            for (const char* name : {"mean_impulse", "ratio_peak_min", "s_max", "frequent_fraction"})
                say(std::string(name) + " not measured yet\n");
        }
        sayf("kinetic_energy %.6g\nmax_overlap %.3g\n", e.kinetic_energy(), e.max_overlap());
    }

    void load(const std::string& file) {
        std::string bytes;  // a regular file within a checkpoint's bound: not a FIFO or /dev/zero
        if (auto err = read_bounded_file(file, kMaxCheckpointBytes, "a checkpoint", "4 GiB", bytes); !err.empty())
            throw std::runtime_error("load: " + err);
        if (bytes.empty()) throw std::runtime_error("load: " + file + " is empty");
        try {
            CheckpointReader r(bytes);
            if (r.str() != kLiveMagic) throw std::runtime_error("load: " + file + " is not a live checkpoint");
            const SceneResult sr = load_scene_text(r.str(), file);
            if (!sr.error.empty()) throw std::runtime_error("load: " + sr.error);
            auto e = std::make_unique<Engine>(sr.scene);
            e->load(r);
            r.end();
            engine_ = std::move(e);
            reset_statistics();
        } catch (const CheckpointError& err) {
            throw std::runtime_error("load: " + file + ": " + err.what());
        }
        say("loaded " + file + " at event " + std::to_string(engine_->counts().collisions()) + "\n");
        write_live_image();
    }

    void say(const std::string& text) {
        if (reply_) *reply_ += text;
    }
    template <class... A>
    void sayf(const char* format, A... a) {
        char b[512];
        std::snprintf(b, sizeof b, format, a...);
        say(b);
    }

    std::string* reply_ = nullptr;
    fs::path out_;
    std::unique_ptr<Engine> engine_;
    std::unique_ptr<Measurements> measure_;
    std::unique_ptr<FlowObserver> flow_;
    std::unique_ptr<render::GlContext> gl_;
    std::unique_ptr<render::Canvas> canvas_;
    std::unique_ptr<render::DiskRenderer> renderer_;
    std::int64_t since_ = 0;
    bool progress_ = false;
};

}  // namespace impulse::cli
