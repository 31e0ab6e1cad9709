// impulse bench render: frames per second of the renderer at the default scene's frame size
// (494x1280) with the paper's 500 disks, median of N runs of F frames each, and the CPU time each
// frame costs all threads together (what bounds a run on two cores, and what a loaded machine
// changes least). The parts one at a time on one thread: (1) drawing + read-back, (2) that and
// the conversion to yuv420p; then the whole pipeline of `impulse run`, snapshots pushed into the
// bounded queue, the render thread drawing, the PNG or encoder thread writing (timed from the
// first push to the finished files): (3) movie.mp4 with the default x264 settings and with two
// others for comparison, (4) a PNG file per frame. The frames are 50 successive snapshots of a
// fixed-seed hopper run (1000 events apart, as in a run), cycled, so the encoder sees real motion.
// Then the PNG writer's settings on those frames, one thread, in memory (bench_render_png.csv).
#include <sys/resource.h>
#include <time.h>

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
#include "run/stages.h"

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
    in.view = scene_view(scene, eng.geometry());
    return in;
}

// CPU seconds of the whole process so far, every thread (llvmpipe's, x264's) included.
double process_cpu_seconds() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
           1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// One row's figures: frames per second and CPU milliseconds a frame, one of each per repeat.
struct Rates {
    std::vector<double> fps, cpu_ms;
    void add(int frames, double wall_s, double cpu_s) {
        fps.push_back(frames / wall_s);
        cpu_ms.push_back(1e3 * cpu_s / frames);
    }
};

// Drawing and reading back on this thread, and with `convert` each frame also converted to
// yuv420p as the encoder does; no files.
Rates draw_rates(const RenderInput& in, const render::FrameStyle& style, int frames, int repeats, bool convert) {
    Rates rates;
    render::GlContext gl;
    render::Canvas canvas;
    render::DiskRenderer r(in.view, style);
    render::Image img;
    r.draw(canvas, in.snaps[0], img);  // warm-up: shader JIT, font atlas
    const std::size_t w = static_cast<std::size_t>(img.width), h = static_cast<std::size_t>(img.height);
    std::vector<std::uint8_t> yuv(w * h * 3 / 2);
    for (int rep = 0; rep < repeats; ++rep) {
        const double c0 = process_cpu_seconds();
        auto t0 = std::chrono::steady_clock::now();
        for (int f = 0; f < frames; ++f) {
            r.draw(canvas, in.snaps[f % in.snaps.size()], img);
            if (convert)
                render::rgba_to_yuv420(img, yuv.data(), img.width, yuv.data() + w * h, yuv.data() + w * h * 5 / 4,
                                       img.width / 2);
        }
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        rates.add(frames, s, process_cpu_seconds() - c0);
    }
    return rates;
}

// One of the run's two file paths through the real pipeline (FrameSink): snapshots pushed into
// the bounded queue, timed from the first push to the last file closed. Frames per second; the
// movie's size into `bytes` when given.
void pipeline_rate(const RenderInput& in, const render::FrameStyle& style, int frames,
                   const std::filesystem::path& scratch, bool movie, const render::VideoOptions& vo, double* bytes,
                   Rates& rates, const render::PngOptions& po = {}) {
    BoundedQueue<Snapshot> queue(16);
    render::SinkOptions so;
    so.style = style;
    so.video = vo;
    so.png = po;
    if (movie) so.movie = scratch / "movie.mp4";
    else so.frames_dir = scratch / "frames";
    if (!movie) std::filesystem::remove_all(so.frames_dir);
    render::FrameSink sink(in.view, so, queue);
    const double c0 = process_cpu_seconds();
    const auto t0 = std::chrono::steady_clock::now();
    for (int f = 0; f < frames; ++f) queue.push(in.snaps[f % in.snaps.size()]);
    const std::string err = sink.finish();
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!err.empty()) throw render::RenderError(err);
    rates.add(frames, s, process_cpu_seconds() - c0);
    if (bytes) *bytes = static_cast<double>(std::filesystem::file_size(scratch / "movie.mp4"));
}

