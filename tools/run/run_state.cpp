#include "run/run_state.h"

#include "run/scene_file.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <unistd.h>

#include "scene_keys.h"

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
                                                       scene.output.colour_by == FrameColour::Impulse ||
                                                           scene.output.trajectory != "none");  // a trajectory column
        o.snapper->show_flow(o.flow.get());
        o.list.push_back(o.snapper.get());  // after the measurements: classes are fresh
    }
    return o;
}

namespace {

// The fields of the simulate.v4 section in their order, for the writer (a const progress) and
// the reader alike: one list, so the two cannot drift apart.
template <class IO, class P>
void progress_fields(IO& io, P& p) {
    io.pod(p.run_id);
    io.pod(p.checkpoint_every);
    io.pod(p.done);
    io.pod(p.discarded);
    io.pod(p.energy);
}

}  // namespace

std::string checkpoint_bytes(const std::string& scene_toml, const RunProgress& p, const Engine& eng,
                             const std::vector<Observer*>& observers,
                             const std::vector<const CheckpointSection*>& sections) {
    CheckpointWriter w;
    w.str(kCheckpointMagic);
    w.str(scene_toml);
    w.section("simulate.v4");
    progress_fields(w, p);
    eng.save(w);
    for (const Observer* o : observers) o->save(w);
    for (const CheckpointSection* s : sections) {
        w.section(s->name());
        s->save(w);
    }
    w.section("end");
    return w.bytes();
}

void read_checkpoint_state(CheckpointReader& in, const SceneDef& scene, RunProgress& p,
                           Engine& eng, const std::vector<Observer*>& observers,
                           const std::vector<CheckpointSection*>& sections) {
    in.str();  // magic, checked by read_checkpoint
    in.str();  // the scene, parsed by the caller
    in.section("simulate.v4");
    progress_fields(in, p);
    // A finished run without checkpoints keeps a final state too (final.bin): its interval is 0.
    if (p.checkpoint_every < 0 || p.done < 0 || p.done > scene.run.events || p.discarded < -1 || p.discarded > p.done)
        throw CheckpointError("checkpoint: its progress does not make sense for its scene");
    eng.load(in);
    for (Observer* o : observers) o->load(in);
    for (CheckpointSection* s : sections) {
        in.section(s->name());
        s->load(in, scene, p);
    }
    in.end();
}

PartDigest file_digest(const std::filesystem::path& path, std::uint64_t limit) {
    std::ifstream f(path, std::ios::binary);
    if (!f) return {UINT64_MAX, 0};
    // In pieces: a trajectory can be far larger than memory should hold at once.
    PartDigest d{0, kDigestStart};
    std::vector<char> buf(1 << 20);
    while (d.size < limit && f) {
        const std::uint64_t want = std::min<std::uint64_t>(buf.size(), limit - d.size);
        f.read(buf.data(), static_cast<std::streamsize>(want));
        const auto got = static_cast<std::size_t>(f.gcount());
        d.hash = digest_more(d.hash, buf.data(), got);
        d.size += got;
    }
    if (f.bad()) return {UINT64_MAX, 0};
    return d;
}

// --- the stages' own sections ---

void FrameCheckpoint::save(CheckpointWriter& w) const {
    w.pod(frames_before);
    w.pod(pngs_before);
    w.pod(movie_part);
    w.vec(parts);
    w.pod(movie);
}

void FrameCheckpoint::load(CheckpointReader& in, const SceneDef& scene, const RunProgress& p) {
    in.pod(frames_before);
    in.pod(pngs_before);
    in.pod(movie_part);
    in.vec(parts);
    in.pod(movie);
    // With checkpoints the movie is in parts, one digest per part closed; without, a final state
    // may hold the digest of its movie.mp4.
    const bool movie_parts = scene.output.movie && p.checkpoint_every > 0;
    if (frames_before < 0 || pngs_before < 0 || movie_part < 0 ||
        (movie_parts ? parts.size() != static_cast<std::size_t>(movie_part) : !parts.empty()) ||
        ((movie_parts || !scene.output.movie) && movie.size != 0))
        throw CheckpointError("checkpoint: its frame counts or movie parts do not make sense for its scene");
}

