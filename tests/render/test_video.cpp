// H.264 MP4 movies: encode small synthetic frames, decode them back through libavformat, and
// check what a browser relies on (codec, pixel format, frame rate, timestamps) plus the
// temporary-file discipline of VideoEncoder.
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "scene.h"
#include "video.h"

namespace fs = std::filesystem;
namespace render = impulse::render;

namespace {

// A fresh folder per test, so parallel ctest runs never share a movie.
struct TempDir {
    fs::path path;
    TempDir() {
        std::random_device rd;
        const auto now = std::chrono::steady_clock::now().time_since_epoch().count();
        path = fs::temp_directory_path() /
               ("impulse_video_" + std::to_string(now) + "_" + std::to_string(rd()));
        fs::create_directories(path);
    }
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(path, ec);
    }
};

fs::path tmp_of(const fs::path& p) {
    fs::path t = p;
    t += ".tmp";
    return t;
}

// Frame k: a flat background whose colour changes with k, and a white 16x16 square moving right
// by 4 pixels a frame. Edges fall on even pixels, so 2x2 chroma blocks never straddle them.
render::Image test_frame(int k, int w = 64, int h = 48) {
    render::Image img(w, h);
    const auto r = static_cast<std::uint8_t>(40 + 20 * k);
    const auto g = static_cast<std::uint8_t>(200 - 15 * k);
    const auto b = static_cast<std::uint8_t>(90 + 10 * (k % 5));
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            std::uint8_t* p = img.pixel(x, y);
            const bool in_square = x >= 4 * k && x < 4 * k + 16 && y >= 16 && y < 32;
            p[0] = in_square ? 255 : r;
            p[1] = in_square ? 255 : g;
            p[2] = in_square ? 255 : b;
            p[3] = 255;
        }
    return img;
}

// Mean absolute difference over R, G, B (the decoder's alpha is always opaque).
double mean_rgb_difference(const render::Image& a, const render::Image& b) {
    REQUIRE(a.width == b.width);
    REQUIRE(a.height == b.height);
    double sum = 0;
    for (std::size_t i = 0; i < a.rgba.size(); i += 4)
        for (std::size_t c = 0; c < 3; ++c)
            sum += std::abs(int(a.rgba[i + c]) - int(b.rgba[i + c]));
    return sum / (3.0 * a.width * a.height);
}

void encode_frames(const fs::path& movie, int n, const render::VideoOptions& options = {}) {
    render::VideoEncoder enc(movie, 64, 48, options);
    for (int k = 0; k < n; ++k) enc.add(test_frame(k));
    CHECK(enc.frames() == n);
    enc.finish();
}

// BT.709 in limited range as the standard writes it (ITU-R BT.709 and BT.601's scaling to
// 16..235 and 16..240), in double: the independent truth for the encoder's own conversion.
struct Yuv {
    double y, u, v;
};
Yuv bt709_limited(double r, double g, double b) {
    const double kr = 0.2126, kb = 0.0722, kg = 1 - kr - kb;
    const double luma = kr * r + kg * g + kb * b;
    return {16 + 219 * luma / 255, 128 + 224 * (b - luma) / (2 * (1 - kb)) / 255,
            128 + 224 * (r - luma) / (2 * (1 - kr)) / 255};
}

render::Image flat_image(int w, int h, const std::uint8_t (&c)[3]) {
    render::Image img(w, h);
    for (std::size_t i = 0; i < img.rgba.size(); i += 4) {
        img.rgba[i] = c[0];
        img.rgba[i + 1] = c[1];
        img.rgba[i + 2] = c[2];
        img.rgba[i + 3] = 255;
    }
    return img;
}

}  // namespace

