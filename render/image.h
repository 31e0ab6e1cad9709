// RGBA images in memory (top row first, 4 bytes per pixel, no padding), PNG files through libpng,
// and the comparison the golden-image tests and `impulse diff` use.
#pragma once
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace impulse::render {

// Any failure in the render library: no GL context, a shader that does not compile (with its
// log), a file that cannot be read or written (with its path), an encoder error.
struct RenderError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

struct Image {
    int width = 0, height = 0;
    std::vector<std::uint8_t> rgba;  // width * height * 4, row 0 at the top

    Image() = default;
    Image(int w, int h) : width(w), height(h), rgba(static_cast<std::size_t>(w) * h * 4, 0) {}
    std::uint8_t* pixel(int x, int y) { return &rgba[(static_cast<std::size_t>(y) * width + x) * 4]; }
    const std::uint8_t* pixel(int x, int y) const {
        return &rgba[(static_cast<std::size_t>(y) * width + x) * 4];
    }
};

// zlib level 1, no row filter and zlib's run-length strategy (Z_RLE): frames are flat colour,
// where filters only add entropy. `impulse bench render` encodes its 50 default frames
// (494x1280) with each setting on one thread: Z_RLE 6.6 CPU ms and 278 kB a frame, zlib's
// default strategy 7.1 ms and 198 kB; level 2 191 kB and level 3 181 kB for 3% and 43% more
// time than that; the sub, up and paeth filters slower and larger; libpng's defaults (level 6,
// adaptive filters) 39 ms. Through the run's pipeline (render thread, two PNG threads) Z_RLE
// keeps a frame under the 13.3 CPU ms that 150 frames/s on two cores allow, where the default
// strategy went over it in some runs; so Z_RLE, for files 40% larger. An image whose alpha is
// 255 everywhere (every frame: the background is opaque) is written as 8-bit RGB, losslessly:
// 3-8% less CPU than RGBA and 3% smaller.
enum class PngFilter : std::uint8_t { None, Sub, Up, Paeth, Adaptive };  // Adaptive: libpng picks per row
struct PngOptions {
    int compression = 1;  // zlib level
    PngFilter filter = PngFilter::None;
    // zlib's strategy (Z_DEFAULT_STRATEGY = 0, Z_FILTERED = 1, Z_RLE = 3, Z_FIXED = 4); -1:
    // libpng's choice (Z_FILTERED with filters, the default strategy without).
    int strategy = 3;
    bool rgb_when_opaque = true;  // false: always RGBA (for comparison)
};

// Writes to "<path>.tmp" and renames into place. Throws RenderError naming the path.
void write_png(const std::filesystem::path& path, const Image& image, const PngOptions& = {});
// The same PNG as bytes in memory (for the browser view), with the default options.
std::string encode_png(const Image& image, const PngOptions& = {});
// Reads any 8-bit PNG (grey, RGB, palette, with or without alpha) as RGBA. Throws RenderError.
Image read_png(const std::filesystem::path& path);

struct ImageDiff {
    bool same_size = true;
    int max = 0;                     // largest channel difference, 0..255
    double mean = 0;                 // mean channel difference over all channels, 0..255
    std::int64_t differing = 0;      // pixels with any channel differing by more than `tolerance`
    std::int64_t pixels = 0;
    Image diff;                      // |a - b| per channel scaled x4, alpha opaque; red where sizes differ
};
// Channel differences of at most `tolerance` do not count a pixel as differing (they still
// count in max and mean).
ImageDiff compare(const Image& a, const Image& b, int tolerance = 0);

}  // namespace impulse::render
