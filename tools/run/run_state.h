// What `impulse run` keeps beside the engine, shared with the checkpoint fuzzer
// (tests/fuzz/fuzz_checkpoint.cpp): the observers a scene asks for, the driver's section of the
// checkpoint (simulate.v4: the run's identity and where the run stands), the stages' sections
// (the frames' and the trajectories': what a resumed run needs of their files); and
// the run folder's own files (run.id, scene.resolved.toml, the summary's reserve) with the check
// that a folder is the checkpoint's.
#pragma once
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "checkpoint.h"
#include "engine.h"
#include "observe/flow.h"
#include "observe/measurements.h"
#include "observe/snapshots.h"
#include "observe/virial.h"

namespace impulse::cli {

// The magic line that starts every checkpoint file (2: the run identity and movie part digests;
// 3: the digest of the finished movie.mp4 that a continued run without checkpoints appends to;
// 4: the stages' own sections after the observers'). An older one is refused by read_checkpoint.
inline constexpr const char* kCheckpointMagic = "IMPULSE-CHECKPOINT-4\n";
inline constexpr const char* kCheckpointMagicPrefix = "IMPULSE-CHECKPOINT-";

// The run identity file written into the output folder of a run that makes checkpoints.
inline constexpr const char* kRunIdFile = "run.id";

// The final state a finished run keeps (a checkpoint at its last collision) so that
// `impulse run --continue` can extend it; every `impulse run` that completes at the end of a
// whole window of its measured run (see RunProgress::final_state).
inline constexpr const char* kFinalStateFile = "final.bin";

struct RunObservers {
    std::unique_ptr<FlowObserver> flow;
    std::unique_ptr<VirialObserver> virial;
    std::unique_ptr<Measurements> measure;
    std::unique_ptr<SnapshotObserver> snapper;
    std::vector<Observer*> list;  // in the order they observe, save and load
};

// The impulse and cluster observer's configuration for a scene, as `impulse run` uses it.
MeasureConfig measure_config(const SceneDef& scene);

// The observers of `impulse run` for this scene; a snapshot observer only when `queues` is not empty.
RunObservers make_observers(const SceneDef& scene, const Engine& engine,
                            std::vector<BoundedQueue<Snapshot>*> queues);

struct PartDigest {
    std::uint64_t size = 0, hash = 0;
};

// The digest of files and parts: 64-bit FNV-1a, the checkpoint's own checksum, taken in pieces:
// digest_more(digest_more(kDigestStart, a), b) is the digest of a then b.
inline constexpr std::uint64_t kDigestStart = 1469598103934665603ull;
inline std::uint64_t digest_more(std::uint64_t h, const char* p, std::size_t n) {
    for (std::size_t k = 0; k < n; ++k) {
        h ^= static_cast<unsigned char>(p[k]);
        h *= 1099511628211ull;
    }
    return h;
}

struct RunProgress {
    std::uint64_t run_id = 0;          // the output folder's run.id
    std::int64_t checkpoint_every = 0;
    std::int64_t done = 0;             // collisions simulated
    std::int64_t discarded = -1;       // collisions discarded, once the discard is over
    double energy = 0;                 // the energy watchdog's reference
    // Not in the checkpoint: the run goes on from a checkpoint or a final state (set by the
    // driver before the stages start, so that they take up their files where it left them).
    bool resumed = false;
    // Not in the checkpoint: the run completed at the end of a whole window, so it keeps its
    // state as final.bin (and its movie parts or movie.mp4, which a continued run's movie is
    // joined from) for `--continue`. Set by the driver after the event loop.
    bool final_state = false;
};

// A part of the checkpoint that a stage owns (Stage::checkpoint): its own named section, written
// after the observers' sections in the order of the stages and read back in that order, and the
// check, before a run resumes from it, that the folder holds the files it describes.
class CheckpointSection {
public:
    virtual ~CheckpointSection() = default;
    virtual const char* name() const = 0;
    virtual void save(CheckpointWriter& out) const = 0;
    // Throws CheckpointError (one line) when what it reads makes no sense for the scene; the
    // driver's section (`progress`) is read before it.
    virtual void load(CheckpointReader& in, const SceneDef& scene, const RunProgress& progress) = 0;
    // An error (one line, after the state file's name), empty when folder `dir` holds its files.
    virtual std::string check_folder(const std::filesystem::path& dir) const = 0;
};

// The frame stage's section: the frame and PNG counts, the movie parts closed so far (with
// checkpoints: one per interval, joined at the end) and the digest of the finished movie.mp4 a
// continued run without checkpoints appends to.
struct FrameCheckpoint final : CheckpointSection {
    std::int64_t frames_before = 0, pngs_before = 0;
    std::int32_t movie_part = 0;
    std::vector<PartDigest> parts;  // movie.part000.mp4 .. as they were at the checkpoint
    PartDigest movie;               // size 0: none
    const char* name() const override { return "frames.v1"; }
    void save(CheckpointWriter& out) const override;
    void load(CheckpointReader& in, const SceneDef& scene, const RunProgress& progress) override;
    std::string check_folder(const std::filesystem::path& dir) const override;
};

// The xyz trajectory stage's section: the frames and bytes of trajectory.xyz written so far; a
// resumed run cuts the file back to them and appends.
struct XyzCheckpoint final : CheckpointSection {
    std::int64_t frames = 0;
    PartDigest written{0, kDigestStart};  // size and digest of the bytes written
    const char* name() const override { return "trajectory.xyz.v1"; }
    void save(CheckpointWriter& out) const override;
    void load(CheckpointReader& in, const SceneDef& scene, const RunProgress& progress) override;
    std::string check_folder(const std::filesystem::path& dir) const override;
};

// The .vtp series stage's section: each frame written so far (its time, for the .pvd index, and
// its file's digest); a resumed run removes later frames and goes on numbering.
struct VtpCheckpoint final : CheckpointSection {
    struct Frame {
        double time = 0;
        PartDigest file;
    };
    std::vector<Frame> frames;
    const char* name() const override { return "trajectory.vtp.v1"; }
    void save(CheckpointWriter& out) const override;
    void load(CheckpointReader& in, const SceneDef& scene, const RunProgress& progress) override;
    std::string check_folder(const std::filesystem::path& dir) const override;
};

// Where a run's trajectory is while it runs (the temporary name), else where a finished or
// stopped run moved it: OUT/trajectory.xyz(.tmp) and OUT/trajectory(.tmp)/.
std::filesystem::path xyz_trajectory_file(const std::filesystem::path& dir);
std::filesystem::path vtp_trajectory_dir(const std::filesystem::path& dir);
std::string vtp_frame_name(std::size_t k);  // frame_NNNNNN.vtp

// The checkpoint file: magic, the scene as TOML, the progress, the engine, the observers, the
// stages' sections, end, sealed by its checksum.
std::string checkpoint_bytes(const std::string& scene_toml, const RunProgress& progress, const Engine& engine,
                             const std::vector<Observer*>& observers,
                             const std::vector<const CheckpointSection*>& sections);

// Reads a whole checkpoint into `engine` (built from its scene), `observers` and `sections`: the
// magic and the scene are skipped (read_checkpoint checked them), every later field is checked
// for sense. Throws CheckpointError with a one-line reason.
void read_checkpoint_state(CheckpointReader& in, const SceneDef& scene, RunProgress& progress,
                           Engine& engine, const std::vector<Observer*>& observers,
                           const std::vector<CheckpointSection*>& sections);

// Size and checksum of a file, or of its first `limit` bytes (fewer if it is shorter); size
// UINT64_MAX if it cannot be read.
PartDigest file_digest(const std::filesystem::path& path, std::uint64_t limit = UINT64_MAX);

// A new random run identity, and its text form (16 hex digits).
std::uint64_t new_run_id();
std::string run_id_text(std::uint64_t id);

std::string movie_part_name(std::int32_t k);

// The resolved scene as written beside the results (scene.resolved.toml).
std::string resolved_toml(const SceneDef& scene);

// A checkpoint resumes only in the folder of the run that wrote it: the folder's run.id and its
// scene.resolved.toml (the scene and seed) must be what the checkpoint says (and each stage's
// files what its section says: CheckpointSection::check_folder).
// Returns an error message, empty when the folder is the checkpoint's.
// `file`: the state file checked (checkpoint.bin, or final.bin for --continue), for the messages.
std::string check_run_folder(const std::filesystem::path& dir, const SceneDef& scene, const RunProgress& p,
                             const char* file = "checkpoint.bin");

// A reserve of disk space for summary.json, taken before the run and given back (the file
// removed) just before the summary is written: a disk that filled up during the run still takes
// the summary.
inline constexpr const char* kReserveFile = ".summary.reserve";
void take_reserve(const std::filesystem::path& dir);

}  // namespace impulse::cli