std::string FrameCheckpoint::check_folder(const std::filesystem::path& dir) const {
    for (std::size_t k = 0; k < parts.size(); ++k) {
        const PartDigest d = file_digest(dir / movie_part_name(static_cast<std::int32_t>(k)));
        if (d.size != parts[k].size || d.hash != parts[k].hash)
            return movie_part_name(static_cast<std::int32_t>(k)) +
                   " is missing or not the part this run wrote: the movie cannot be resumed";
    }
    if (movie.size != 0) {
        const PartDigest d = file_digest(dir / "movie.mp4");
        if (d.size != movie.size || d.hash != movie.hash)
            return "movie.mp4 is missing or not the movie this run wrote: the movie cannot be continued";
    }
    return {};
}

void XyzCheckpoint::save(CheckpointWriter& w) const {
    w.pod(frames);
    w.pod(written);
}

void XyzCheckpoint::load(CheckpointReader& in, const SceneDef&, const RunProgress&) {
    in.pod(frames);
    in.pod(written);
    if (frames < 0 || (frames == 0) != (written.size == 0) || written.size == UINT64_MAX)
        throw CheckpointError("checkpoint: its trajectory.xyz position does not make sense");
}

std::filesystem::path xyz_trajectory_file(const std::filesystem::path& dir) {
    std::error_code ec;
    return std::filesystem::exists(dir / "trajectory.xyz.tmp", ec) ? dir / "trajectory.xyz.tmp"
                                                                    : dir / "trajectory.xyz";
}

std::string XyzCheckpoint::check_folder(const std::filesystem::path& dir) const {
    const std::filesystem::path f = xyz_trajectory_file(dir);
    const PartDigest d = file_digest(f, written.size);
    if (d.size != written.size || d.hash != written.hash)
        return f.filename().string() +
               " is missing or does not begin with the frames this run wrote: the trajectory cannot be resumed";
    return {};
}

void VtpCheckpoint::save(CheckpointWriter& w) const { w.vec(frames); }

void VtpCheckpoint::load(CheckpointReader& in, const SceneDef&, const RunProgress&) {
    in.vec(frames);
    for (const Frame& f : frames)
        if (!std::isfinite(f.time) || f.file.size == 0 || f.file.size == UINT64_MAX)
            throw CheckpointError("checkpoint: its trajectory series does not make sense");
}

std::filesystem::path vtp_trajectory_dir(const std::filesystem::path& dir) {
    std::error_code ec;
    return std::filesystem::is_directory(dir / "trajectory.tmp", ec) ? dir / "trajectory.tmp" : dir / "trajectory";
}

std::string vtp_frame_name(std::size_t k) {
    char b[32];
    std::snprintf(b, sizeof b, "frame_%06zu.vtp", k);
    return b;
}

std::string VtpCheckpoint::check_folder(const std::filesystem::path& dir) const {
    const std::filesystem::path d = vtp_trajectory_dir(dir);
    for (std::size_t k = 0; k < frames.size(); ++k) {
        const PartDigest f = file_digest(d / vtp_frame_name(k));
        if (f.size != frames[k].file.size || f.hash != frames[k].file.hash)
            return (d.filename() / vtp_frame_name(k)).string() +
                   " is missing or not the frame this run wrote: the trajectory cannot be resumed";
    }
    return {};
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

// The resolved scene as written beside the results.
std::string resolved_toml(const SceneDef& scene) {
    return "# impulse: every parameter of this run as used; `impulse run` on this file reproduces it.\n" +
           scene_to_toml(scene);
}

static std::string read_small_file(const std::filesystem::path& p, bool& ok) {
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
std::string check_run_folder(const std::filesystem::path& dir, const SceneDef& scene, const RunProgress& p,
                             const char* file) {
    const std::string where = (dir / file).string() + ": ";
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
    return {};
}

// A reserve of disk space for summary.json, taken before the run and given back just before the
// summary is written: a disk that filled up during the run still takes the summary.
constexpr std::size_t kSummaryReserve = 64 << 10;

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

}  // namespace impulse::cli