// The PNG writer's settings on the rendered frames themselves: every distinct frame (the 50
// snapshots) drawn once, then encoded in memory on this thread with each setting, the settings
// interleaved round by round; the CPU time of this thread alone a frame (the compression, none of
// the pipeline's hand-offs or file writes) and the bytes a frame.
struct PngSetting {
    std::string name;
    render::PngOptions options;
    std::vector<double> cpu_ms;
    double bytes = 0;
};

std::vector<PngSetting> png_settings(const RenderInput& in, const render::FrameStyle& style, int repeats) {
    using render::PngFilter;
    std::vector<render::Image> frames;
    {
        render::GlContext gl;
        render::Canvas canvas;
        render::DiskRenderer r(in.view, style);
        for (const Snapshot& s : in.snaps) {
            frames.emplace_back();
            r.draw(canvas, s, frames.back());
        }
    }
    auto opt = [](int level, PngFilter f, int strategy, bool rgb) {
        render::PngOptions o;
        o.compression = level;
        o.filter = f;
        o.strategy = strategy;
        o.rgb_when_opaque = rgb;
        return o;
    };
    constexpr int kDefault = 0, kRle = 3, kFixed = 4;  // zlib's Z_DEFAULT_STRATEGY, Z_RLE, Z_FIXED
    std::vector<PngSetting> set = {
        {"default: RGB (alpha is opaque), level 1, no filter, Z_RLE", render::PngOptions{}, {}, 0},
        {"RGB, level 1, no filter, zlib's default strategy", opt(1, PngFilter::None, kDefault, true), {}, 0},
        {"RGBA, level 1, no filter (the previous default)", opt(1, PngFilter::None, -1, false), {}, 0},
        {"RGB, level 2, no filter", opt(2, PngFilter::None, -1, true), {}, 0},
        {"RGB, level 3, no filter", opt(3, PngFilter::None, -1, true), {}, 0},
        {"RGB, level 1, no filter, Z_FIXED", opt(1, PngFilter::None, kFixed, true), {}, 0},
        {"RGB, level 1, sub filter", opt(1, PngFilter::Sub, kDefault, true), {}, 0},
        {"RGB, level 1, sub filter, Z_RLE", opt(1, PngFilter::Sub, kRle, true), {}, 0},
        {"RGB, level 1, up filter", opt(1, PngFilter::Up, kDefault, true), {}, 0},
        {"RGB, level 1, up filter, Z_RLE", opt(1, PngFilter::Up, kRle, true), {}, 0},
        {"RGB, level 1, paeth filter", opt(1, PngFilter::Paeth, kDefault, true), {}, 0},
        {"RGBA, libpng's defaults (level 6, adaptive filters)", opt(6, PngFilter::Adaptive, -1, false), {}, 0},
    };
    for (int rep = 0; rep < repeats; ++rep)
        for (PngSetting& p : set) {
            double bytes = 0;
            const double c0 = thread_cpu_seconds();
            for (const render::Image& f : frames) bytes += static_cast<double>(render::encode_png(f, p.options).size());
            p.cpu_ms.push_back(1e3 * (thread_cpu_seconds() - c0) / static_cast<double>(frames.size()));
            p.bytes = bytes / static_cast<double>(frames.size());
        }
    return set;
}

