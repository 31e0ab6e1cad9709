// The render thread: takes snapshots from the bounded queue the engine fills, draws each one
// (DiskRenderer), and writes the movie (every snapshot) and PNG frames (every n-th). The engine
// never waits on the encoder or the disk unless the queue is full (the waits are counted by the
// queue). The GL context lives on this thread.
#pragma once
#include <atomic>
#include <filesystem>
#include <future>
#include <memory>
#include <mutex>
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
    std::filesystem::path latest;     // empty, or a PNG rewritten (atomically) with each frame
};

class FrameSink {
public:
    // Starts the thread and waits until it has a GL context, its programs and an open movie:
    // throws RenderError from here if any of that fails, before the engine spends time.
    FrameSink(SceneView view, SinkOptions options, BoundedQueue<Snapshot>& queue);
    ~FrameSink();  // without finish(): stops, and leaves no half-written movie
    FrameSink(const FrameSink&) = delete;
    FrameSink& operator=(const FrameSink&) = delete;

    // Closes the queue, renders what is left, finishes the movie. Returns an error message,
    // empty on success.
    std::string finish();
    std::int64_t frames() const { return frames_.load(); }  // snapshots rendered
    std::int64_t png_frames() const { return pngs_.load(); }
    int width() const { return width_; }
    int height() const { return height_; }
    double render_seconds() const { return render_s_; }  // thread time spent drawing + reading back

private:
    void loop(std::promise<void> ready);
    SceneView view_;
    SinkOptions opt_;
    BoundedQueue<Snapshot>& queue_;
    std::thread thread_;
    std::atomic<std::int64_t> frames_{0}, pngs_{0};
    std::string error_;
    int width_ = 0, height_ = 0;
    double render_s_ = 0;
    bool finished_ = false;
};

}  // namespace impulse::render
