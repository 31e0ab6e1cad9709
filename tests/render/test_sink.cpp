// The render pipeline of a run (FrameSink): snapshots in, movie.mp4 and frames/ out. The movie is
// decoded back (libavcodec): one frame per snapshot, the frame size, and the first frame close to
// the PNG of the same snapshot (the GL-side yuv420p conversion matches the PNG's colours).
#include <catch2/catch.hpp>

#include <filesystem>

#include "engine.h"
#include "frame_sink.h"
#include "hopper.h"
#include "observe/measurements.h"
#include "video.h"

using namespace impulse;
using namespace impulse::render;

namespace {
std::filesystem::path scratch(const std::string& name) {
    auto dir = std::filesystem::temp_directory_path() / ("impulse-test-sink-" + std::to_string(::getpid())) / name;
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    return dir;
}
}  // namespace

TEST_CASE("the sink writes one movie frame per snapshot and PNGs every n-th, with matching colours") {
    SceneDef scene;
    Engine eng(scene);
    MeasureConfig mc;
    mc.impulses = mc.clusters = false;
    Measurements m(mc, eng.size());
    std::vector<Observer*> obs{&m};
    SceneView view;
    view.lo = eng.geometry().lo;
    view.hi = eng.geometry().hi;
    view.walls = eng.geometry().walls;
    const auto dir = scratch("movie");
    SinkOptions so;
    so.style.height = 320;
    so.movie = dir / "movie.mp4";
    so.frames_dir = dir / "frames";
    so.frame_every = 3;
    so.video.fps = 24;
    BoundedQueue<Snapshot> queue(2);  // small: the producer must wait, never drop
    FrameSink sink(view, so, queue);
    const int n = 10;
    for (int k = 0; k < n; ++k) {
        eng.run(1000, obs);
        Snapshot s = eng.snapshot(1000 * (k + 1));
        m.classify(s);
        queue.push(std::move(s));
    }
    REQUIRE(sink.finish().empty());
    CHECK(sink.frames() == n);
    CHECK(sink.png_frames() == 4);  // snapshots 0, 3, 6, 9
    CHECK(std::filesystem::exists(dir / "frames/frame_000009.png"));
    CHECK_FALSE(std::filesystem::exists(dir / "frames/frame_000001.png"));
    CHECK_FALSE(std::filesystem::exists(dir / "movie.mp4.tmp"));

    const DecodedVideo v = decode_video(dir / "movie.mp4");
    CHECK(v.codec == "h264");
    CHECK(v.pixel_format == "yuv420p");
    CHECK(v.frames.size() == static_cast<std::size_t>(n));
    CHECK(v.width == sink.width());
    CHECK(v.height == sink.height());
    CHECK(v.height == 320);
    CHECK(v.fps == Approx(24));
    const Image png = read_png(dir / "frames/frame_000000.png");
    const ImageDiff d = compare(v.frames.at(0), png);
    INFO("mean " << d.mean << " max " << d.max);
    // H.264 at crf 23 plus 4:2:0 chroma: small mean error; a wrong matrix, range or a flipped
    // image would give tens of levels.
    CHECK(d.mean < 3.0);
}

TEST_CASE("a sink that cannot open its movie fails before any frame") {
    BoundedQueue<Snapshot> queue(2);
    SinkOptions so;
    so.style.height = 64;
    so.movie = "/nonexistent-dir/movie.mp4";
    SceneView view;
    CHECK_THROWS_WITH(FrameSink(view, so, queue), Catch::Contains("/nonexistent-dir"));
}
