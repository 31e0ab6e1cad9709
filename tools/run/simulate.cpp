#include "run/simulate.h"

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>

#include "check.h"
#include "checkpoint.h"
#include "engine.h"
#include "observe/energy_watchdog.h"
#include "run/interrupt.h"
#include "run/output.h"
#include "run/progress.h"
#include "run/provenance.h"
#include "run/results_io.h"
#include "run/run_state.h"
#include "run/stage.h"
#include "scene_keys.h"

namespace impulse::cli {

namespace {

// Continues from the checkpoint's bytes (engine, observers, progress), once the folder is found
// to be that run's. Returns an error message, empty on success.
// With `extend` the bytes are final.bin, a finished run's state at its last collision, and the
// scene is that run's with more run.events: the folder is checked against the finished run's
// scene (the same with run.events = the collisions done).
std::string resume(const SimulateOptions& opt, const RunContext& ctx, const Pipeline& pipe) {
    const char* file = opt.extend ? kFinalStateFile : "checkpoint.bin";
    try {
        CheckpointReader in(opt.resume);
        read_checkpoint_state(in, ctx.scene, ctx.progress, ctx.engine, pipe.observers(),
                              pipe.sections());
    } catch (const CheckpointError& e) {
        return (opt.out / file).string() + ": " + e.what();
    }
    ctx.progress.resumed = true;
    SceneDef finished = ctx.scene;
    if (opt.extend) {
        if (ctx.progress.done >= ctx.scene.run.events || ctx.progress.discarded < 0)
            return (opt.out / file).string() + ": the run did " + std::to_string(ctx.progress.done) +
                   " collisions; --events (the new total) must be more";
        finished.run.events = ctx.progress.done;
    }
    if (auto err = check_run_folder(opt.out, finished, ctx.progress, file); !err.empty()) return err;
    // Each stage's files as its section says (the movie parts, the trajectory so far).
    for (const CheckpointSection* s : pipe.sections())
        if (auto err = s->check_folder(opt.out); !err.empty()) return (opt.out / file).string() + ": " + err;
    return {};
}

// The folder's own files, written before the run. Throws on failure.
void prepare_folder(const RunContext& ctx, const Pipeline& pipe, bool resuming, bool extend) {
    // An extended run turns its final state into the checkpoint a longer run writes at that
    // collision (the scene with the new run.events), first: from here on it is that run resumed,
    // and an interruption resumes with --resume as any other.
    // A run without checkpoints has none to turn it into: stopped, it is lost as any such run.
    if (extend) {
        if (ctx.progress.checkpoint_every > 0)
            write_file_atomic(ctx.out / "checkpoint.bin",
                              checkpoint_bytes(scene_to_toml(ctx.scene), ctx.progress, ctx.engine, pipe.observers(),
                                               pipe.const_sections()));
        write_file_atomic(ctx.out / "scene.resolved.toml", provenance_comments() + resolved_toml(ctx.scene));
        std::error_code ec;
        std::filesystem::remove(ctx.out / kFinalStateFile, ec);
        return;
    }
    // A new run that makes checkpoints gets its identity, which its checkpoints carry.
    if (!resuming && ctx.progress.checkpoint_every > 0) {
        ctx.progress.run_id = new_run_id();
        write_file_atomic(ctx.out / kRunIdFile, run_id_text(ctx.progress.run_id) + "\n");
    }
    if (!resuming) write_file_atomic(ctx.out / "scene.resolved.toml", provenance_comments() + resolved_toml(ctx.scene));
}

// The event loop, in chunks of whole windows (so the split into progress chunks never changes a
// result): the discard, then the measured run with the observers. Between chunks: the energy
// watchdog, the progress line and the checkpoints. Sets the end's error, signal and sim_seconds.
void run_events(const RunContext& ctx, Pipeline& pipe, const SimulateOptions& opt, RunEnd& end) {
    const bool progress_line = opt.progress;
    const SceneDef& scene = ctx.scene;
    Engine& eng = ctx.engine;
    RunProgress& st = ctx.progress;
    const std::int64_t checkpoint_every = st.checkpoint_every;
    std::int64_t next_checkpoint = checkpoint_every > 0 ? (st.done / checkpoint_every + 1) * checkpoint_every : -1;
    // Writes checkpoint.bin at a chunk boundary, each stage's output brought to a resumable state.
    auto write_checkpoint = [&] {
        pipe.before_checkpoint(ctx);
        write_file_atomic(ctx.out / "checkpoint.bin",
                          checkpoint_bytes(scene_to_toml(scene), st, eng, pipe.observers(), pipe.const_sections()));
        pipe.after_checkpoint(ctx);
    };
    const std::int64_t chunk = scene.analysis.window * 100;
    Progress progress(progress_line, "[run]", scene.run.events);
    const auto t_sim = std::chrono::steady_clock::now();
    // The energy watchdog, where nothing is re-injected (engine/observe/energy_watchdog.h).
    const bool injects = scene.scene.kind == SceneKind::Hopper && scene.hopper.sieve_reflect < 1;
    EnergyWatchdog watchdog(st.energy, dissipative(scene),
                            static_cast<double>(eng.size()) * scene.particles.mass * scene.particles.diameter *
                                scene.physics.gravity);
    auto check_energy = [&] {
        if (injects) return;
        watchdog.check(eng.kinetic_energy() + eng.potential_energy(), eng.kinetic_energy(), eng.time(),
                       eng.counts().collisions());
        st.energy = watchdog.energy();
    };
    // Test only: IMPULSE_TEST_FAULT=KIND:N (overlap, outside, nonfinite, energy) breaks the
    // engine's state after the first chunk that ends at or past collision N, so that the tests
    // see each watchdog stop a real run (Engine::inject_test_fault). Read here, once; the event
    // loop never looks at it. Unset, as for every user, it does nothing.
    std::optional<Engine::TestFault> fault;
    std::int64_t fault_at = 0;
    if (const char* f = std::getenv("IMPULSE_TEST_FAULT")) {
        const std::string text = f;
        const auto colon = text.find(':');
        const std::string kind = text.substr(0, colon);
        fault_at = colon == std::string::npos ? 0 : std::atoll(text.c_str() + colon + 1);
        if (kind == "overlap") fault = Engine::TestFault::Overlap;
        else if (kind == "outside") fault = Engine::TestFault::Outside;
        else if (kind == "nonfinite") fault = Engine::TestFault::NonFinite;
        else if (kind == "energy") fault = Engine::TestFault::EnergyRise;
    }
    try {
        auto after_chunk = [&] {
            check_energy();
            if (fault && st.done >= fault_at) {
                if (!eng.inject_test_fault(*fault)) throw InvariantError("IMPULSE_TEST_FAULT: not possible in this scene");
                fault.reset();
            }
            progress.update(st.done, eng.time());
            if (next_checkpoint > 0 && st.done >= next_checkpoint && st.done < scene.run.events && !interrupt_signal()) {
                write_checkpoint();
                while (next_checkpoint <= st.done) next_checkpoint += checkpoint_every;
            }
        };
        // The discard: whole chunks up to run.discard, then window by window until the time and
        // replacement criteria are met too (a window is the finest step that leaves results
        // unchanged by where the steps fall).
        auto discarding = [&] {
            return !discard_complete(scene.run, disks_leave(scene), st.done, eng.time(), eng.counts().sieve_exit, eng.size());
        };
        while (st.discarded < 0 && discarding() && st.done < scene.run.events && !interrupt_signal()) {
            const std::int64_t n = st.done < scene.run.discard ? std::min(chunk, scene.run.discard - st.done)
                                                               : scene.analysis.window;
            eng.run(n);
            st.done += n;
            after_chunk();
        }
        if (st.discarded < 0 && !interrupt_signal()) {
            if (discarding())
                throw InvariantError("the discard (run.discard, discard_time, discard_replacements) was not over after "
                                     "all run.events = " + std::to_string(scene.run.events) +
                                     " collisions, at simulated time " + format_double(eng.time()) +
                                     ": nothing was measured; raise run.events");
            st.discarded = st.done;
        }
        while (st.done < scene.run.events && !interrupt_signal()) {
            const std::int64_t n = std::min(chunk, scene.run.events - st.done);
            eng.run(n, pipe.observers());
            st.done += n;
            after_chunk();
        }
        // A run that ends at the end of a whole window leaves its observers as a longer run of
        // its scene has them at this collision (a run that stops inside a window hands them that
        // part window), and the split into chunks changes no result: this state, kept as
        // final.bin, lets --continue extend the run to what the longer run gives, bit for bit.
        st.final_state = opt.keep_final_state && st.done == scene.run.events &&
                         (st.done - st.discarded) % scene.analysis.window == 0 && !interrupt_signal();
    } catch (const InvariantError& e) {  // StallError included
        end.error = e.what();
    } catch (const std::exception& e) {  // a checkpoint or movie part that cannot be written
        end.error = e.what();
    }
    end.signal = interrupt_signal();
    progress.finish();
    end.sim_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_sim).count();
}

// summary.json, its status first and decided last (after every output was written, `fields`
// holding the stages' fields), into the space reserved for it; then the checkpoint's clean-up
// and the exit code.
int end_run(const RunContext& ctx, const RunEnd& end, const Json& fields, const std::string& final_state) {
    const std::string& error = end.error;
    const int signal = end.signal;
    Json summary;
    summary.add("completed", error.empty() && signal == 0);
    if (!error.empty()) summary.add("error", error);
    summary.add("interrupted", signal != 0);
    if (signal != 0) summary.add("signal", signal);
    summary.append(fields).add("provenance", provenance_json());
    std::error_code ec;
    std::filesystem::remove(ctx.out / kReserveFile, ec);
    std::string summary_error;
    try {
        write_file_atomic(ctx.out / "summary.json", summary.str() + "\n");
    } catch (const std::exception& e) {
        summary_error = e.what();
    }
    // A finished run needs its checkpoint no more; an interrupted one resumes from it. A finished
    // one keeps its final state as final.bin (and its run.id, which binds it to the folder) for
    // --continue.
    if (error.empty() && summary_error.empty() && signal == 0) {
        bool kept = false;
        if (!final_state.empty()) {
            try {
                // A run without checkpoints gets its identity here, with the state that carries it.
                if (ctx.progress.checkpoint_every == 0)
                    write_file_atomic(ctx.out / kRunIdFile, run_id_text(ctx.progress.run_id) + "\n");
                write_file_atomic(ctx.out / kFinalStateFile, final_state);
                kept = true;
            } catch (const std::exception& e) {
                std::cerr << "impulse: the final state was not kept (the run cannot be continued): " << e.what() << "\n";
            }
        }
        std::filesystem::remove(ctx.out / "checkpoint.bin", ec);
        if (!kept) {
            std::filesystem::remove(ctx.out / kFinalStateFile, ec);
            std::filesystem::remove(ctx.out / kRunIdFile, ec);
        }
    }
    if (!error.empty() || !summary_error.empty()) {
        std::cerr << "impulse: " << (error.empty() ? summary_error : error);
        if (summary_error.empty()) std::cerr << " (partial results in " << ctx.out.string() << ")\n";
        else if (!error.empty()) std::cerr << "; and no summary: " << summary_error << "\n";
        else std::cerr << "\n";
        return 1;
    }
    if (signal != 0) {
        std::cerr << "impulse: interrupted by signal " << signal << " after " << ctx.engine.counts().collisions()
                  << " events; results so far in " << ctx.out.string() << "\n";
        return 128 + signal;
    }
    return 0;
}

}  // namespace

