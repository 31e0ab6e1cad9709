#include "run/run_state.h"

#include <chrono>
#include <cstdio>
#include <fstream>
#include <random>
#include <unistd.h>

namespace impulse::cli {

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

RunObservers make_observers(const SceneDef& scene, const Engine& eng, std::vector<BoundedQueue<Snapshot>*> queues) {
    RunObservers o;
    if (scene.scene.kind == SceneKind::Hopper && scene.analysis.flow) {
        const double top = eng.geometry().funnel_top;
        o.flow = std::make_unique<FlowObserver>(top + scene.analysis.flow_window_bottom,
                                                top + scene.analysis.flow_window_top);
        o.list.push_back(o.flow.get());
    }
    if (scene.scene.kind == SceneKind::Box) {
        o.virial = std::make_unique<VirialObserver>();
        o.list.push_back(o.virial.get());
    }
    if (scene.analysis.impulses || scene.analysis.clusters) {
        o.measure = std::make_unique<Measurements>(measure_config(scene), eng.size());
        o.list.push_back(o.measure.get());
    }
    if (!queues.empty()) {
        o.snapper = std::make_unique<SnapshotObserver>(scene.output.snapshot_every, std::move(queues), o.measure.get(),
                                                       scene.output.colour_by == FrameColour::Impulse);
        o.list.push_back(o.snapper.get());  // after the measurements: classes are fresh
    }
    return o;
}

std::string checkpoint_bytes(const std::string& scene_toml, const RunProgress& p, const Engine& eng,
                             const std::vector<Observer*>& observers) {
    CheckpointWriter w;
    w.str(kCheckpointMagic);
    w.str(scene_toml);
    w.section("simulate.v3");
    w.pod(p.run_id);
    w.pod(p.checkpoint_every);
    w.pod(p.done);
    w.pod(p.discarded);
    w.pod(p.energy);
    w.pod(p.frames_before);
    w.pod(p.pngs_before);
    w.pod(p.movie_part);
    w.vec(p.parts);
    eng.save(w);
    for (const Observer* o : observers) o->save(w);
    w.section("end");
    return w.bytes();
}

void read_checkpoint_state(CheckpointReader& in, const SceneDef& scene, bool movie_parts, RunProgress& p,
                           Engine& eng, const std::vector<Observer*>& observers) {
    in.str();  // magic, checked by read_checkpoint
    in.str();  // the scene, parsed by the caller
    in.section("simulate.v3");
    in.pod(p.run_id);
    in.pod(p.checkpoint_every);
    in.pod(p.done);
    in.pod(p.discarded);
    in.pod(p.energy);
    in.pod(p.frames_before);
    in.pod(p.pngs_before);
    in.pod(p.movie_part);
    in.vec(p.parts);
    if (p.checkpoint_every < 1 || p.done < 0 || p.done > scene.run.events || p.discarded < -1 ||
        p.discarded > p.done || p.frames_before < 0 || p.pngs_before < 0 || p.movie_part < 0 ||
        (movie_parts ? p.parts.size() != static_cast<std::size_t>(p.movie_part) : !p.parts.empty()))
        throw CheckpointError("checkpoint: its progress does not make sense for its scene");
    eng.load(in);
    for (Observer* o : observers) o->load(in);
    in.end();
}

PartDigest file_digest(const std::filesystem::path& path) {
    std::ifstream f(path, std::ios::binary);
    if (!f) return {UINT64_MAX, 0};
    std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    if (f.bad()) return {UINT64_MAX, 0};
    return {bytes.size(), checkpoint_checksum(bytes.data(), bytes.size())};
}

std::uint64_t new_run_id() {
    std::random_device rd;
    std::uint64_t id = (static_cast<std::uint64_t>(rd()) << 32) ^ rd();
    id ^= static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count()) * 0x9e3779b97f4a7c15ull;
    id ^= static_cast<std::uint64_t>(getpid()) << 17;
    return id;
}

std::string run_id_text(std::uint64_t id) {
    char b[17];
    std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(id));
    return b;
}

std::string movie_part_name(std::int32_t k) {
    char b[32];
    std::snprintf(b, sizeof b, "movie.part%03d.mp4", static_cast<int>(k));
    return b;
}

}  // namespace impulse::cli
