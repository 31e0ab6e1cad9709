// impulse bench render: frames per second of the renderer at 720x1280 with the paper's 500
// disks, median of N runs of F frames each, for (1) drawing + read-back only, (2) a PNG file per
// frame and (3) movie.mp4, both through the whole pipeline of `impulse run`: snapshots pushed into
// the bounded queue, the render thread drawing, the PNG or encoder thread writing (timed from the
// first push to the finished files). The frames are 50 successive snapshots of a fixed-seed hopper run
// (1000 events apart, as in a run), cycled, so the encoder sees real motion.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "bench/bench_table.h"
#include "cli/commands.h"
#include "engine.h"
#include "frame_sink.h"
#include "gl_context.h"
#include "observe/measurements.h"
#include "run/output.h"

namespace impulse::cli {

namespace {

// What is drawn: 50 successive snapshots of the paper's hopper after its discard, 1000 events
// apart, their disks classified as a run colours them, and the hopper's outline.
struct RenderInput {
    std::vector<Snapshot> snaps;
    render::SceneView view;
};

RenderInput render_input() {
    SceneDef scene;
    Engine eng(scene);
    eng.run(scene.run.discard);
    MeasureConfig mc;
    mc.impulses = false;
    mc.clusters = false;
    Measurements classes(mc, eng.size());
    std::vector<Observer*> obs{&classes};
    RenderInput in;
    for (int k = 0; k < 50; ++k) {
        eng.run(1000, obs);
        in.snaps.push_back(eng.snapshot(scene.run.discard + 1000 * (k + 1)));
        classes.classify(in.snaps.back());
    }
    in.view.lo = eng.geometry().lo;
    in.view.hi = eng.geometry().hi;
    in.view.walls = eng.geometry().walls;
    return in;
}

// Frames per second of drawing and reading back alone, one figure per repeat.
std::vector<double> draw_rates(const RenderInput& in, const render::FrameStyle& style, int frames, int repeats) {
    std::vector<double> fps;
    render::GlContext gl;
    render::Canvas canvas;
    render::DiskRenderer r(in.view, style);
    render::Image img;
    r.draw(canvas, in.snaps[0], img);  // warm-up: shader JIT, font atlas
    for (int rep = 0; rep < repeats; ++rep) {
        auto t0 = std::chrono::steady_clock::now();
        for (int f = 0; f < frames; ++f) r.draw(canvas, in.snaps[f % in.snaps.size()], img);
        double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        fps.push_back(frames / s);
    }
    return fps;
}

// One of the run's two file paths through the real pipeline (FrameSink): snapshots pushed into
// the bounded queue, timed from the first push to the last file closed. Frames per second; the
// movie's size into `bytes` when given.
double pipeline_rate(const RenderInput& in, const render::FrameStyle& style, int frames,
                     const std::filesystem::path& scratch, bool movie, const render::VideoOptions& vo,
                     double* bytes) {
    BoundedQueue<Snapshot> queue(16);
    render::SinkOptions so;
    so.style = style;
    so.video = vo;
    if (movie) so.movie = scratch / "movie.mp4";
    else so.frames_dir = scratch / "frames";
    render::FrameSink sink(in.view, so, queue);
    const auto t0 = std::chrono::steady_clock::now();
    for (int f = 0; f < frames; ++f) queue.push(in.snaps[f % in.snaps.size()]);
    const std::string err = sink.finish();
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!err.empty()) throw render::RenderError(err);
    if (bytes) *bytes = static_cast<double>(std::filesystem::file_size(scratch / "movie.mp4"));
    return frames / s;
}

struct Row {
    const char* name;
    const std::vector<double>* fps;
    double target;
    double bytes;
};

// Prints the table; returns the CSV.
std::string render_table(const std::vector<Row>& rows, int frames, int repeats) {
    const std::string machine = machine_description();
    std::cout << "impulse bench render: 720x1280, 500 disks, " << frames << " frames, median of " << repeats
              << " runs\nmachine: " << machine << "\n\n"
              << "| path | median frames/s | min | max | target | median / target | ms/frame | movie Mbit/s at 30 fps |\n"
              << "|---|---|---|---|---|---|---|---|\n";
    std::string csv = "case,median_fps,min_fps,max_fps,target_fps,mbit_per_s_at_30fps,repeats,frames,machine\n";
    for (const Row& r : rows) {
        const double med = median(*r.fps);
        const double lo = *std::min_element(r.fps->begin(), r.fps->end());
        const double hi = *std::max_element(r.fps->begin(), r.fps->end());
        const double mbit = r.bytes * 8 / frames * 30 / 1e6;
        char rate[32] = "-";
        if (r.bytes > 0) std::snprintf(rate, sizeof rate, "%.1f", mbit);
        char line[768];
        std::snprintf(line, sizeof line, "| %s | %.0f | %.0f | %.0f | %.0f | %.2f | %.2f | %s |\n", r.name, med, lo, hi,
                      r.target, med / r.target, 1e3 / med, rate);
        std::cout << line;
        std::snprintf(line, sizeof line, "\"%s\",%.6g,%.6g,%.6g,%.6g,%.4g,%d,%d,\"%s\"\n", r.name, med, lo, hi,
                      r.target, mbit, repeats, frames, machine.c_str());
        csv += line;
    }
    return csv;
}

}  // namespace