// The driver: build (engine and pipeline), resume, set up the stages, loop, finish.
int simulate(const SceneDef& scene, const SimulateOptions& opt) {
    RunEnd end;
    end.start = std::chrono::steady_clock::now();
    // First of all: a signal during set-up (the GL context and the encoder take a while,
    // under the sanitizers most of a second) must still end in a summary marked interrupted.
    install_interrupt_handlers();
    // Everything that can refuse the run is checked before the output folder is created or
    // anything in it is touched: the scene, the options, and a checkpoint to resume from.
    const bool resuming = !opt.resume.empty();
    std::unique_ptr<Engine> engine;
    try {
        engine = std::make_unique<Engine>(scene);
    } catch (const ValidationFailure& f) {
        std::cerr << "impulse: " << f.error.message() << "\n";
        return 2;
    }
    Pipeline pipe = assemble_pipeline(scene, *engine);
    RunProgress progress;
    progress.checkpoint_every = opt.checkpoint_every;  // a resumed run keeps its own
    progress.energy = engine->kinetic_energy() + engine->potential_energy();
    const RunContext ctx{scene, opt.out, *engine, progress};
    if (resuming) {
        if (auto err = resume(opt, ctx, pipe); !err.empty()) {
            std::cerr << "impulse: " << err << "\n";
            return 2;
        }
    }
    if (auto err = make_output_dir(opt.out); !err.empty()) {
        std::cerr << "impulse: " << err << "\n";
        return 2;
    }
    if (!opt.note.empty()) std::cerr << "impulse: " << opt.note << "\n";
    try {
        prepare_folder(ctx, pipe, resuming, opt.extend);
    } catch (const std::exception& e) {
        std::cerr << "impulse: " << e.what() << "\n";
        return 1;
    }
    take_reserve(opt.out);
    if (auto err = pipe.start(ctx); !err.empty()) {
        std::error_code ec;
        std::filesystem::remove(opt.out / kReserveFile, ec);
        std::cerr << "impulse: " << err << "\n";
        return 1;
    }
    run_events(ctx, pipe, opt, end);
    if (end.signal != 0 || !end.error.empty()) progress.final_state = false;
    // Every output after the run is written even when one fails (a full disk, a file size
    // limit): the first failure becomes the run's error, and summary.json says so. A run that
    // keeps its final state has its stages leave what a continued run goes on from (the frame
    // stage keeps its movie parts, and records the digest of what it wrote).
    Json fields;
    pipe.finish(ctx, end, fields);
    // The final state, taken once every output is in place (so that it holds their digests).
    std::string final_state;
    if (progress.final_state && end.error.empty()) {
        if (progress.run_id == 0) progress.run_id = new_run_id();
        final_state = checkpoint_bytes(scene_to_toml(scene), progress, *engine, pipe.observers(), pipe.const_sections());
    }
    return end_run(ctx, end, fields, final_state);
}