TEST_CASE("rgba_to_yuv420 gives BT.709 limited range, rounded, for flat colours", "[video][yuv]") {
    // The primaries are where a BT.601 matrix would show (red's Y is 81 there, not 63); the
    // frames' own colours (rare grey, frequent red) are what the movies are made of.
    const std::uint8_t colours[][3] = {{255, 255, 255}, {0, 0, 0},       {255, 0, 0},    {0, 255, 0},
                                       {0, 0, 255},     {200, 120, 40},  {178, 178, 178}, {214, 39, 40}};
    const int w = 6, h = 4;
    for (const auto& c : colours) {
        INFO("colour " << int(c[0]) << " " << int(c[1]) << " " << int(c[2]));
        std::vector<std::uint8_t> y(w * h), u(w / 2 * h / 2), v(u.size());
        render::rgba_to_yuv420(flat_image(w, h, c), y.data(), w, u.data(), v.data(), w / 2);
        const Yuv e = bt709_limited(c[0], c[1], c[2]);
        for (std::uint8_t s : y) CHECK(int(s) == int(std::lround(e.y)));
        for (std::uint8_t s : u) CHECK(int(s) == int(std::lround(e.u)));
        for (std::uint8_t s : v) CHECK(int(s) == int(std::lround(e.v)));
    }
}

TEST_CASE("rgba_to_yuv420 averages each 2x2 block for chroma and keeps luma per pixel", "[video][yuv]") {
    // Blocks of 2x2 pixels, each block red and blue in a checkerboard and the next block white:
    // a chroma sample is the conversion of its own block's mean colour, untouched by its
    // neighbours, and every luma sample its own pixel's. Planes are written with strides wider
    // than the rows, and the bytes past each row stay as they were.
    const int w = 8, h = 4, ys = 11, cs = 7;
    render::Image img(w, h);
    for (int row = 0; row < h; ++row)
        for (int x = 0; x < w; ++x) {
            std::uint8_t* p = img.pixel(x, row);
            const bool white = (x / 2) % 2 == 1;
            const bool red = (x + row) % 2 == 0;
            p[0] = white || red ? 255 : 0;
            p[1] = white ? 255 : 0;
            p[2] = white || !red ? 255 : 0;
            p[3] = 255;
        }
    std::vector<std::uint8_t> y(ys * h, 7), u(cs * h / 2, 7), v(cs * h / 2, 7);
    render::rgba_to_yuv420(img, y.data(), ys, u.data(), v.data(), cs);
    for (int row = 0; row < h; ++row)
        for (int x = 0; x < ys; ++x) {
            INFO("luma " << x << "," << row);
            if (x >= w) {
                CHECK(int(y[row * ys + x]) == 7);
                continue;
            }
            const std::uint8_t* p = img.pixel(x, row);
            CHECK(int(y[row * ys + x]) == int(std::lround(bt709_limited(p[0], p[1], p[2]).y)));
        }
    const Yuv mixed = bt709_limited(127.5, 0, 127.5), white = bt709_limited(255, 255, 255);
    for (int row = 0; row < h / 2; ++row)
        for (int x = 0; x < cs; ++x) {
            INFO("chroma " << x << "," << row);
            if (x >= w / 2) {
                CHECK(int(u[row * cs + x]) == 7);
                CHECK(int(v[row * cs + x]) == 7);
                continue;
            }
            const Yuv& e = x % 2 == 1 ? white : mixed;
            CHECK(int(u[row * cs + x]) == int(std::lround(e.u)));
            CHECK(int(v[row * cs + x]) == int(std::lround(e.v)));
        }
}

TEST_CASE("rgba_to_yuv420 refuses odd sizes and short strides", "[video][yuv]") {
    std::vector<std::uint8_t> planes(64 * 64, 0);
    std::uint8_t* p = planes.data();
    CHECK_THROWS_AS(render::rgba_to_yuv420(render::Image(5, 4), p, 5, p, p, 3), render::RenderError);
    CHECK_THROWS_AS(render::rgba_to_yuv420(render::Image(4, 3), p, 4, p, p, 2), render::RenderError);
    CHECK_THROWS_AS(render::rgba_to_yuv420(render::Image(8, 4), p, 7, p, p, 4), render::RenderError);
    CHECK_THROWS_AS(render::rgba_to_yuv420(render::Image(8, 4), p, 8, p, p, 3), render::RenderError);
}

