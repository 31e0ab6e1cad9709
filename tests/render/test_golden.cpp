// Golden-image tests: deterministic scenes and plots drawn by the renderer, compared with
// media/golden/ (see media/golden/README.md for how each was made). Thresholds per case, with
// the reason: llvmpipe is deterministic for the same Mesa build and CPU features, so on the
// machine that made the goldens the difference is 0; the allowance covers another CPU's SIMD
// width changing rasterisation order at edges (1-2 levels on antialiased edge pixels).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

#include "canvas.h"
#include "disk_renderer.h"
#include "engine.h"
#include "run/figures.h"
#include "gl_context.h"
#include "fixtures.h"
#include "golden.h"
#include "hopper.h"
#include "observe/measurements.h"

using namespace impulse;
using namespace impulse::render;
using impulse::test::check_golden;

namespace {

render::Canvas& canvas() { return test::shared_canvas(); }

SceneView view_of(const Geometry& g) {
    SceneView v;
    v.lo = g.lo;
    v.hi = g.hi;
    v.walls = g.walls;
    v.periodic = g.periodic;
    return v;
}

Image draw(const SceneView& v, const Snapshot& s, FrameStyle st) {
    DiskRenderer r(v, st);
    Image img;
    r.draw(canvas(), s, img);
    return img;
}

Snapshot hopper_snapshot(std::int64_t events, std::uint64_t seed) {
    SceneDef scene;
    scene.run.seed = seed;
    Engine e(scene);
    MeasureConfig mc;
    mc.impulses = false;
    mc.clusters = false;
    Measurements m(mc, e.size());
    std::vector<Observer*> obs{&m};
    e.run(events, obs);
    Snapshot s = e.snapshot(events);
    m.classify(s);
    return s;
}

Geometry hopper_geometry() { return build_hopper(SceneDef{}); }

using test::synthetic_results;

constexpr impulse::test::GoldenThreshold kFrame{8, 0.05, true};
constexpr impulse::test::GoldenThreshold kPlot{16, 0.1};  // text edges: FreeType coverage at glyph seams

}  // namespace

TEST_CASE("golden: hand-placed disks of both classes, smooth edges") {
    Snapshot s;
    s.radius = 0.5;
    for (int k = 0; k < 6; ++k) {  // a linear cluster of frequent disks, touching
        s.positions.emplace_back(1.5 + k * 1.0, 3.0);
        s.classes.push_back(DiskClass::Frequent);
    }
    for (int k = 0; k < 6; ++k) {  // rare disks scattered
        s.positions.emplace_back(1.0 + k * 1.6, k % 2 ? 1.0 : 4.8);
        s.classes.push_back(DiskClass::Rare);
    }
    s.positions.emplace_back(9.0, 3.0);
    s.classes.push_back(DiskClass::Parked);  // below the sieve: must not be drawn
    s.velocities.assign(s.positions.size(), Vec2(0, 0));
    SceneView v;
    v.lo = Vec2(0, 0);
    v.hi = Vec2(10, 6);
    v.walls = {make_wall({0, 0}, {10, 0}, 1, 1), make_wall({10, 0}, {10, 6}, 1, 1),
               make_wall({10, 6}, {0, 6}, 1, 1), make_wall({0, 6}, {0, 0}, 1, 1)};
    FrameStyle st;
    st.height = 240;
    st.show_time = false;
    const Image img = draw(v, s, st);
    CHECK(img.height == 240);
    CHECK(img.width == 374);  // (10 + 1.2) / (6 + 1.2) * 240 = 373.3, rounded up to even
    // Each disk's centre, whatever the golden holds: its class's fill exactly (a colour one step
    // off or a disk left out fails here even if the golden were regenerated), and the parked
    // disk not drawn. World to pixels: a 0.6 margin, 240 / 7.2 pixels per d, y up.
    const double scale = 240 / 7.2;
    for (std::size_t i = 0; i < s.positions.size(); ++i) {
        const int px = static_cast<int>(std::lround((s.positions[i].x() + 0.6) * scale));
        const int py = static_cast<int>(std::lround((6.6 - s.positions[i].y()) * scale));
        const std::uint8_t* p = img.pixel(px, py);
        const Rgba want = s.classes[i] == DiskClass::Frequent ? kFrequent
                          : s.classes[i] == DiskClass::Rare   ? kRare
                                                              : kBackground;
        INFO("disk " << i << " at pixel " << px << "," << py << ": " << int(p[0]) << "," << int(p[1]) << ","
                     << int(p[2]));
        CHECK(p[0] == want.r);
        CHECK(p[1] == want.g);
        CHECK(p[2] == want.b);
    }
    check_golden("disks_two_classes", img, kFrame);
}

