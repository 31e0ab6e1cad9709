// PNG round trips and the image comparison, against images that differ by known amounts.
#include <catch2/catch.hpp>

#include <filesystem>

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
    for (PngOptions o : {PngOptions{1, true}, PngOptions{6, false}, PngOptions{9, false}}) {
        const auto path = temp_file("roundtrip.png");
        write_png(path, img, o);
        CHECK_FALSE(std::filesystem::exists(path.string() + ".tmp"));
        const Image back = read_png(path);
        REQUIRE(back.width == 37);
        REQUIRE(back.height == 21);
        CHECK(back.rgba == img.rgba);
    }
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