TEST_CASE("ten frames round-trip through an H.264 MP4", "[video]") {
    TempDir dir;
    const fs::path movie = dir.path / "movie.mp4";
    render::VideoOptions options;
    options.fps = 25;
    encode_frames(movie, 10, options);

    const render::DecodedVideo v = render::decode_video(movie);
    CHECK(v.width == 64);
    CHECK(v.height == 48);
    CHECK(v.codec == "h264");
    CHECK(v.pixel_format == "yuv420p");
    CHECK(v.fps == Approx(25.0).margin(1e-9));
    REQUIRE(v.frames.size() == 10);
    REQUIRE(v.pts.size() == 10);
    CHECK(v.time_base > 0);
    for (std::size_t k = 0; k < v.frames.size(); ++k) {
        INFO("frame " << k);
        if (k > 0) CHECK(v.pts[k] > v.pts[k - 1]);
        CHECK(std::abs(static_cast<double>(v.pts[k]) * v.time_base -
                       static_cast<double>(k) / 25.0) < 1e-6);
        CHECK(v.frames[k].width == 64);
        CHECK(v.frames[k].height == 48);
        // Each decoded frame matches its own input, which also shows they come back in order.
        CHECK(mean_rgb_difference(v.frames[k], test_frame(static_cast<int>(k))) < 3.0);
    }
}

TEST_CASE("a movie says its chroma sits at the centre of each 2x2 block, as it is computed", "[video]") {
    // rgba_to_yuv420 averages each block; H.264's default siting ("left") would make a player
    // that honours it shift chroma by half a pixel.
    TempDir dir;
    const fs::path path = dir.path / "site.mp4";
    encode_frames(path, 3);
    CHECK(render::decode_video(path, 1).chroma_location == "center");
}

TEST_CASE("the movie encoder's defaults are the scene's", "[video]") {
    const render::VideoOptions o;
    const impulse::SceneDef s;
    CHECK(std::string(o.preset) == s.output.video_preset);
    CHECK(o.crf == static_cast<int>(s.output.video_crf));
    CHECK(o.fps == static_cast<int>(s.output.fps));
}

TEST_CASE("a movie keeps saturated colours through the BT.709 round trip", "[video]") {
    // Saturated primaries are where a BT.601/BT.709 mix-up shows (tens of levels off).
    TempDir dir;
    const fs::path movie = dir.path / "primaries.mp4";
    const std::uint8_t colours[4][3] = {{255, 0, 0}, {0, 255, 0}, {0, 0, 255}, {200, 120, 40}};
    {
        render::VideoEncoder enc(movie, 32, 32);
        for (const auto& c : colours) {
            render::Image img(32, 32);
            for (std::size_t i = 0; i < img.rgba.size(); i += 4) {
                img.rgba[i] = c[0];
                img.rgba[i + 1] = c[1];
                img.rgba[i + 2] = c[2];
                img.rgba[i + 3] = 255;
            }
            enc.add(img);
        }
        enc.finish();
    }
    const render::DecodedVideo v = render::decode_video(movie);
    REQUIRE(v.frames.size() == 4);
    for (std::size_t k = 0; k < 4; ++k) {
        const std::uint8_t* p = v.frames[k].pixel(16, 16);
        INFO("colour " << k << " decoded as " << int(p[0]) << " " << int(p[1]) << " " << int(p[2]));
        for (int c = 0; c < 3; ++c) CHECK(std::abs(int(p[c]) - int(colours[k][c])) <= 6);
        CHECK(p[3] == 255);
    }
}

