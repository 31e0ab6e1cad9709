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

// zlib level 1 and no row filter: for a 720x1280 frame measured 10.9 ms and 223 kB, against
// 49 ms and 328 kB for libpng's defaults (level 6, adaptive filters) and 14 ms for level 1 with
// the "up" filter; frames are flat colour, where filters only add entropy. (Measured with the
// other core busy; the Z_RLE strategy was slower and larger.)
struct PngOptions {
    int compression = 1;
    bool no_filter = true;  // false: libpng's adaptive filter choice
};

// Writes to "<path>.tmp" and renames into place. Throws RenderError naming the path.
void write_png(const std::filesystem::path& path, const Image& image, const PngOptions& = {});
// The same PNG as bytes in memory (for the browser view), level 1, no filter.
std::string encode_png(const Image& image);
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
