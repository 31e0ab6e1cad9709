#include "run/stages.h"

#include <cstdio>
#include <iostream>

namespace impulse::cli {

// The one place that maps a scene to stages. Their order is the order they start and finish,
// so the order of summary.json's fields; the observers are made by make_observers (shared with
// the checkpoint fuzzer) in the order they observe and are checkpointed.
Pipeline assemble_pipeline(const SceneDef& scene, const Engine& eng) {
    Pipeline p;
    // Snapshots only when something consumes them (what a scene does not ask for costs nothing):
    // the renderer (movie, frames) and the trajectory writer, each through its own bounded queue.
    auto frames = std::make_unique<FrameStage>(scene.output.movie || scene.output.frames);
    std::unique_ptr<TrajectoryStage> trajectory;
    if (scene.output.trajectory == "xyz") trajectory = std::make_unique<TrajectoryStage>();
    auto vtp = scene.output.trajectory == "vtp" ? std::make_unique<VtpStage>() : nullptr;
    std::vector<BoundedQueue<Snapshot>*> queues;
    if (scene.output.movie || scene.output.frames) queues.push_back(&frames->queue());
    if (trajectory) queues.push_back(&trajectory->queue());
    if (vtp) queues.push_back(&vtp->queue());
    p.observers_ = make_observers(scene, eng, queues);
    const RunObservers& o = p.observers_;

    p.add(std::make_unique<RunStage>());
    const FlowStage* flow = o.flow ? p.add(std::make_unique<FlowStage>(*o.flow)) : nullptr;
    if (o.virial) p.add(std::make_unique<VirialStage>(*o.virial));
    const MeasureStage* measure = o.measure ? p.add(std::make_unique<MeasureStage>(*o.measure)) : nullptr;
    if (flow || measure) p.add(std::make_unique<StationarityStage>(flow, measure));
    if (o.snapper) p.add(std::make_unique<SnapshotStage>(*o.snapper));
    p.add(std::move(frames));
    if (trajectory) p.add(std::move(trajectory));
    if (vtp) p.add(std::move(vtp));
    if (measure && scene.output.plots) p.add(std::make_unique<PlotStage>(*measure));
    p.add(std::make_unique<EndStateStage>());
    return p;
}

std::vector<CheckpointSection*> Pipeline::sections() const {
    std::vector<CheckpointSection*> v;
    for (const auto& s : stages_)
        if (CheckpointSection* c = s->checkpoint()) v.push_back(c);
    return v;
}

std::vector<const CheckpointSection*> Pipeline::const_sections() const {
    const std::vector<CheckpointSection*> v = sections();
    return {v.begin(), v.end()};
}

std::string Pipeline::start(const RunContext& ctx) {
    for (auto& s : stages_)
        if (auto err = s->start(ctx); !err.empty()) return err;
    return {};
}

void Pipeline::before_checkpoint(const RunContext& ctx) {
    for (auto& s : stages_) s->before_checkpoint(ctx);
}

void Pipeline::after_checkpoint(const RunContext& ctx) {
    for (auto& s : stages_) s->after_checkpoint(ctx);
}

void Pipeline::finish(const RunContext& ctx, RunEnd& end, Json& summary) {
    for (auto& s : stages_) s->finish(ctx, end, summary);
}

void RunStage::finish(const RunContext& ctx, RunEnd& end, Json& s) {
    const Engine& eng = ctx.engine;
    const EventCounts& c = eng.counts();
    const std::int64_t collisions = c.collisions();
    const std::int64_t discarded = ctx.progress.discarded;
    s.add("events", collisions)
        .add("discarded_events", discarded < 0 ? collisions : discarded)
        .add("sim_time", eng.time())
        .add("wall_seconds",
             std::chrono::duration<double>(std::chrono::steady_clock::now() - end.start).count())
        .add("events_per_second", end.sim_seconds > 0 ? static_cast<double>(collisions) / end.sim_seconds : 0.0)
        .add("seed", ctx.scene.run.seed)
        .add("effects", eng.effects())
        .add("counts", counts_json(c))
        .add("regularised_fraction",
             collisions > 0 ? static_cast<double>(c.regularised) / static_cast<double>(collisions) : 0.0);
}

void EndStateStage::finish(const RunContext& ctx, RunEnd&, Json& s) {
    const Engine& eng = ctx.engine;
    if (ctx.scene.scene.kind == SceneKind::Hopper) {
        // Disks that left and found no room on the injection line wait (in no cell) for their
        // next try. Many of them mean a hopper holding fewer disks than particles.count: with
        // hopper.inject_velocity = "rest" about half of them wait, since a disk at rest stays
        // on the line for over a time unit.
        std::int64_t waiting = 0;
        for (std::size_t i = 0; i < eng.size(); ++i) waiting += eng.parked(i);
        s.add("waiting_for_injection", waiting);
        if (waiting > static_cast<std::int64_t>(eng.size()) / 20)
            std::cerr << "impulse: warning: " << waiting << " of " << eng.size()
                      << " disks were waiting for room on the injection line at the end: the hopper held fewer "
                         "disks than particles.count\n";
    }
    s.add("max_overlap", std::max(eng.max_overlap(), eng.measure_overlap()))
        .add("kinetic_energy", eng.kinetic_energy())
        .add("temperature", eng.temperature())
        .add("state_hash", hex64(eng.state_hash()));
}

void SnapshotStage::finish(const RunContext&, RunEnd&, Json& s) { s.add("snapshots", snapper_.taken()); }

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

}  // namespace impulse::cli