TEST_CASE("add_yuv honours the frame's line stride", "[video]") {
    // 40 pixels wide: chroma rows of 20 bytes, never a multiple of libav's plane alignment, so
    // a copy that ignored linesize would shear the picture.
    TempDir dir;
    const fs::path movie = dir.path / "yuv.mp4";
    const int w = 40, h = 24;
    std::vector<std::uint8_t> y(static_cast<std::size_t>(w) * h);
    std::vector<std::uint8_t> u(static_cast<std::size_t>(w / 2) * (h / 2), 128);
    std::vector<std::uint8_t> v(u.size(), 128);
    for (int row = 0; row < h; ++row)
        for (int x = 0; x < w; ++x)
            y[static_cast<std::size_t>(row) * w + x] = static_cast<std::uint8_t>(40 + 4 * x);
    {
        render::VideoEncoder enc(movie, w, h);
        enc.add_yuv(y.data(), u.data(), v.data());
        enc.add_yuv(y.data(), u.data(), v.data());
        CHECK(enc.frames() == 2);
        enc.finish();
    }
    const render::DecodedVideo d = render::decode_video(movie);
    REQUIRE(d.frames.size() == 2);
    // Neutral chroma: grey levels, limited range Y expanded to 0..255.
    double sum = 0;
    for (int row = 0; row < h; ++row)
        for (int x = 0; x < w; ++x) {
            const double expected = (40.0 + 4 * x - 16.0) * 255.0 / 219.0;
            const std::uint8_t* p = d.frames[0].pixel(x, row);
            for (int c = 0; c < 3; ++c) sum += std::abs(p[c] - expected);
        }
    CHECK(sum / (3.0 * w * h) < 3.0);
}

TEST_CASE("movies of narrow widths convert without overrunning rows", "[video]") {
    // swscale's SIMD strays past packed RGBA rows for some widths (below 8 on input, width % 16
    // >= 8 on output); this used to corrupt the heap in decode_video at width 40. The encoder
    // now converts with its own code, which reads exactly each row.
    TempDir dir;
    for (int w : {2, 6, 8, 10, 24, 40, 58, 72, 718}) {
        INFO("width " << w);
        const fs::path movie = dir.path / ("w" + std::to_string(w) + ".mp4");
        const render::Image img = test_frame(0, w, 18);
        {
            render::VideoEncoder enc(movie, w, 18);
            enc.add(img);
            enc.add(img);
            enc.finish();
        }
        const render::DecodedVideo v = render::decode_video(movie);
        REQUIRE(v.frames.size() == 2);
        CHECK(v.frames[1].width == w);
        CHECK(v.frames[1].height == 18);
    }
}

TEST_CASE("finish renames the temporary movie into place and is idempotent", "[video]") {
    TempDir dir;
    const fs::path movie = dir.path / "final.mp4";
    render::VideoEncoder enc(movie, 64, 48);
    enc.add(test_frame(0));
    enc.add(test_frame(1));
    CHECK(fs::exists(tmp_of(movie)));
    CHECK_FALSE(fs::exists(movie));
    enc.finish();
    CHECK_FALSE(fs::exists(tmp_of(movie)));
    REQUIRE(fs::exists(movie));
    CHECK(fs::file_size(movie) > 0);
    CHECK_NOTHROW(enc.finish());
    CHECK(fs::exists(movie));
    CHECK_THROWS_AS(enc.add(test_frame(2)), render::RenderError);
    CHECK(render::decode_video(movie).frames.size() == 2);
}

TEST_CASE("an encoder destroyed without finish leaves no file behind", "[video]") {
    TempDir dir;
    const fs::path movie = dir.path / "abandoned.mp4";
    {
        render::VideoEncoder enc(movie, 64, 48);
        for (int k = 0; k < 3; ++k) enc.add(test_frame(k));
        CHECK(fs::exists(tmp_of(movie)));
    }
    CHECK_FALSE(fs::exists(tmp_of(movie)));
    CHECK_FALSE(fs::exists(movie));
    CHECK(fs::is_empty(dir.path));
}

TEST_CASE("odd movie sizes are refused", "[video]") {
    TempDir dir;
    const fs::path movie = dir.path / "odd.mp4";
    CHECK_THROWS_AS(render::VideoEncoder(movie, 63, 48), render::RenderError);
    CHECK_THROWS_AS(render::VideoEncoder(movie, 64, 47), render::RenderError);
    CHECK_THROWS_AS(render::VideoEncoder(movie, 0, 48), render::RenderError);
    CHECK_THROWS_WITH(render::VideoEncoder(movie, 63, 47), Catch::Contains("63x47"));
    CHECK(fs::is_empty(dir.path));
}

