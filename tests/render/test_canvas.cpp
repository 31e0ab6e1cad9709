// The canvas against closed forms: a disk's summed coverage is its area, a rectangle's its
// width x height, whatever the antialiasing; shader errors carry the GLSL log; ticks are nice.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>

#include "canvas.h"
#include "fixtures.h"
#include "disk_renderer.h"
#include "gl.h"
#include "gl_context.h"
#include "plot.h"
#include "shader.h"

using namespace impulse::render;

namespace {
Canvas& canvas() { return impulse::test::shared_canvas(); }
// Coverage summed over the frame: black on white, so darkness = coverage.
double covered(const Image& img) {
    double sum = 0;
    for (std::size_t k = 0; k < img.rgba.size(); k += 4) sum += (255.0 - img.rgba[k]) / 255.0;
    return sum;
}
}  // namespace

TEST_CASE("a context is OpenGL 3.3 core or newer on llvmpipe") {
    canvas();
    GLint major = 0, minor = 0;
    glGetIntegerv(GL_MAJOR_VERSION, &major);
    glGetIntegerv(GL_MINOR_VERSION, &minor);
    CHECK(major * 10 + minor >= 33);
}

TEST_CASE("a disk's coverage sums to its area for each antialiasing mode") {
    const Rgba black{0, 0, 0, 255};
    for (Antialias aa : {Antialias::Smooth, Antialias::None, Antialias::Msaa4}) {
        for (float r : {3.3f, 10.0f, 40.7f}) {
            Canvas& c = canvas();
            c.begin(128, 128, Rgba{255, 255, 255, 255}, aa);
            c.disk({64.2f, 63.7f}, r, black);
            const double area = std::numbers::pi * r * r;
            // Smooth: the 1-pixel ramp is exact for straight edges, second order in 1/r for curved;
            // hard edges: pixel-centre sampling, error ~ perimeter x O(1/sqrt(samples)) / r.
            const double tol = aa == Antialias::Smooth ? 0.01 : aa == Antialias::Msaa4 ? 0.03 : 0.06;
            INFO("aa " << static_cast<int>(aa) << " r " << r);
            CHECK(covered(c.end()) == Approx(area).epsilon(tol));
        }
    }
}

TEST_CASE("a rectangle covers width x height, edges at fractional pixels included") {
    Canvas& c = canvas();
    c.begin(64, 64, Rgba{255, 255, 255, 255}, Antialias::Smooth);
    c.rect(10.25f, 5.5f, 40.75f, 20.0f, Rgba{0, 0, 0, 255});
    CHECK(covered(c.end()) == Approx(30.5 * 14.5).epsilon(0.002));
}

TEST_CASE("a disk outline takes the edge colour, the inside the fill") {
    Canvas& c = canvas();
    c.begin(64, 64, Rgba{255, 255, 255, 255}, Antialias::Smooth);
    c.disk({32, 32}, 20, Rgba{0, 0, 255, 255}, Rgba{255, 0, 0, 255}, 4);
    const Image img = c.end();
    const auto* centre = img.pixel(32, 32);
    CHECK((centre[0] == 0 && centre[2] == 255));
    const auto* ring = img.pixel(32 + 18, 32);  // 18 from the centre: inside the 4-pixel outline
    CHECK((ring[0] == 255 && ring[2] == 0));
    const auto* outside = img.pixel(32 + 23, 32);
    CHECK((outside[0] == 255 && outside[1] == 255 && outside[2] == 255));
}

TEST_CASE("the image's top row is the top of the drawing") {
    Canvas& c = canvas();
    c.begin(16, 16, Rgba{255, 255, 255, 255}, Antialias::None);
    c.rect(0, 0, 16, 4, Rgba{0, 0, 0, 255});  // y down: the top four rows
    const Image img = c.end();
    CHECK(img.pixel(8, 1)[0] == 0);
    CHECK(img.pixel(8, 14)[0] == 255);
}

TEST_CASE("text is drawn and measured at its size: DejaVu Sans' own metrics") {
    // DejaVu Sans (2048 units per em): every digit advances 1303 units, a capital H stands 1493
    // units above the baseline (the font's hmtx and glyf tables). At 40 px: ten digits 254.5 px
    // (hinting rounds each advance to whole pixels: 25 or 26), H 29.2 px of ink. A font size
    // 10% off moves the width by 25 px and the ink by 3 rows, beyond the tolerances below.
    Canvas& c = canvas();
    const float size = 40;
    CHECK(c.text_width("0123456789", size) == Approx(10 * 1303.0 / 2048 * size).margin(6));
    CHECK(c.text_width("P(I) / ⟨I⟩", 20) > 60);
    c.begin(200, 80, Rgba{255, 255, 255, 255}, Antialias::Smooth);
    c.text("H", {20, 10}, size, Rgba{0, 0, 0, 255});
    const Image img = c.end();
    int top = -1, bottom = -1;  // rows with ink (more than half covered somewhere)
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x)
            if (img.pixel(x, y)[0] < 128) {
                if (top < 0) top = y;
                bottom = y;
            }
    REQUIRE(top >= 0);
    CHECK(bottom - top + 1 == Approx(1493.0 / 2048 * size).margin(1.5));
}

TEST_CASE("a shader that does not compile throws with its name and the GLSL log") {
    canvas();
    CHECK_THROWS_WITH(compile_shader(GL_FRAGMENT_SHADER, "broken.frag", "#version 330 core\nvoid main() { nope; }\n"),
                      Catch::Contains("broken.frag") && Catch::Contains("nope"));
    CHECK_THROWS_WITH(shader_source("missing.vert"), Catch::Contains("missing.vert"));
    CHECK_NOTHROW(shader_source("disk.vert"));
}

