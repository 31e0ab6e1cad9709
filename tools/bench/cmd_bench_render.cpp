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

int bench_render(const std::filesystem::path& out, int repeats, bool quick) {
    SceneDef scene;
    Engine eng(scene);
    eng.run(scene.run.discard);
    MeasureConfig mc;
    mc.impulses = false;
    mc.clusters = false;
    Measurements classes(mc, eng.size());
    std::vector<Observer*> obs{&classes};
    std::vector<Snapshot> snaps;
    for (int k = 0; k < 50; ++k) {
        eng.run(1000, obs);
        snaps.push_back(eng.snapshot(scene.run.discard + 1000 * (k + 1)));
        classes.classify(snaps.back());
    }
    render::SceneView view;
    view.lo = eng.geometry().lo;
    view.hi = eng.geometry().hi;
    view.walls = eng.geometry().walls;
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

    std::vector<double> draw_fps, png_fps, mp4_fps;
    {
        render::GlContext gl;
        render::Canvas canvas;
        render::DiskRenderer r(view, style);
        render::Image img;
        r.draw(canvas, snaps[0], img);  // warm-up: shader JIT, font atlas
        for (int rep = 0; rep < repeats; ++rep) {
            auto t0 = std::chrono::steady_clock::now();
            for (int f = 0; f < frames; ++f) r.draw(canvas, snaps[f % snaps.size()], img);
            double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            draw_fps.push_back(frames / s);
        }
    }
    // The run's two file paths, each through the real pipeline (FrameSink): snapshots pushed into
    // the bounded queue, timed from the first push to the last file closed.
    auto pipeline = [&](bool movie, const render::VideoOptions& vo, double* bytes) {
        BoundedQueue<Snapshot> queue(16);
        render::SinkOptions so;
        so.style = style;
        so.video = vo;
        if (movie) so.movie = scratch / "movie.mp4";
        else so.frames_dir = scratch / "frames";
        render::FrameSink sink(view, so, queue);
        const auto t0 = std::chrono::steady_clock::now();
        for (int f = 0; f < frames; ++f) queue.push(snaps[f % snaps.size()]);
        const std::string err = sink.finish();
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (!err.empty()) throw render::RenderError(err);
        if (bytes) *bytes = static_cast<double>(std::filesystem::file_size(scratch / "movie.mp4"));
        return frames / s;
    };
    // The default encoder settings, then the alternatives a user can weigh: one x264 thread,
    // and x264's next-slower presets (smaller files).
    render::VideoOptions defaults, two_threads, superfast, veryfast;
    two_threads.threads = 1;  // the alternative to the default's two
    superfast.preset = "superfast";
    veryfast.preset = "veryfast";
    std::vector<double> two_fps, superfast_fps, veryfast_fps;
    double mp4_bytes = 0, two_bytes = 0, superfast_bytes = 0, veryfast_bytes = 0;
    for (int rep = 0; rep < repeats; ++rep) {
        png_fps.push_back(pipeline(false, defaults, nullptr));
        mp4_fps.push_back(pipeline(true, defaults, &mp4_bytes));
        two_fps.push_back(pipeline(true, two_threads, &two_bytes));
        superfast_fps.push_back(pipeline(true, superfast, &superfast_bytes));
        veryfast_fps.push_back(pipeline(true, veryfast, &veryfast_bytes));
    }
    std::filesystem::remove_all(scratch);

    struct Row {
        const char* name;
        const std::vector<double>* fps;
        double target;
        double bytes;
    };
    const Row rows[] = {
        {"render only (draw + read-back)", &draw_fps, 300, 0},
        {"render + PNG file per frame (the run's pipeline: queue, render thread, 2 PNG threads)", &png_fps, 100, 0},
        {"render + MP4, default: x264 ultrafast, 2 threads (queue, render thread, encoder thread)", &mp4_fps, 200,
         mp4_bytes},
        {"render + MP4, x264 ultrafast, 1 thread", &two_fps, 200, two_bytes},
        {"render + MP4, x264 superfast, 2 threads (smaller file)", &superfast_fps, 200, superfast_bytes},
        {"render + MP4, x264 veryfast, 2 threads (smaller still)", &veryfast_fps, 200, veryfast_bytes}};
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
    const double mp4_med = median(mp4_fps);
    std::printf("\nA 2000-frame movie (2e6 events) takes %.1f s to render and encode at the default's median "
                "rate (target: 10 s).\n",
                2000 / mp4_med);
    write_file_atomic(out / "bench_render.csv", csv);
    std::cout << "wrote " << (out / "bench_render.csv").string() << "\n";
    return 0;
}

}  // namespace impulse::cli