std::string read_checkpoint(const std::filesystem::path& dir, std::string& scene_toml, std::string& bytes,
                            const char* file) {
    const std::filesystem::path f = dir / file;
    std::error_code ec;
    const auto st = std::filesystem::status(f, ec);
    if (ec || !std::filesystem::exists(st))
        return f.string() + ": no checkpoint here (run with --checkpoint-every N to make one)";
    // It is read whole (the checksum covers all of it), only from a regular file, and within a
    // bound (kMaxCheckpointBytes).
    if (auto err = read_bounded_file(f, kMaxCheckpointBytes, "a checkpoint", "4 GiB", bytes); !err.empty()) return err;
    try {
        CheckpointReader r(bytes);
        const std::string magic = r.str();
        if (magic != kCheckpointMagic) {
            // An older (or newer) format is named by its version: its sections would be misread.
            auto version = [](const std::string& m) {
                const std::string prefix = kCheckpointMagicPrefix;
                if (m.rfind(prefix, 0) != 0 || m.size() < prefix.size() + 2 || m.size() > prefix.size() + 9 ||
                    m.back() != '\n')
                    return std::string();
                const std::string v = m.substr(prefix.size(), m.size() - prefix.size() - 1);
                return v.find_first_not_of("0123456789") == std::string::npos ? v : std::string();
            };
            const std::string v = version(magic);
            if (v.empty()) return f.string() + ": not an impulse checkpoint";
            return f.string() + ": a checkpoint of format " + v + ", from another version of impulse (this one "
                   "reads format " + version(kCheckpointMagic) + "): resume or continue it with the impulse that wrote it";
        }
        scene_toml = r.str();
    } catch (const CheckpointError& e) {
        return f.string() + ": " + e.what();
    }
    return {};
}

}  // namespace impulse::cli
