// PNG round trips and the image comparison, against images that differ by known amounts.
#include <catch2/catch.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "fixtures.h"
#include "image.h"

using namespace impulse::render;

namespace {
std::filesystem::path temp_file(const std::string& name) {
    auto dir = std::filesystem::temp_directory_path() / ("impulse-test-image-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    return dir / name;
}
Image gradient(int w, int h) {
    Image img(w, h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            auto* p = img.pixel(x, y);
            p[0] = static_cast<std::uint8_t>(x * 255 / (w - 1));
            p[1] = static_cast<std::uint8_t>(y * 255 / (h - 1));
            p[2] = static_cast<std::uint8_t>((x + y) % 256);
            p[3] = 255;
        }
    return img;
}
}  // namespace

TEST_CASE("PNG write then read gives the same pixels at every compression setting") {
    const Image img = gradient(37, 21);  // odd sizes: no row padding assumptions
    for (PngOptions o : {PngOptions{}, PngOptions{1, PngFilter::None, 0}, PngOptions{6, PngFilter::Adaptive, -1},
                         PngOptions{9, PngFilter::Adaptive, -1}}) {
        const auto path = temp_file("roundtrip.png");
        write_png(path, img, o);
        CHECK_FALSE(std::filesystem::exists(path.string() + ".tmp"));
        const Image back = read_png(path);
        REQUIRE(back.width == 37);
        REQUIRE(back.height == 21);
        CHECK(back.rgba == img.rgba);
    }
}

namespace {
// The colour type byte of a PNG's IHDR (2 RGB, 6 RGBA): the first chunk, at a fixed offset.
int colour_type(const std::filesystem::path& path) {
    std::ifstream f(path, std::ios::binary);
    char head[26] = {};
    f.read(head, sizeof head);
    return static_cast<unsigned char>(head[25]);
}
// check_png.py's verdict: the file decoded by Python's zlib alone equals `img`, as colour type
// `colour`.
int python_check(const std::filesystem::path& png, const Image& img, int colour) {
    const auto raw = png.string() + ".rgba";
    std::ofstream(raw, std::ios::binary)
        .write(reinterpret_cast<const char*>(img.rgba.data()), static_cast<std::streamsize>(img.rgba.size()));
    const std::string cmd = std::string(IMPULSE_PYTHON) + " " + IMPULSE_SOURCE_DIR + "/tests/render/check_png.py " +
                            png.string() + " " + raw + " " + std::to_string(img.width) + " " +
                            std::to_string(img.height) + " " + std::to_string(colour);
    return std::system(cmd.c_str());
}
}  // namespace

TEST_CASE("an opaque image is written as RGB, one with any translucent pixel as RGBA, both lossless") {
    Image opaque = gradient(37, 21);
    Image translucent = opaque;
    translucent.pixel(36, 20)[3] = 254;  // the very last pixel: the word-wise scan's tail
    const auto path = temp_file("colour.png");
    for (PngOptions o : {PngOptions{}, PngOptions{6, PngFilter::Adaptive, -1}, PngOptions{1, PngFilter::Paeth, 0}}) {
        write_png(path, opaque, o);
        CHECK(colour_type(path) == 2);
        CHECK(read_png(path).rgba == opaque.rgba);
        CHECK(python_check(path, opaque, 2) == 0);
        write_png(path, translucent, o);
        CHECK(colour_type(path) == 6);
        CHECK(read_png(path).rgba == translucent.rgba);
        CHECK(python_check(path, translucent, 6) == 0);
    }
    PngOptions rgba;
    rgba.rgb_when_opaque = false;
    write_png(path, opaque, rgba);
    CHECK(colour_type(path) == 6);
    CHECK(python_check(path, opaque, 6) == 0);
    // The independent reader can fail: told the wrong colour type, or shown other pixels.
    CHECK(python_check(path, opaque, 2) != 0);
    Image other = opaque;
    other.pixel(3, 4)[1] ^= 1;
    CHECK(python_check(path, other, 6) != 0);
}

TEST_CASE("a rendered frame's PNG decodes to the rendered buffer, pixel for pixel") {
    Canvas& c = impulse::test::shared_canvas();
    c.begin(160, 120, Rgba{255, 255, 255, 255});
    c.disk({40, 50}, 21.5f, Rgba{214, 39, 40, 255}, Rgba{120, 16, 16, 255}, 2);
    c.disk({75, 60}, 18.3f, Rgba{178, 178, 178, 255}, Rgba{110, 110, 110, 255}, 2);
    c.segment({5, 110}, {150, 90}, 3, Rgba{40, 40, 40, 255});
    c.layer();
    c.text("t = 1.5", {100, 8}, 14, Rgba{40, 40, 40, 255});
    const Image frame = c.end();
    const auto path = temp_file("frame.png");
    write_png(path, frame);
    CHECK(colour_type(path) == 2);  // the canvas's background is opaque, so is every frame
    CHECK(read_png(path).rgba == frame.rgba);
    CHECK(python_check(path, frame, 2) == 0);
    std::string bytes = encode_png(frame);
    std::ifstream f(path, std::ios::binary);
    const std::string file((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    CHECK(bytes == file);  // the browser view's PNG is the same as the file's
}

TEST_CASE("reading a file that is not a PNG names the file") {
    const auto path = temp_file("not.png");
    { std::FILE* f = std::fopen(path.c_str(), "wb"); std::fputs("hello", f); std::fclose(f); }
    CHECK_THROWS_WITH(read_png(path), Catch::Contains("not.png") && Catch::Contains("not a PNG"));
    CHECK_THROWS_WITH(read_png(temp_file("missing.png")), Catch::Contains("missing.png"));
}

TEST_CASE("writing into a folder that does not exist fails with the path") {
    CHECK_THROWS_WITH(write_png("/nonexistent-dir/x.png", gradient(4, 4)), Catch::Contains("/nonexistent-dir/x.png"));
}

TEST_CASE("compare reports known differences exactly") {
    const Image a = gradient(20, 10);
    Image b = a;
    // 3 pixels changed: by 10 in red, 40 in green, 2 in blue.
    b.pixel(0, 0)[0] = static_cast<std::uint8_t>(a.pixel(0, 0)[0] + 10);
    b.pixel(5, 5)[1] = static_cast<std::uint8_t>(a.pixel(5, 5)[1] - 40);
    b.pixel(19, 9)[2] = static_cast<std::uint8_t>(a.pixel(19, 9)[2] ^ 2);
    const ImageDiff d = compare(a, b);
    CHECK(d.same_size);
    CHECK(d.max == 40);
    CHECK(d.differing == 3);
    CHECK(d.pixels == 200);
    CHECK(d.mean == Approx((10.0 + 40.0 + 2.0) / (200 * 4)));
    // The diff image shows |a-b| x 4.
    CHECK(d.diff.pixel(0, 0)[0] == 40);
    CHECK(d.diff.pixel(5, 5)[1] == 160);
    CHECK(d.diff.pixel(1, 1)[0] == 0);
    // A tolerance of 2 stops the blue change counting, not the others.
    CHECK(compare(a, b, 2).differing == 2);
    CHECK(compare(a, b, 40).differing == 0);
    CHECK(compare(a, a).max == 0);
}

TEST_CASE("compare of different sizes fails everything") {
    const ImageDiff d = compare(gradient(4, 4), gradient(4, 5));
    CHECK_FALSE(d.same_size);
    CHECK(d.max == 255);
}
