// The render pipeline of a run: the engine pushes snapshots into a bounded queue; a render
// thread draws each (DiskRenderer) and reads it back; an encoder thread converts (rgba_to_yuv420) and
// encodes them into movie.mp4, and two PNG threads write frames/ (every n-th snapshot; zlib is
// the slowest stage, 6.5-9 CPU ms a 494x1280 frame). Images go back to the render thread from
// the encoder and PNG threads to be drawn into again. Each hand-off
// is a bounded queue too, so drawing, encoding and compressing overlap on the two cores while
// nothing is ever dropped; the engine waits only when the first queue is full (counted by it).
// The GL context lives on the render thread.
//
// Converting to yuv420p on the GL side instead (a fragment pass writing the three planes, 1.5
// bytes a pixel to read back) was tried and measured slower on llvmpipe: 5 ms a 720x1280 frame
// on two threads (12 ms on one) against ~2.5 ms for swscale on the encoder thread, when frames
// were 720x1280 (rgba_to_yuv420 now takes the place of swscale; `impulse bench render`'s
// conversion row shows its cost).
#pragma once
#include <atomic>
#include <filesystem>
#include <future>
#include <memory>
#include <string>
#include <thread>

#include "disk_renderer.h"
#include "snapshot_queue.h"
#include "video.h"

namespace impulse::render {

struct SinkOptions {
    FrameStyle style;
    std::filesystem::path movie;      // empty: no movie
    std::filesystem::path frames_dir; // empty: no PNG frames
    int frame_every = 1;              // PNG for every n-th snapshot
    VideoOptions video;
    PngOptions png;                   // for frames/ and the live image
    std::filesystem::path latest;     // empty, or a PNG rewritten (atomically) with each frame
    std::int64_t first_index = 0;     // index of the first snapshot (a run resumed from a checkpoint)
};

class FrameSink {
public:
    // Starts the threads and waits until the render thread has a GL context and its programs and
    // the movie is open: throws RenderError from here if any of that fails, before the engine
    // spends time.
    FrameSink(SceneView view, SinkOptions options, BoundedQueue<Snapshot>& queue);
    ~FrameSink();  // without finish(): stops, and leaves no half-written movie
    FrameSink(const FrameSink&) = delete;
    FrameSink& operator=(const FrameSink&) = delete;

    // Closes the queue, renders and encodes what is left, finishes the movie. Returns an error
    // message, empty on success.
    std::string finish();
    std::int64_t frames() const { return frames_.load(); }  // snapshots rendered
    std::int64_t png_frames() const { return pngs_.load(); }
    int width() const { return width_; }
    int height() const { return height_; }
    double render_seconds() const { return render_s_; }  // render-thread time drawing + reading back

private:
    struct Picture {
        std::int64_t index = 0;
        Image image;
    };
    void render_loop(std::promise<void> ready);
    void encode_loop();
    void png_loop();
    void fail(const std::string& message);

    SceneView view_;
    SinkOptions opt_;
    BoundedQueue<Snapshot>& queue_;
    BoundedQueue<Image> to_encoder_{4}, free_frames_{8};
    BoundedQueue<Picture> to_png_{4};
    std::unique_ptr<VideoEncoder> video_;
    std::thread render_thread_, encode_thread_;
    std::vector<std::thread> png_threads_;
    std::atomic<std::int64_t> frames_{0}, pngs_{0};
    std::atomic<bool> failed_{false};
    std::mutex error_mutex_;
    std::string error_;
    int width_ = 0, height_ = 0;
    double render_s_ = 0;
    bool finished_ = false;
};

}  // namespace impulse::render
