#include "frame_sink.h"

#include <chrono>
#include <cstdio>

#include "gl_context.h"

namespace impulse::render {

FrameSink::FrameSink(SceneView view, SinkOptions options, BoundedQueue<Snapshot>& queue)
    : view_(std::move(view)), opt_(std::move(options)), queue_(queue) {
    frame_size(view_, opt_.style, width_, height_);
    if (!opt_.movie.empty()) video_ = std::make_unique<VideoEncoder>(opt_.movie, width_, height_, opt_.video);
    if (!opt_.frames_dir.empty()) std::filesystem::create_directories(opt_.frames_dir);
    std::promise<void> ready;
    auto started = ready.get_future();
    render_thread_ = std::thread([this, p = std::move(ready)]() mutable { render_loop(std::move(p)); });
    try {
        started.get();
    } catch (...) {
        queue_.close();
        render_thread_.join();
        finished_ = true;
        throw;
    }
    try {
        if (video_) encode_thread_ = std::thread([this] { encode_loop(); });
        // Frames are named by index, so two writers may finish out of order; the live image must
        // be rewritten in order, so with one it gets a single writer.
        const int png_writers = opt_.frames_dir.empty() && opt_.latest.empty() ? 0 : opt_.latest.empty() ? 2 : 1;
        for (int k = 0; k < png_writers; ++k) png_threads_.emplace_back([this] { png_loop(); });
    } catch (...) {  // no thread to be had: stop the ones running, then report
        queue_.close();
        render_thread_.join();
        to_encoder_.close();
        to_png_.close();
        if (encode_thread_.joinable()) encode_thread_.join();
        for (auto& t : png_threads_) t.join();
        finished_ = true;
        throw;
    }
}

FrameSink::~FrameSink() {
    if (!finished_) {
        queue_.close();
        if (render_thread_.joinable()) render_thread_.join();
        if (encode_thread_.joinable()) encode_thread_.join();
        for (auto& t : png_threads_) t.join();
        // video_'s destructor removes its unfinished temporary file.
    }
}

void FrameSink::fail(const std::string& message) {
    std::lock_guard<std::mutex> lock(error_mutex_);
    if (error_.empty()) error_ = message;
    failed_ = true;
}

void FrameSink::render_loop(std::promise<void> ready) {
    std::unique_ptr<GlContext> gl;
    std::unique_ptr<Canvas> canvas;
    std::unique_ptr<DiskRenderer> renderer;
    try {
        gl = std::make_unique<GlContext>();
        canvas = std::make_unique<Canvas>();
        renderer = std::make_unique<DiskRenderer>(view_, opt_.style);
    } catch (...) {
        ready.set_exception(std::current_exception());
        return;
    }
    ready.set_value();
    Image frame;
    std::int64_t index = opt_.first_index;
    // After an error every thread keeps draining its queue, so the engine never blocks on it.
    while (auto s = queue_.pop()) {
        if (failed_) continue;
        try {
            const bool png = (!opt_.frames_dir.empty() && index % opt_.frame_every == 0) || !opt_.latest.empty();
            // Buffers come back from the encoder and PNG threads: a fresh 2.5 MB image a frame
            // would be zero-filled and page-faulted in each time.
            if (frame.rgba.empty())
                if (auto recycled = free_frames_.try_pop()) frame = std::move(*recycled);
            const auto t0 = std::chrono::steady_clock::now();
            renderer->draw(*canvas, *s, frame);
            render_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            if (png && video_) {
                Image copy;
                if (auto recycled = free_frames_.try_pop()) copy = std::move(*recycled);
                copy = frame;  // reuses the recycled buffer's storage
                to_png_.push(Picture{index, std::move(copy)});
            } else if (png) {
                to_png_.push(Picture{index, std::move(frame)});
            }
            if (video_) to_encoder_.push(std::move(frame));
            frame = Image();  // moved-from: empty, so the next frame takes a recycled one
            ++index;
            ++frames_;
        } catch (const std::exception& e) {
            fail(e.what());
        } catch (...) {
            fail("unknown error while drawing");
        }
    }
    to_encoder_.close();
    to_png_.close();
}

void FrameSink::encode_loop() {
    while (auto frame = to_encoder_.pop()) {
        if (failed_) continue;
        try {
            video_->add(*frame);
        } catch (const std::exception& e) {
            fail(e.what());
        }
        free_frames_.try_push(std::move(*frame));
    }
}

void FrameSink::png_loop() {
    while (auto p = to_png_.pop()) {
        if (failed_) continue;
        try {
            if (!opt_.frames_dir.empty() && p->index % opt_.frame_every == 0) {
                char name[32];
                std::snprintf(name, sizeof name, "frame_%06lld.png", static_cast<long long>(p->index));
                write_png(opt_.frames_dir / name, p->image, opt_.png);
                ++pngs_;
            }
            if (!opt_.latest.empty()) write_png(opt_.latest, p->image, opt_.png);
        } catch (const std::exception& e) {
            fail(e.what());
        }
        free_frames_.try_push(std::move(p->image));
    }
}

std::string FrameSink::finish() {
    if (finished_) return error_;
    queue_.close();
    if (render_thread_.joinable()) render_thread_.join();
    if (encode_thread_.joinable()) encode_thread_.join();
    for (auto& t : png_threads_) t.join();
    finished_ = true;
    if (video_ && !failed_) {
        try {
            video_->finish();
        } catch (const std::exception& e) {
            fail(e.what());
        }
    }
    return error_;
}

}  // namespace impulse::render