int bench_render(const std::filesystem::path& out, int repeats, bool quick) {
    const RenderInput in = render_input();
    render::FrameStyle style;
    style.width = 720;
    style.height = 1280;
    const int frames = quick ? 40 : 300;
    if (auto err = make_output_dir(out); !err.empty()) {
        std::cerr << "impulse: " << err << "\n";
        return 2;
    }
    const std::filesystem::path scratch = out / "bench-render-scratch";
    std::filesystem::create_directories(scratch);
    const std::vector<double> draw_fps = draw_rates(in, style, frames, repeats);
    // The default encoder settings, then the alternatives a user can weigh: one x264 thread,
    // and x264's next-slower presets (smaller files).
    render::VideoOptions defaults, two_threads, superfast, veryfast;
    two_threads.threads = 1;  // the alternative to the default's two
    defaults.preset = two_threads.preset = "ultrafast";  // what these rows were measured and are labelled with
    superfast.preset = "superfast";
    veryfast.preset = "veryfast";
    std::vector<double> png_fps, mp4_fps, two_fps, superfast_fps, veryfast_fps;
    double mp4_bytes = 0, two_bytes = 0, superfast_bytes = 0, veryfast_bytes = 0;
    auto rate = [&](bool movie, const render::VideoOptions& vo, double* bytes) {
        return pipeline_rate(in, style, frames, scratch, movie, vo, bytes);
    };
    for (int rep = 0; rep < repeats; ++rep) {
        png_fps.push_back(rate(false, defaults, nullptr));
        mp4_fps.push_back(rate(true, defaults, &mp4_bytes));
        two_fps.push_back(rate(true, two_threads, &two_bytes));
        superfast_fps.push_back(rate(true, superfast, &superfast_bytes));
        veryfast_fps.push_back(rate(true, veryfast, &veryfast_bytes));
    }
    std::filesystem::remove_all(scratch);
    const std::string csv = render_table(
        {{"render only (draw + read-back)", &draw_fps, 300, 0},
         {"render + PNG file per frame (the run's pipeline: queue, render thread, 2 PNG threads)", &png_fps, 100, 0},
         {"render + MP4, default: x264 ultrafast, 2 threads (queue, render thread, encoder thread)", &mp4_fps, 200,
          mp4_bytes},
         {"render + MP4, x264 ultrafast, 1 thread", &two_fps, 200, two_bytes},
         {"render + MP4, x264 superfast, 2 threads (smaller file)", &superfast_fps, 200, superfast_bytes},
         {"render + MP4, x264 veryfast, 2 threads (smaller still)", &veryfast_fps, 200, veryfast_bytes}},
        frames, repeats);
    std::printf("\nA 2000-frame movie (2e6 events) takes %.1f s to render and encode at the default's median "
                "rate (target: 10 s).\n",
                2000 / median(mp4_fps));
    write_file_atomic(out / "bench_render.csv", csv);
    std::cout << "wrote " << (out / "bench_render.csv").string() << "\n";
    return 0;
}

}  // namespace impulse::cli