// Prints the PNG settings' table; returns its CSV.
std::string png_table(const std::vector<PngSetting>& set, int width, int height, int repeats) {
    const std::string machine = machine_description();
    std::cout << "\nPNG settings, " << width << "x" << height << ", the 50 frames encoded in memory on one thread, median of "
              << repeats << " rounds:\n\n| setting | CPU ms/frame | min | max | kB/frame |\n|---|---|---|---|---|\n";
    std::string csv = "setting,cpu_ms_per_frame,min_cpu_ms,max_cpu_ms,kbytes_per_frame,repeats,frames,width,height,machine\n";
    for (const PngSetting& p : set) {
        const double med = median(p.cpu_ms);
        const double lo = *std::min_element(p.cpu_ms.begin(), p.cpu_ms.end());
        const double hi = *std::max_element(p.cpu_ms.begin(), p.cpu_ms.end());
        char line[512];
        std::snprintf(line, sizeof line, "| %s | %.2f | %.2f | %.2f | %.1f |\n", p.name.c_str(), med, lo, hi, p.bytes / 1e3);
        std::cout << line;
        std::snprintf(line, sizeof line, "\"%s\",%.4g,%.4g,%.4g,%.4g,%d,50,%d,%d,\"%s\"\n", p.name.c_str(), med, lo, hi,
                      p.bytes / 1e3, repeats, width, height, machine.c_str());
        csv += line;
    }
    return csv;
}

struct Row {
    std::string name;
    const Rates* rates;
    double target;
    double bytes;
};

// "x264 superfast b-adapt=0, crf 25, 2 threads": what a row's movie was encoded with.
std::string x264_label(const render::VideoOptions& vo) {
    std::string s = std::string("x264 ") + vo.preset;
    if (vo.tune && *vo.tune) s += std::string(" + ") + vo.tune + " tune";
    if (vo.x264_params && *vo.x264_params) s += std::string(" ") + vo.x264_params;
    return s + ", crf " + std::to_string(vo.crf) + ", " + std::to_string(vo.threads) +
           (vo.threads == 1 ? " thread" : " threads");
}

// Prints the table; returns the CSV.
std::string render_table(const std::vector<Row>& rows, int width, int height, int frames, int repeats) {
    const std::string machine = machine_description();
    std::cout << "impulse bench render: " << width << "x" << height << " (the default frame), 500 disks, " << frames
              << " frames, median of " << repeats << " runs\nmachine: " << machine << "\n\n"
              << "| path | median frames/s | min | max | target | median / target | ms/frame | CPU ms/frame | movie "
                 "Mbit/s at 30 fps |\n"
              << "|---|---|---|---|---|---|---|---|---|\n";
    std::string csv =
        "case,median_fps,min_fps,max_fps,target_fps,cpu_ms_per_frame,mbit_per_s_at_30fps,repeats,frames,width,height,"
        "machine\n";
    for (const Row& r : rows) {
        const std::vector<double>& fps = r.rates->fps;
        const double med = median(fps);
        const double cpu = median(r.rates->cpu_ms);
        const double lo = *std::min_element(fps.begin(), fps.end());
        const double hi = *std::max_element(fps.begin(), fps.end());
        const double mbit = r.bytes * 8 / frames * 30 / 1e6;
        char rate[32] = "-";
        if (r.bytes > 0) std::snprintf(rate, sizeof rate, "%.1f", mbit);
        char line[768];
        std::snprintf(line, sizeof line, "| %s | %.0f | %.0f | %.0f | %.0f | %.2f | %.2f | %.2f | %s |\n",
                      r.name.c_str(), med, lo, hi, r.target, med / r.target, 1e3 / med, cpu, rate);
        std::cout << line;
        std::snprintf(line, sizeof line, "\"%s\",%.6g,%.6g,%.6g,%.6g,%.4g,%.4g,%d,%d,%d,%d,\"%s\"\n", r.name.c_str(),
                      med, lo, hi, r.target, cpu, mbit, repeats, frames, width, height, machine.c_str());
        csv += line;
    }
    return csv;
}

}  // namespace