TEST_CASE("golden: hopper walls and the dashed sieve alone") {
    Snapshot empty;
    FrameStyle st;
    st.height = 400;
    st.show_time = false;
    check_golden("walls_and_sieve", draw(view_of(hopper_geometry()), empty, st), kFrame);
}

TEST_CASE("golden: fixed-seed hopper at event 20000, frequent colliders coloured") {
    FrameStyle st;
    st.height = 640;
    Snapshot s = hopper_snapshot(20000, 1);
    s.flow_velocity = 0.976;  // as the flow observer would set it: the label shows v_f = 0.98
    check_golden("hopper_seed1_event20000", draw(view_of(hopper_geometry()), s, st), kFrame);
}

TEST_CASE("golden: hopper coloured by speed with a colour bar, 4x multisampled") {
    FrameStyle st;
    st.height = 480;
    st.colour_by = ColourBy::Speed;
    st.antialias = Antialias::Msaa4;
    check_golden("hopper_speed_msaa", draw(view_of(hopper_geometry()), hopper_snapshot(20000, 1), st), kFrame);
}

TEST_CASE("golden: a very small frame") {
    FrameStyle st;
    st.height = 32;
    st.show_time = false;
    const Snapshot s = hopper_snapshot(5000, 2);
    const Image img = draw(view_of(hopper_geometry()), s, st);
    CHECK(img.height == 32);
    // A disk is about a pixel, so no disk has a flat interior: the background must match
    // exactly, and at most one pixel may differ at all (0 differ on the machine that made the
    // golden; a fill one step off changes every disk's pixels, a missing disk 2 of them). On
    // another CPU whose rasterisation moves more than one edge pixel, regenerate this golden.
    constexpr impulse::test::GoldenThreshold kTiny{24, 0.5, true, 1};
    check_golden("frame_tiny", img, kTiny);
    // The threshold can fail: the same frame with every pixel that is not background one level
    // darker (what a fill one step off does to the disks' pixels), and with one disk left out
    // (each of three), is out of it.
    Image darker = img;
    for (std::size_t k = 0; k < darker.rgba.size(); k += 4)
        if (darker.rgba[k] != 255 || darker.rgba[k + 1] != 255 || darker.rgba[k + 2] != 255)
            for (int c = 0; c < 3; ++c) darker.rgba[k + c] = static_cast<std::uint8_t>(std::max(0, darker.rgba[k + c] - 1));
    CHECK_FALSE(impulse::test::within(darker, img, kTiny));
    std::vector<std::size_t> drawn;  // parked disks are not drawn: leaving one out changes nothing
    for (std::size_t i = 0; i < s.positions.size(); ++i)
        if (s.classes[i] != DiskClass::Parked) drawn.push_back(i);
    REQUIRE(drawn.size() > 100);
    for (std::size_t gone : {drawn.front(), drawn[drawn.size() / 2], drawn.back()}) {
        Snapshot fewer = s;
        fewer.positions.erase(fewer.positions.begin() + static_cast<std::ptrdiff_t>(gone));
        fewer.velocities.erase(fewer.velocities.begin() + static_cast<std::ptrdiff_t>(gone));
        fewer.classes.erase(fewer.classes.begin() + static_cast<std::ptrdiff_t>(gone));
        INFO("disk " << gone << " left out: " << render::compare(draw(view_of(hopper_geometry()), fewer, st), img).differing << " pixels differ");
        CHECK_FALSE(impulse::test::within(draw(view_of(hopper_geometry()), fewer, st), img, kTiny));
    }
}

TEST_CASE("golden: a large frame") {
    FrameStyle st;
    st.height = 2048;
    const Image img = draw(view_of(hopper_geometry()), hopper_snapshot(5000, 2), st);
    CHECK(img.height == 2048);
    check_golden("frame_large", img, kFrame);
}

TEST_CASE("golden: P(I) plot from a fixed histogram") {
    Image img;
    render_plot(canvas(), cli::impulse_plot(synthetic_results(), 0.0075, "P(I), synthetic"), img);
    check_golden("plot_impulse", img, kPlot);
}

TEST_CASE("golden: S P(S) plot from fixed cluster counts") {
    Image img;
    render_plot(canvas(), cli::cluster_plot(synthetic_results(), "clusters, synthetic"), img);
    check_golden("plot_clusters", img, kPlot);
}

TEST_CASE("golden: ratio against flow velocity with its extrapolation") {
    const std::vector<cli::RatioPoint> pts = {
        {0.83, 0.02, 26.0, 2.5}, {1.19, 0.02, 27.8, 2.6}, {1.56, 0.03, 28.7, 2.8},
        {1.95, 0.03, 33.1, 3.0}, {2.40, 0.04, 34.1, 3.5}};
    Image img;
    render_plot(canvas(), cli::ratio_plot(pts, "ratio, fixed points"), img);
    check_golden("plot_ratio", img, kPlot);
}
