#include "frame_sink.h"

#include <chrono>
#include <cstdio>

#include "gl_context.h"

namespace impulse::render {

FrameSink::FrameSink(SceneView view, SinkOptions options, BoundedQueue<Snapshot>& queue)
    : view_(std::move(view)), opt_(std::move(options)), queue_(queue) {
    frame_size(view_, opt_.style, width_, height_);
    std::promise<void> ready;
    auto started = ready.get_future();
    thread_ = std::thread([this, p = std::move(ready)]() mutable { loop(std::move(p)); });
    try {
        started.get();
    } catch (...) {
        queue_.close();
        thread_.join();
        finished_ = true;
        throw;
    }
}

FrameSink::~FrameSink() {
    if (!finished_) {
        queue_.close();
        if (thread_.joinable()) thread_.join();
    }
}

void FrameSink::loop(std::promise<void> ready) {
    std::unique_ptr<GlContext> gl;
    std::unique_ptr<Canvas> canvas;
    std::unique_ptr<VideoEncoder> video;
    std::unique_ptr<DiskRenderer> renderer;
    try {
        gl = std::make_unique<GlContext>();
        canvas = std::make_unique<Canvas>();
        renderer = std::make_unique<DiskRenderer>(view_, opt_.style);
        if (!opt_.movie.empty()) video = std::make_unique<VideoEncoder>(opt_.movie, width_, height_, opt_.video);
        if (!opt_.frames_dir.empty()) std::filesystem::create_directories(opt_.frames_dir);
    } catch (...) {
        ready.set_exception(std::current_exception());
        return;
    }
    ready.set_value();
    Image frame;
    std::int64_t index = 0;
    // After an error the thread keeps draining the queue so the engine never blocks on it.
    bool failed = false;
    while (auto s = queue_.pop()) {
        if (failed) continue;
        try {
            const auto t0 = std::chrono::steady_clock::now();
            renderer->draw(*canvas, *s, frame);
            render_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            if (video) video->add(frame);
            if (!opt_.frames_dir.empty() && index % opt_.frame_every == 0) {
                char name[32];
                std::snprintf(name, sizeof name, "frame_%06lld.png", static_cast<long long>(index));
                write_png(opt_.frames_dir / name, frame);
                ++pngs_;
            }
            if (!opt_.latest.empty()) write_png(opt_.latest, frame);
            ++index;
            ++frames_;
        } catch (const std::exception& e) {
            error_ = e.what();
            failed = true;
        }
    }
    if (video && !failed) {
        try {
            video->finish();
        } catch (const std::exception& e) {
            error_ = e.what();
        }
    }
}

std::string FrameSink::finish() {
    if (finished_) return error_;
    queue_.close();
    if (thread_.joinable()) thread_.join();
    finished_ = true;
    return error_;
}

}  // namespace impulse::render