int bench_render(const std::filesystem::path& out, int repeats, bool quick) {
    const RenderInput in = render_input();
    const SceneDef def;  // the default scene: its frame and encoder settings (it outlives the options' pointers)
    const render::FrameStyle style = frame_style(def.output);
    int width = 0, height = 0;
    render::frame_size(in.view, style, width, height);
    const int frames = quick ? 40 : 300;
    if (auto err = make_output_dir(out); !err.empty()) {
        std::cerr << "impulse: " << err << "\n";
        return 2;
    }
    const std::filesystem::path scratch = out / "bench-render-scratch";
    std::filesystem::create_directories(scratch);
    struct RemoveAtExit {  // also when a pipeline throws: no scratch folder is left behind
        std::filesystem::path path;
        ~RemoveAtExit() {
            std::error_code ec;
            std::filesystem::remove_all(path, ec);
        }
    } remove_scratch{scratch};
    const Rates draw = draw_rates(in, style, frames, repeats, false);
    const Rates draw_convert = draw_rates(in, style, frames, repeats, true);
    // The default encoder settings (a default scene's), then two to weigh them against: the
    // previous default, the same without b-adapt=0 (x264 choosing where B-frames go), and
    // ultrafast at crf 23 (faster, three times the bitrate, with ghost outlines).
    render::VideoOptions defaults, adaptive, ultrafast;
    defaults.preset = def.output.video_preset.c_str();
    defaults.crf = static_cast<int>(def.output.video_crf);
    adaptive = defaults;
    adaptive.x264_params = "";
    ultrafast.preset = "ultrafast";
    ultrafast.crf = 23;
    ultrafast.x264_params = "";  // no B-frames to place
    Rates png, png_zdefault, mp4, mp4_adaptive, mp4_ultrafast;
    render::PngOptions zdefault;
    zdefault.strategy = 0;  // zlib's default strategy: 8% slower than Z_RLE, files 30% smaller
    double mp4_bytes = 0, adaptive_bytes = 0, ultrafast_bytes = 0;
    auto rate = [&](bool movie, const render::VideoOptions& vo, double* bytes, Rates& rates) {
        pipeline_rate(in, style, frames, scratch, movie, vo, bytes, rates);
    };
    // Interleaved, so that a change in the machine's load falls on every row alike.
    for (int rep = 0; rep < repeats; ++rep) {
        rate(false, defaults, nullptr, png);
        pipeline_rate(in, style, frames, scratch, false, defaults, nullptr, png_zdefault, zdefault);
        rate(true, defaults, &mp4_bytes, mp4);
        rate(true, adaptive, &adaptive_bytes, mp4_adaptive);
        rate(true, ultrafast, &ultrafast_bytes, mp4_ultrafast);
    }
    const std::string pipeline = " (queue, render thread, encoder thread)";
    const std::string csv = render_table(
        {{"render only (draw + read-back, one thread)", &draw, 350, 0},
         {"render + yuv420p conversion (one thread)", &draw_convert, 350, 0},
         {"render + MP4, default: " + x264_label(defaults) + pipeline, &mp4, 350, mp4_bytes},
         {"render + MP4, previous default: " + x264_label(adaptive) + " (adaptive B-frames)" + pipeline, &mp4_adaptive, 350, adaptive_bytes},
         {"render + MP4, " + x264_label(ultrafast) + pipeline, &mp4_ultrafast, 350, ultrafast_bytes},
         {"render + PNG file per frame, default: RGB, zlib level 1, Z_RLE (queue, render thread, 2 PNG threads)", &png, 150,
          0},
         {"render + PNG file per frame, zlib's default strategy (queue, render thread, 2 PNG threads)", &png_zdefault,
          150, 0}},
        width, height, frames, repeats);
    std::printf("\nA 2000-frame movie (2e6 events) takes %.1f s to render and encode at the default's median "
                "rate (target: %.1f s).\n",
                2000 / median(mp4.fps), 2000 / 350.0);
    write_file_atomic(out / "bench_render.csv", csv);
    const std::string png_csv = png_table(png_settings(in, style, repeats), width, height, repeats);
    write_file_atomic(out / "bench_render_png.csv", png_csv);
    std::cout << "wrote " << (out / "bench_render.csv").string() << " and " << (out / "bench_render_png.csv").string()
              << "\n";
    return 0;
}

}  // namespace impulse::cli