TEST_CASE("a frame of the wrong size is refused and the movie goes on", "[video]") {
    TempDir dir;
    const fs::path movie = dir.path / "sizes.mp4";
    render::VideoEncoder enc(movie, 64, 48);
    enc.add(test_frame(0));
    CHECK_THROWS_AS(enc.add(render::Image(32, 24)), render::RenderError);
    CHECK_THROWS_AS(enc.add(render::Image(48, 64)), render::RenderError);
    CHECK_THROWS_WITH(enc.add(render::Image(32, 24)),
                      Catch::Contains("32x24") && Catch::Contains("64x48"));
    CHECK(enc.frames() == 1);
    // A caller's mistake does not poison the encoder.
    enc.add(test_frame(1));
    enc.finish();
    CHECK(render::decode_video(movie).frames.size() == 2);
}

TEST_CASE("movie timestamps stay k over fps with B-frames", "[video]") {
    // "medium" reorders frames; the edit list the muxer writes must still start the movie at 0.
    TempDir dir;
    const fs::path movie = dir.path / "bframes.mp4";
    render::VideoOptions options;
    options.fps = 30;
    options.preset = "medium";
    encode_frames(movie, 12, options);
    const render::DecodedVideo v = render::decode_video(movie);
    REQUIRE(v.frames.size() == 12);
    CHECK(v.fps == Approx(30.0).margin(1e-9));
    for (std::size_t k = 0; k < v.pts.size(); ++k) {
        INFO("frame " << k);
        CHECK(std::abs(static_cast<double>(v.pts[k]) * v.time_base -
                       static_cast<double>(k) / 30.0) < 1e-6);
        CHECK(mean_rgb_difference(v.frames[k], test_frame(static_cast<int>(k))) < 3.0);
    }
}

TEST_CASE("decode_video stops at max_frames and names a missing file", "[video]") {
    TempDir dir;
    const fs::path movie = dir.path / "short.mp4";
    encode_frames(movie, 6);
    const render::DecodedVideo three = render::decode_video(movie, 3);
    CHECK(three.frames.size() == 3);
    CHECK(three.pts.size() == 3);
    const render::DecodedVideo none = render::decode_video(movie, 0);
    CHECK(none.frames.empty());
    CHECK(none.width == 64);
    CHECK(none.codec == "h264");

    const fs::path missing = dir.path / "missing.mp4";
    CHECK_THROWS_AS(render::decode_video(missing), render::RenderError);
    CHECK_THROWS_WITH(render::decode_video(missing), Catch::Contains("missing.mp4"));
}

TEST_CASE("a movie in a folder that does not exist is reported with its path", "[video]") {
    TempDir dir;
    const fs::path movie = dir.path / "no" / "such" / "movie.mp4";
    CHECK_THROWS_AS(render::VideoEncoder(movie, 64, 48), render::RenderError);
    CHECK_THROWS_WITH(render::VideoEncoder(movie, 64, 48),
                      Catch::Contains("movie.mp4.tmp") && Catch::Contains("No such file"));
    CHECK(fs::is_empty(dir.path));
}

TEST_CASE("an unknown x264 preset is reported and leaves no file", "[video]") {
    TempDir dir;
    const fs::path movie = dir.path / "preset.mp4";
    render::VideoOptions options;
    options.preset = "no-such-preset";
    CHECK_THROWS_WITH(render::VideoEncoder(movie, 64, 48, options),
                      Catch::Contains("no-such-preset"));
    CHECK(fs::is_empty(dir.path));
}

namespace {
// The whole file as bytes: x264 writes its settings as text into the first frame's SEI.
std::string file_bytes(const fs::path& p) {
    std::FILE* f = std::fopen(p.c_str(), "rb");
    REQUIRE(f);
    std::string s;
    char buf[4096];
    for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) s.append(buf, n);
    std::fclose(f);
    return s;
}
}  // namespace