TEST_CASE("frame size follows the scene's aspect and stays even") {
    SceneView v;
    v.lo = {0, 0};
    v.hi = {10, 20};
    FrameStyle st;
    st.height = 101;
    int w = 0, h = 0;
    frame_size(v, st, w, h);
    CHECK(h == 102);
    CHECK(w % 2 == 0);
    CHECK(w == Approx(102.0 * 11.2 / 21.2).margin(2));
    st.width = 333;
    frame_size(v, st, w, h);
    CHECK(w == 334);
}

TEST_CASE("ticks are 1-2-5 steps and decades") {
    CHECK(linear_ticks(0, 1, 5) == std::vector<double>{0, 0.2, 0.4, 0.6000000000000001, 0.8, 1});
    const auto t = linear_ticks(0.83, 2.4);
    REQUIRE(t.size() >= 3);
    CHECK(t[1] - t[0] == Approx(0.5));  // range 1.57 / 6 = 0.26: the next nice step is 0.5
    CHECK(log_ticks(1e-4, 1) == std::vector<double>{1e-4, 1e-3, 1e-2, 1e-1, 1});
    // Every decade as 10^k (markup for a raised exponent), never 0.01 beside 10^-3.
    CHECK(tick_label(1e-5, 0, true) == "10^{−5}");
    CHECK(tick_label(0.01, 0, true) == "10^{−2}");
    CHECK(tick_label(1, 0, true) == "10^{0}");
    CHECK(tick_label(1000, 0, true) == "10^{3}");
    CHECK(tick_label(2.5, 0.5, false) == "2.5");
}

TEST_CASE("a plot with no finite data throws instead of drawing an empty frame") {
    PlotSpec p;
    p.series.push_back(Series{});
    Image img;
    CHECK_THROWS_AS(render_plot(canvas(), p, img), RenderError);
}

TEST_CASE("viridis runs dark to bright") {
    const Rgba a = viridis(0), b = viridis(1);
    CHECK(a.r + a.g + a.b < b.r + b.g + b.b);
    CHECK(viridis(std::nan("")).r == a.r);
}

TEST_CASE("viridis is matplotlib's: its published colours at 0, 1/4, 1/2, 3/4 and 1 within 3 levels") {
    // matplotlib's viridis (_cm_listed.py, 256 entries) at indices 0, 64, 128, 191, 255:
    // #440154, #3b528b, #21918c, #5ec962, #fde725. Any other map, or a brightened one, fails.
    struct Ref {
        double t;
        int r, g, b;
    };
    for (const Ref& c : {Ref{0, 68, 1, 84}, Ref{64 / 255.0, 59, 82, 139}, Ref{128 / 255.0, 33, 145, 140},
                         Ref{191 / 255.0, 94, 201, 98}, Ref{1, 253, 231, 37}}) {
        const Rgba v = viridis(c.t);
        INFO("t = " << c.t << ": " << int(v.r) << "," << int(v.g) << "," << int(v.b));
        CHECK(std::abs(v.r - c.r) <= 3);
        CHECK(std::abs(v.g - c.g) <= 3);
        CHECK(std::abs(v.b - c.b) <= 3);
    }
}

TEST_CASE("the label band sits above the scene: the frame keeps its height, a disk at the ceiling stays whole") {
    SceneView v;
    v.lo = {0, 0};
    v.hi = {10, 20};
    v.walls = {impulse::make_wall({0, 0}, {10, 0}, 1, 1), impulse::make_wall({10, 0}, {10, 20}, 1, 1),
               impulse::make_wall({10, 20}, {0, 20}, 1, 1), impulse::make_wall({0, 20}, {0, 0}, 1, 1)};
    FrameStyle st;
    st.height = 640;
    // A box: two rows (time, legend) of 1.5 font sizes and 0.4 of padding, font 640 / 64 = 10 px.
    CHECK(label_band_height(v, st, 640) == 34);
    int w = 0, h = 0;
    frame_size(v, st, w, h);
    CHECK(h == 640);
    CHECK(w == 322);  // (640 - 34) x 11.2 / 21.2 = 320.2, rounded up to even
    // With a sieve (a hopper) a third row, for the opening and v_f.
    SceneView hopper = v;
    hopper.walls[0].kind = impulse::WallKind::Sieve;
    CHECK(label_band_height(hopper, st, 640) == 49);
    // Too small a frame for the band gets none; so does show_time = false.
    CHECK(label_band_height(v, st, 100) == 0);
    st.show_time = false;
    CHECK(label_band_height(v, st, 640) == 0);
    st.show_time = true;

    // A disk touching the ceiling in the top-left corner: its fill is untouched by any label.
    impulse::Snapshot s;
    s.radius = 0.5;
    s.positions = {{0.5, 19.5}};
    s.classes = {impulse::DiskClass::Rare};
    DiskRenderer r(v, st);
    Image img;
    r.draw(canvas(), s, img);
    const double scale = std::min(322 / 11.2, (640 - 34) / 21.2);
    const double x0 = 0.5 * (322 - scale * 10), y_top = 34 + 0.5 * (606 - scale * 20);
    const double cx = x0 + scale * 0.5, cy = y_top + scale * 0.5, rad = scale * 0.5;
    for (const double dy : {0.0, -0.7 * rad, 0.7 * rad}) {
        const std::uint8_t* p = img.pixel(static_cast<int>(cx), static_cast<int>(cy + dy));
        INFO("dy " << dy << ": " << int(p[0]) << "," << int(p[1]) << "," << int(p[2]));
        CHECK((p[0] == kRare.r && p[1] == kRare.g && p[2] == kRare.b));
    }
    // And the ceiling lies below the band.
    CHECK(y_top > 34);
}
