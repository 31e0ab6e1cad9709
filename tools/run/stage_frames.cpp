#include "run/stages.h"

#include <cmath>

#include "check.h"
#include "run/run_state.h"
#include "video.h"

namespace impulse::cli {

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

// With checkpoints the movie is made in parts, one per checkpoint interval, joined at the end:
// a resumed run then rebuilds exactly the parts an uninterrupted one makes. The interval is part
// of the run (it splits the movie): a resumed run keeps its own, in the progress.
std::string FrameStage::start(const RunContext& ctx) {
    if (!renders_) return {};
    movie_parts_ = ctx.scene.output.movie && ctx.progress.checkpoint_every > 0;
    try {
        start_sink(ctx);
    } catch (const std::exception& e) {
        return std::string("cannot render frames: ") + e.what() +
               " (set output.movie = false and output.frames = false to run without)";
    }
    return {};
}

void FrameStage::start_sink(const RunContext& ctx) {
    const OutputDef& o = ctx.scene.output;
    const FrameCheckpoint& st = section_;
    render::SinkOptions so;
    so.style = frame_style(o);
    // A run that continues a finished movie.mp4 renders into a part of its own, appended at the end.
    if (o.movie)
        so.movie = ctx.out / (movie_parts_ || st.movie.size != 0 ? movie_part_name(st.movie_part) : "movie.mp4");
    if (o.frames) so.frames_dir = ctx.out / "frames";
    so.frame_every = static_cast<int>(o.frame_every);
    so.first_index = st.frames_before;
    so.video.fps = static_cast<int>(o.fps);
    so.video.preset = o.video_preset.c_str();  // the scene outlives the sink
    so.video.crf = static_cast<int>(o.video_crf);
    queue_.reopen();
    sink_ = std::make_unique<render::FrameSink>(scene_view(ctx.scene, ctx.engine.geometry()), so, queue_);
}

// Finishes the current sink (all frames written, the movie part closed) and counts what it did,
// once (the sink is gone afterwards). Returns an error.
std::string FrameStage::finish_sink() {
    if (!sink_) return {};
    FrameCheckpoint& st = section_;
    std::string err = sink_->finish();
    st.frames_before += sink_->frames();
    st.pngs_before += sink_->png_frames();
    snapshot_waits_ += queue_.waits();
    render_seconds_ += sink_->render_seconds();
    width_ = sink_->width();
    height_ = sink_->height();
    sink_.reset();
    return err;
}

// At a checkpoint the render pipeline is drained (frames written, the movie part closed, its
// digest taken) and a new part started after.
void FrameStage::before_checkpoint(const RunContext& ctx) {
    FrameCheckpoint& st = section_;
    const bool had_sink = sink_ != nullptr;
    if (auto err = finish_sink(); !err.empty()) throw InvariantError("rendering: " + err);
    if (had_sink) {
        if (movie_parts_) st.parts.push_back(file_digest(ctx.out / movie_part_name(st.movie_part)));
        ++st.movie_part;
    }
}

void FrameStage::after_checkpoint(const RunContext& ctx) {
    if (renders_) start_sink(ctx);
}

void FrameStage::finish(const RunContext& ctx, RunEnd& end, Json& s) {
    if (!renders_) {
        s.add("frames", std::int64_t{0});
        return;
    }
    const FrameCheckpoint& st = section_;
    if (auto err = finish_sink(); !err.empty()) end.fail("rendering: " + err);
    if (ctx.scene.output.movie && end.error.empty()) {
        try {
            join_movie(ctx, end);
        } catch (const std::exception& e) {
            end.fail(std::string("joining the movie parts: ") + e.what());
        }
    }
    s.add("frames", st.frames_before)
        .add("frame_width", width_)
        .add("frame_height", height_)
        .add("snapshot_waits", snapshot_waits_)
        .add("render_seconds", render_seconds_);
    if (ctx.scene.output.movie) s.add("movie", "movie.mp4");
    if (ctx.scene.output.frames) s.add("png_frames", st.pngs_before);
}

// movie.mp4 from what this run rendered: its parts (with checkpoints), or the movie.mp4 of the
// run it continues and the part it rendered after it. A run that keeps its final state records
// what a continued run goes on from: it keeps its parts (the longer movie is joined from them),
// or movie.mp4's digest.
void FrameStage::join_movie(const RunContext& ctx, const RunEnd& end) {
    FrameCheckpoint& st = section_;
    const bool final_state = ctx.progress.final_state;
    const std::filesystem::path movie = ctx.out / "movie.mp4";
    if (movie_parts_) {
        if (final_state) {
            st.parts.push_back(file_digest(ctx.out / movie_part_name(st.movie_part)));
            ++st.movie_part;
        }
        const std::int32_t n = final_state ? st.movie_part : st.movie_part + 1;
        std::vector<std::filesystem::path> parts;
        for (std::int32_t k = 0; k < n; ++k) parts.push_back(ctx.out / movie_part_name(k));
        render::concat_movies(parts, movie);
        if (end.signal == 0 && !final_state)
            for (const auto& part : parts) std::filesystem::remove(part);
        return;
    }
    if (st.movie.size != 0) {  // continued: the earlier movie, then this run's part
        const std::filesystem::path part = ctx.out / movie_part_name(st.movie_part);
        render::concat_movies({movie, part}, movie);
        std::filesystem::remove(part);
    }
    if (final_state) st.movie = file_digest(movie);
}

// A resumed run takes the file up where its checkpoint left it (cut back: an interrupted run
// wrote on past it).
std::string TrajectoryStage::start(const RunContext& ctx) {
    writer_ = std::make_unique<TrajectoryWriter>(ctx.out / "trajectory.xyz", ctx.engine.geometry(), queue_,
                                                 ctx.progress.resumed ? &section_ : nullptr);
    return writer_->open_error();
}

// Every snapshot so far written and flushed: the file is what the section says.
void TrajectoryStage::before_checkpoint(const RunContext&) {
    if (auto err = writer_->pause(); !err.empty()) throw InvariantError(err);
    section_.frames = writer_->frames();
    section_.written = writer_->written();
    waits_ += queue_.waits();
}

void TrajectoryStage::after_checkpoint(const RunContext&) { writer_->carry_on(); }

void TrajectoryStage::finish(const RunContext&, RunEnd& end, Json& s) {
    const std::int64_t waits = waits_ + queue_.waits();
    if (auto err = writer_->finish(); !err.empty()) end.fail(err);
    section_.frames = writer_->frames();  // the final state's: the whole file
    section_.written = writer_->written();
    s.add("trajectory_waits", waits).add("trajectory", "trajectory.xyz");
}

}  // namespace impulse::cli