TEST_CASE("the x264 options reach the encoder: fixed B-frames, no 8x8 transform, no scene cuts by default", "[video]") {
    TempDir dir;
    const fs::path fixed = dir.path / "fixed.mp4", adaptive = dir.path / "adaptive.mp4";
    encode_frames(fixed, 12);  // the defaults: superfast, b-adapt=0, no 8x8 transform, no scene cuts
    render::VideoOptions options;
    options.x264_params = "";
    encode_frames(adaptive, 12, options);
    // x264's own record of what it ran with, read from the stream it wrote.
    CHECK(file_bytes(fixed).find("b_adapt=0") != std::string::npos);
    CHECK(file_bytes(fixed).find("8x8dct=0") != std::string::npos);
    CHECK(file_bytes(fixed).find("scenecut=0") != std::string::npos);
    CHECK(file_bytes(adaptive).find("8x8dct=1") != std::string::npos);
    CHECK(file_bytes(adaptive).find("b_adapt=1") != std::string::npos);
    CHECK(file_bytes(adaptive).find("b_adapt=0") == std::string::npos);
    // Still B-frames (superfast's 3), so the movie reorders and keeps k / fps.
    CHECK(file_bytes(fixed).find("bframes=3") != std::string::npos);
    const render::DecodedVideo v = render::decode_video(fixed);
    REQUIRE(v.frames.size() == 12);
    for (std::size_t k = 0; k < v.frames.size(); ++k)
        CHECK(mean_rgb_difference(v.frames[k], test_frame(static_cast<int>(k))) < 3.0);

}

namespace {

// Part p of a joined movie: `n` flat frames, frame k of the whole movie in colour `first + k`,
// so every decoded frame says which input frame it came from.
render::Image flat_frame(int index, int w = 64, int h = 48) {
    render::Image img(w, h);
    const auto r = static_cast<std::uint8_t>(30 + 17 * index);
    const auto g = static_cast<std::uint8_t>(220 - 13 * index);
    const auto b = static_cast<std::uint8_t>(60 + 29 * (index % 7));
    for (std::size_t i = 0; i < img.rgba.size(); i += 4) {
        img.rgba[i] = r;
        img.rgba[i + 1] = g;
        img.rgba[i + 2] = b;
        img.rgba[i + 3] = 255;
    }
    return img;
}

void encode_part(const fs::path& movie, int first, int n, const render::VideoOptions& options,
                 int w = 64, int h = 48) {
    render::VideoEncoder enc(movie, w, h, options);
    for (int k = 0; k < n; ++k) enc.add(flat_frame(first + k, w, h));
    enc.finish();
}

// Consecutive parts of counts[p] frames, numbered on from one part to the next.
std::vector<fs::path> encode_parts(const fs::path& dir, const render::VideoOptions& options,
                                   const std::vector<int>& counts = {4, 5, 3}) {
    std::vector<fs::path> parts;
    int first = 0;
    for (std::size_t p = 0; p < counts.size(); ++p) {
        parts.push_back(dir / ("part" + std::to_string(p) + ".mp4"));
        encode_part(parts.back(), first, counts[p], options);
        first += counts[p];
    }
    return parts;
}

// Frame count as ffprobe reads it: a second, independent demuxer and decoder. A missing ffprobe
// fails the test (empty output) rather than skipping it.
std::string ffprobe_frames(const fs::path& movie) {
    const std::string cmd =
        "ffprobe -v error -count_frames -show_entries stream=nb_read_frames "
        "-of csv=p=0 '" +
        movie.string() + "' 2>&1";
    FILE* pipe = popen(cmd.c_str(), "r");
    REQUIRE(pipe != nullptr);
    std::string text;
    char buf[256];
    while (std::fgets(buf, sizeof buf, pipe)) text += buf;
    const int status = pclose(pipe);
    INFO("ffprobe said: " << text);
    CHECK(status == 0);
    while (!text.empty() && (text.back() == '\n' || text.back() == '\r' || text.back() == ' '))
        text.pop_back();
    return text;
}

void check_joined(const render::DecodedVideo& v, std::size_t frames, int fps) {
    CHECK(v.width == 64);
    CHECK(v.height == 48);
    CHECK(v.codec == "h264");
    CHECK(v.fps == Approx(fps).margin(1e-9));
    REQUIRE(v.frames.size() == frames);
    REQUIRE(v.pts.size() == frames);
    for (std::size_t k = 0; k < frames; ++k) {
        INFO("frame " << k);
        if (k > 0) CHECK(v.pts[k] > v.pts[k - 1]);
        CHECK(std::abs(static_cast<double>(v.pts[k]) * v.time_base - static_cast<double>(k) / fps) <
              1e-6);
        CHECK(mean_rgb_difference(v.frames[k], flat_frame(static_cast<int>(k))) < 3.0);
    }
}

}  // namespace

