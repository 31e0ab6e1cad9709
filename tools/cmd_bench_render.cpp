// impulse bench render: frames per second of the renderer at 720x1280 with the paper's 500
// disks, median of N runs of F frames each, for (1) drawing + read-back only, (2) that + a PNG
// file per frame, (3) the whole movie path of `impulse run`: snapshots pushed into the bounded
// queue, the render thread drawing, converting and encoding movie.mp4 (timed from the first
// push to the finished file). The frames are 50 successive snapshots of a fixed-seed hopper run
// (1000 events apart, as in a run), cycled, so the encoder sees real motion.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "bench_table.h"
#include "commands.h"
#include "engine.h"
#include "frame_sink.h"
#include "gl_context.h"
#include "observe/measurements.h"
#include "output.h"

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
            t0 = std::chrono::steady_clock::now();
            for (int f = 0; f < frames; ++f) {
                r.draw(canvas, snaps[f % snaps.size()], img);
                char name[32];
                std::snprintf(name, sizeof name, "frame_%06d.png", f);
                render::write_png(scratch / name, img);
            }
            s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            png_fps.push_back(frames / s);
        }
    }
    for (int rep = 0; rep < repeats; ++rep) {
        BoundedQueue<Snapshot> queue(16);
        render::SinkOptions so;
        so.style = style;
        so.movie = scratch / "movie.mp4";
        render::FrameSink sink(view, so, queue);
        const auto t0 = std::chrono::steady_clock::now();
        for (int f = 0; f < frames; ++f) queue.push(snaps[f % snaps.size()]);
        const std::string err = sink.finish();
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (!err.empty()) {
            std::cerr << "impulse: " << err << "\n";
            return 1;
        }
        mp4_fps.push_back(frames / s);
    }
    const double mp4_bytes = static_cast<double>(std::filesystem::file_size(scratch / "movie.mp4"));
    std::filesystem::remove_all(scratch);

    struct Row {
        const char* name;
        const std::vector<double>* fps;
        double target;
    };
    const Row rows[] = {{"render only (draw + read-back)", &draw_fps, 300},
                        {"render + PNG file per frame", &png_fps, 100},
                        {"render + MP4 (the run's pipeline: queue, render thread, encoder)", &mp4_fps, 200}};
    const std::string machine = machine_description();
    std::cout << "impulse bench render: 720x1280, 500 disks, " << frames << " frames, median of " << repeats
              << " runs\nmachine: " << machine << "\n\n"
              << "| path | median frames/s | min | max | target | median / target | ms/frame |\n"
              << "|---|---|---|---|---|---|---|\n";
    std::string csv = "case,median_fps,min_fps,max_fps,target_fps,repeats,frames,machine\n";
    for (const Row& r : rows) {
        const double med = median(*r.fps);
        const double lo = *std::min_element(r.fps->begin(), r.fps->end());
        const double hi = *std::max_element(r.fps->begin(), r.fps->end());
        char line[512];
        std::snprintf(line, sizeof line, "| %s | %.0f | %.0f | %.0f | %.0f | %.2f | %.2f |\n", r.name, med, lo, hi,
                      r.target, med / r.target, 1e3 / med);
        std::cout << line;
        std::snprintf(line, sizeof line, "\"%s\",%.6g,%.6g,%.6g,%.6g,%d,%d,\"%s\"\n", r.name, med, lo, hi, r.target,
                      repeats, frames, machine.c_str());
        csv += line;
    }
    const double mp4_med = median(mp4_fps);
    std::printf("\nmovie: %.0f kB for %d frames (%.1f Mbit/s at 30 fps); a 2000-frame movie (2e6 events) "
                "takes %.1f s to render and encode at the median rate\n",
                mp4_bytes / 1e3, frames, mp4_bytes * 8 / frames * 30 / 1e6, 2000 / mp4_med);
    write_file_atomic(out / "bench_render.csv", csv);
    std::cout << "wrote " << (out / "bench_render.csv").string() << "\n";
    return 0;
}

}  // namespace impulse::cli
