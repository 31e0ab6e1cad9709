// The stages of `impulse run` (run/stage.h), one class per output or analysis, and the helpers
// that format their files and summary fields. Only assemble_pipeline (stage.cpp) builds them.
#pragma once
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "engine.h"
#include "frame_sink.h"
#include "observe/flow.h"
#include "observe/measurements.h"
#include "observe/snapshots.h"
#include "observe/virial.h"
#include "run/output.h"
#include "run/stage.h"
#include "run/trajectory.h"
#include "scene.h"
#include "scene_keys.h"

namespace impulse::cli {

// --- the summary's head and tail: the engine's own account (stage.cpp) ---

// events, discarded_events, times and rates, seed, effects, counts, regularised_fraction.
class RunStage final : public Stage {
public:
    void finish(const RunContext& ctx, RunEnd& end, Json& s) override;
};

// The state the run ended in: max_overlap, kinetic_energy, temperature, state_hash.
class EndStateStage final : public Stage {
public:
    void finish(const RunContext& ctx, RunEnd& end, Json& s) override;
};

// The snapshot observer that feeds the frame and trajectory stages: the count taken.
class SnapshotStage final : public Stage {
public:
    explicit SnapshotStage(const SnapshotObserver& o) : snapper_(o) {}
    void finish(const RunContext& ctx, RunEnd& end, Json& s) override;

private:
    const SnapshotObserver& snapper_;
};

// --- the analyses (stage_measure.cpp); each observer checkpoints itself ---

// The hopper's flow window: flow velocity and discharge rate.
class FlowStage final : public Stage {
public:
    explicit FlowStage(const FlowObserver& o) : flow_(o) {}
    void finish(const RunContext& ctx, RunEnd& end, Json& s) override;
    const FlowObserver& observer() const { return flow_; }

private:
    const FlowObserver& flow_;
};

// The box's virial pressure: compressibility and collision rate.
class VirialStage final : public Stage {
public:
    explicit VirialStage(const VirialObserver& o) : virial_(o) {}
    void finish(const RunContext& ctx, RunEnd& end, Json& s) override;

private:
    const VirialObserver& virial_;
};

// The impulse and cluster measurements: impulse*.csv, velocity.csv, clusters.csv and their keys.
// Its results, once finished, are what the stationarity and plot stages read.
class MeasureStage final : public Stage {
public:
    explicit MeasureStage(const Measurements& o) : measure_(o) {}
    void finish(const RunContext& ctx, RunEnd& end, Json& s) override;
    const MeasureResults* results() const { return results_ ? &*results_ : nullptr; }

private:
    const Measurements& measure_;
    std::optional<MeasureResults> results_;
};

// The run's own stationarity check over the flow and the measurements (first against second
// half), where a steady state is the point and the measured run is long enough.
class StationarityStage final : public Stage {
public:
    StationarityStage(const FlowStage* flow, const MeasureStage* measure) : flow_(flow), measure_(measure) {}
    void finish(const RunContext& ctx, RunEnd& end, Json& s) override;

private:
    const FlowStage* flow_;
    const MeasureStage* measure_;
};

// impulse.png and clusters.png from the measurements (output.plots).
class PlotStage final : public Stage {
public:
    explicit PlotStage(const MeasureStage& m) : measure_(m) {}
    void finish(const RunContext& ctx, RunEnd& end, Json& s) override;

private:
    const MeasureStage& measure_;
};

// --- the snapshot consumers (stage_frames.cpp), each with its own bounded queue ---

// The renderer: movie.mp4 (in parts joined at the end when the run makes checkpoints) and PNG
// frames. Its checkpoint section (FrameCheckpoint) is the frame counts, the movie parts and
// their digests. Without output.movie or output.frames it only reports "frames": 0.
class FrameStage final : public Stage {
public:
    explicit FrameStage(bool renders) : renders_(renders) {}
    BoundedQueue<Snapshot>& queue() { return queue_; }
    std::string start(const RunContext& ctx) override;
    void before_checkpoint(const RunContext& ctx) override;
    void after_checkpoint(const RunContext& ctx) override;
    CheckpointSection* checkpoint() override { return &section_; }
    void finish(const RunContext& ctx, RunEnd& end, Json& s) override;

private:
    void start_sink(const RunContext& ctx);
    std::string finish_sink();
    void join_movie(const RunContext& ctx, const RunEnd& end);
    const bool renders_;
    bool movie_parts_ = false;
    BoundedQueue<Snapshot> queue_{16};
    std::unique_ptr<render::FrameSink> sink_;
    FrameCheckpoint section_;
    int width_ = 0, height_ = 0;
    double render_seconds_ = 0;
    std::int64_t snapshot_waits_ = 0;
};

// trajectory.xyz (output.trajectory = "xyz"). Its checkpoint section is the file's position: at a
// checkpoint the writer drains its queue, and a resumed run cuts the file back and appends.
class TrajectoryStage final : public Stage {
public:
    BoundedQueue<Snapshot>& queue() { return queue_; }
    std::string start(const RunContext& ctx) override;
    void before_checkpoint(const RunContext& ctx) override;
    void after_checkpoint(const RunContext& ctx) override;
    CheckpointSection* checkpoint() override { return &section_; }
    void finish(const RunContext& ctx, RunEnd& end, Json& s) override;

private:
    BoundedQueue<Snapshot> queue_{16};
    std::unique_ptr<TrajectoryWriter> writer_;
    XyzCheckpoint section_;
    std::int64_t waits_ = 0;  // of the queues before the last checkpoint
};

// trajectory.pvd and trajectory/frame_NNNNNN.vtp (output.trajectory = "vtp", stage_trajectory_vtp.cpp).
// Its checkpoint section is the frames written (times and digests); resumed, it goes on from them.
class VtpStage final : public Stage {
public:
    BoundedQueue<Snapshot>& queue() { return queue_; }
    std::string start(const RunContext& ctx) override;
    void before_checkpoint(const RunContext& ctx) override;
    void after_checkpoint(const RunContext& ctx) override;
    CheckpointSection* checkpoint() override { return &section_; }
    void finish(const RunContext& ctx, RunEnd& end, Json& s) override;

private:
    BoundedQueue<Snapshot> queue_{16};
    std::unique_ptr<VtpSeriesWriter> writer_;
    VtpCheckpoint section_;
    std::int64_t waits_ = 0;
};

// --- helpers ---

Json counts_json(const EventCounts& c);

// 64-bit hash as 16 hex digits: JSON numbers above 2^53 do not survive most readers.
std::string hex64(std::uint64_t h);

// CSV of one or more histograms sharing bins: a header row, then one row per bin.
std::string histogram_csv(const std::string& x_name, const std::vector<std::string>& names,
                          const std::vector<const Histogram*>& h);

// impulse.csv, impulse_wall.csv, velocity.csv, clusters.csv and the summary keys.
// A file that cannot be written (a full disk) does not stop the others: the first failure goes
// into `error`.
void write_measurements(const MeasureResults& m, const SceneDef& scene,
                        const std::filesystem::path& out, Json& s, std::string& error);

// The stationarity check's fields; `unsteady` collects the quantities beyond kStationarityZ.
Json stationarity_json(const FlowObserver* flow, const MeasureResults* m, std::string& unsteady);

render::FrameStyle frame_style(const OutputDef& o);
render::SceneView scene_view(const SceneDef& scene, const Geometry& g);
std::string plot_title(const SceneDef& scene);

}  // namespace impulse::cli