TEST_CASE("concat_movies joins parts with continuing timestamps", "[video][concat]") {
    TempDir dir;
    render::VideoOptions options;
    options.fps = 25;
    const std::vector<fs::path> parts = encode_parts(dir.path, options);
    const fs::path movie = dir.path / "joined.mp4";
    render::concat_movies(parts, movie);
    CHECK_FALSE(fs::exists(tmp_of(movie)));
    REQUIRE(fs::exists(movie));
    check_joined(render::decode_video(movie), 12, 25);
    CHECK(ffprobe_frames(movie) == "12");
    // The parts are read, not consumed.
    for (const auto& p : parts) CHECK(fs::exists(p));
}

TEST_CASE("concat_movies keeps timestamps k over fps for parts with B-frames", "[video][concat]") {
    // "medium" reorders frames: dts runs behind pts, and the first part's starts negative.
    TempDir dir;
    render::VideoOptions options;
    options.fps = 25;
    options.preset = "medium";
    const std::vector<fs::path> parts = encode_parts(dir.path, options);
    const fs::path movie = dir.path / "joined.mp4";
    render::concat_movies(parts, movie);
    CHECK_FALSE(fs::exists(tmp_of(movie)));
    check_joined(render::decode_video(movie), 12, 25);
    CHECK(ffprobe_frames(movie) == "12");
}

TEST_CASE("concat_movies joins B-frame parts shorter than the reorder delay", "[video][concat]") {
    // x264 puts dts behind pts only once it has seen two frames, so a one-frame "medium" part
    // has dts == pts while its neighbours run two frames behind. Copied naively, dts would go
    // backwards into the next part (the muxer refuses) or leave a hole after it (the frame rate
    // read back from the mp4 sample table comes out wrong).
    const std::vector<std::vector<int>> cases = {{4, 1, 3}, {1, 4}, {3, 1}, {1, 1, 2}};
    for (const std::vector<int>& counts : cases) {
        TempDir dir;
        std::string name;
        std::size_t total = 0;
        for (int n : counts) {
            name += std::to_string(n) + " ";
            total += static_cast<std::size_t>(n);
        }
        INFO("parts of " << name << "frames");
        render::VideoOptions options;
        options.fps = 25;
        options.preset = "medium";
        const std::vector<fs::path> parts = encode_parts(dir.path, options, counts);
        const fs::path movie = dir.path / "joined.mp4";
        REQUIRE_NOTHROW(render::concat_movies(parts, movie));
        check_joined(render::decode_video(movie), total, 25);
        CHECK(ffprobe_frames(movie) == std::to_string(total));
    }
}

TEST_CASE("concat_movies skips a part without frames", "[video][concat]") {
    // A resumed run stopped before its first snapshot: the mp4 demuxer sees no track at all.
    TempDir dir;
    render::VideoOptions options;
    options.fps = 25;
    const std::vector<fs::path> parts = encode_parts(dir.path, options, {3, 0, 4, 0});
    const fs::path movie = dir.path / "joined.mp4";
    render::concat_movies(parts, movie);
    check_joined(render::decode_video(movie), 7, 25);
    CHECK(ffprobe_frames(movie) == "7");

    const fs::path none = dir.path / "none.mp4";
    CHECK_THROWS_WITH(render::concat_movies({parts[1], parts[3]}, none),
                      Catch::Contains("none.mp4") && Catch::Contains("frames"));
    CHECK_FALSE(fs::exists(none));
    CHECK_FALSE(fs::exists(tmp_of(none)));
}

