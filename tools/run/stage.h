// A run as a pipeline of stages (docs/design.md, "The run pipeline"). Every output and analysis
// a scene asks for is one stage; assemble_pipeline is the one place that maps the scene to them.
// Each stage owns its set-up (start), its part of the checkpoint and its finish (its files and
// its fields of summary.json). simulate() drives them: build, resume, loop, finish.
#pragma once
#include <chrono>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "engine.h"
#include "run/output.h"
#include "run/run_state.h"
#include "run/simulate.h"
#include "scene.h"
#include "snapshot.h"
#include "snapshot_queue.h"

namespace impulse::cli {

// What every stage sees of the run: the scene, the output folder, the engine and where the run
// stands (RunProgress, the checkpoint's simulate.v4 section).
struct RunContext {
    const SceneDef& scene;
    const std::filesystem::path& out;
    Engine& engine;
    RunProgress& progress;
};

// The run's end as the finishing stages see it.
struct RunEnd {
    std::chrono::steady_clock::time_point start;  // when simulate() began (wall_seconds)
    double sim_seconds = 0;                       // the event loop's own time
    int signal = 0;                               // the signal that stopped the run, 0 none
    std::string error;                            // the run's first failure, empty none
    // Every output is written even when one fails (a full disk): the first failure is the run's.
    void fail(const std::string& e) {
        if (error.empty()) error = e;
    }
};

class Stage {
public:
    virtual ~Stage() = default;
    // Set-up, once the output folder exists and before the engine runs (a resumed run included).
    // Returns an error message (the run stops, exit 1), empty on success.
    virtual std::string start(const RunContext&) { return {}; }
    // Around each checkpoint.bin: before it is written the stage brings its output to a state
    // a resumed run can continue from and records that in its section; after, it carries on.
    // Both throw on failure (the run's error).
    virtual void before_checkpoint(const RunContext&) {}
    virtual void after_checkpoint(const RunContext&) {}
    // Its own section of the checkpoint (what a resumed run needs of its files), or none. The
    // driver loads it before start, so a resumed run starts where the section says.
    virtual CheckpointSection* checkpoint() { return nullptr; }
    // Its files and its fields of summary.json, in the stage order; a failure goes to end.fail.
    virtual void finish(const RunContext&, RunEnd&, Json&) {}
};

// The stages of one run, in the order they start and finish (the order of summary.json's
// fields), and the observers they own, in the order they observe and are checkpointed.
class Pipeline {
public:
    const std::vector<Observer*>& observers() const { return observers_.list; }
    // The stages' own checkpoint sections, in the stage order.
    std::vector<CheckpointSection*> sections() const;
    std::vector<const CheckpointSection*> const_sections() const;
    std::string start(const RunContext& ctx);
    void before_checkpoint(const RunContext& ctx);
    void after_checkpoint(const RunContext& ctx);
    void finish(const RunContext& ctx, RunEnd& end, Json& summary);

private:
    friend Pipeline assemble_pipeline(const SceneDef& scene, const Engine& engine);
    template <class S>
    S* add(std::unique_ptr<S> s) {
        S* p = s.get();
        stages_.push_back(std::move(s));
        return p;
    }
    // The stages (and the snapshot queues they own) outlive the observers that feed them.
    std::vector<std::unique_ptr<Stage>> stages_;
    RunObservers observers_;
};

// The one place that maps a scene's outputs and analyses to stages.
Pipeline assemble_pipeline(const SceneDef& scene, const Engine& engine);

}  // namespace impulse::cli