TEST_CASE("concat_movies of one part is a remux of it", "[video][concat]") {
    TempDir dir;
    render::VideoOptions options;
    options.fps = 25;
    const fs::path part = dir.path / "only.mp4";
    encode_part(part, 0, 6, options);
    const fs::path movie = dir.path / "joined.mp4";
    render::concat_movies({part}, movie);
    const render::DecodedVideo a = render::decode_video(part);
    const render::DecodedVideo b = render::decode_video(movie);
    check_joined(b, 6, 25);
    CHECK(b.pts == a.pts);
    CHECK(b.time_base == a.time_base);
    for (std::size_t k = 0; k < a.frames.size(); ++k) CHECK(b.frames[k].rgba == a.frames[k].rgba);
    CHECK(ffprobe_frames(movie) == "6");
}

TEST_CASE("concat_movies refuses parts that do not fit and leaves no file", "[video][concat]") {
    TempDir dir;
    render::VideoOptions options;
    options.fps = 25;
    const fs::path a = dir.path / "a.mp4";
    const fs::path b = dir.path / "b.mp4";
    encode_part(a, 0, 3, options);
    encode_part(b, 3, 3, options);
    const fs::path movie = dir.path / "joined.mp4";
    const auto nothing_written = [&] {
        CHECK_FALSE(fs::exists(movie));
        CHECK_FALSE(fs::exists(tmp_of(movie)));
    };

    SECTION("a part of another size") {
        const fs::path small = dir.path / "small.mp4";
        encode_part(small, 3, 2, options, 32, 24);
        CHECK_THROWS_AS(render::concat_movies({a, small, b}, movie), render::RenderError);
        CHECK_THROWS_WITH(
            render::concat_movies({a, small, b}, movie),
            Catch::Contains("small.mp4") && Catch::Contains("32x24") && Catch::Contains("64x48"));
        nothing_written();
    }
    SECTION("a part of another frame rate") {
        const fs::path fast = dir.path / "fast.mp4";
        render::VideoOptions fast_options = options;
        fast_options.fps = 30;
        encode_part(fast, 3, 2, fast_options);
        CHECK_THROWS_WITH(render::concat_movies({a, b, fast}, movie),
                          Catch::Contains("fast.mp4") && Catch::Contains("30 frames/s") &&
                              Catch::Contains("has 25"));
        nothing_written();
    }
    SECTION("a part from other encoder settings") {
        // Same size, codec and rate, but another preset: other SPS/PPS in its avcC.
        const fs::path medium = dir.path / "medium.mp4";
        render::VideoOptions medium_options = options;
        medium_options.preset = "medium";
        encode_part(medium, 3, 2, medium_options);
        CHECK_THROWS_WITH(render::concat_movies({a, medium}, movie),
                          Catch::Contains("medium.mp4") && Catch::Contains("SPS/PPS"));
        nothing_written();
    }
    SECTION("a part that is not a movie") {
        const fs::path junk = dir.path / "junk.mp4";
        {
            FILE* f = std::fopen(junk.string().c_str(), "wb");
            REQUIRE(f != nullptr);
            std::fputs("not a movie", f);
            std::fclose(f);
        }
        CHECK_THROWS_WITH(render::concat_movies({a, junk}, movie), Catch::Contains("junk.mp4"));
        nothing_written();
    }
    SECTION("a missing part") {
        CHECK_THROWS_WITH(render::concat_movies({a, dir.path / "gone.mp4"}, movie),
                          Catch::Contains("gone.mp4"));
        nothing_written();
    }
    SECTION("no parts at all") {
        CHECK_THROWS_AS(render::concat_movies({}, movie), render::RenderError);
        nothing_written();
    }
    // The good parts are untouched by a refused join.
    CHECK(render::decode_video(a).frames.size() == 3);
}
