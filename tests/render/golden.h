// Golden-image checks: compare a rendered image with media/golden/<name>.png within a per-case
// threshold. On failure the actual and diff images are written to <build>/golden-failures/.
// IMPULSE_UPDATE_GOLDEN=1 rewrites the golden instead (then commit it, and update
// media/golden/README.md if how it is made changed).
#pragma once
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "image.h"

namespace impulse::test {

struct GoldenThreshold {
    int max;      // largest channel difference allowed
    double mean;  // mean channel difference allowed
    // Pixels of flat colour in the golden (all 8 neighbours the same colour: a disk's or a wall's
    // interior, the background) must match exactly: another CPU moves antialiased edges, never
    // a fill, so the allowance above is for edges only, and a fill one level off (a colour
    // changed by one step) or a disk missing fails.
    bool flat_exact = false;
    // At most this many pixels may differ at all (-1: no limit): for frames too small to have
    // flat interiors, where each disk is a pixel or two.
    std::int64_t max_differing = -1;
};

// Pixels of `expected` whose 3x3 neighbourhood is one colour and that differ in `actual`;
// `flat` gets how many such pixels there are.
inline std::int64_t flat_mismatches(const render::Image& actual, const render::Image& expected, std::int64_t& flat) {
    flat = 0;
    std::int64_t bad = 0;
    for (int y = 1; y + 1 < expected.height; ++y)
        for (int x = 1; x + 1 < expected.width; ++x) {
            const std::uint8_t* c = expected.pixel(x, y);
            bool uniform = true;
            for (int dy = -1; dy <= 1 && uniform; ++dy)
                for (int dx = -1; dx <= 1 && uniform; ++dx)
                    uniform = std::equal(c, c + 4, expected.pixel(x + dx, y + dy));
            if (!uniform) continue;
            ++flat;
            bad += !std::equal(c, c + 4, actual.pixel(x, y));
        }
    return bad;
}

// Whether `actual` passes against `expected` under `t` (d, flat and flat_bad: the details).
inline bool within(const render::Image& actual, const render::Image& expected, GoldenThreshold t,
                   const render::ImageDiff& d, std::int64_t& flat, std::int64_t& flat_bad) {
    flat = flat_bad = 0;
    if (d.same_size && t.flat_exact) flat_bad = flat_mismatches(actual, expected, flat);
    return d.same_size && d.max <= t.max && d.mean <= t.mean && flat_bad == 0 &&
           (t.max_differing < 0 || d.differing <= t.max_differing);
}
inline bool within(const render::Image& actual, const render::Image& expected, GoldenThreshold t) {
    std::int64_t flat = 0, flat_bad = 0;
    return within(actual, expected, t, render::compare(actual, expected), flat, flat_bad);
}

inline void check_golden(const std::string& name, const render::Image& actual, GoldenThreshold t) {
    const std::filesystem::path golden = std::filesystem::path(IMPULSE_SOURCE_DIR) / "media/golden" / (name + ".png");
    const char* update = std::getenv("IMPULSE_UPDATE_GOLDEN");
    if (update && std::string(update) == "1") {
        render::write_png(golden, actual, {9, render::PngFilter::Adaptive, -1});  // smallest files for the repository
        WARN("updated " << golden.string());
        return;
    }
    INFO("golden " << golden.string() << " (regenerate with IMPULSE_UPDATE_GOLDEN=1)");
    REQUIRE(std::filesystem::exists(golden));
    const render::Image expected = render::read_png(golden);
    const render::ImageDiff d = render::compare(actual, expected);
    std::int64_t flat = 0, flat_bad = 0;
    const bool ok = within(actual, expected, t, d, flat, flat_bad);
    if (!ok) {
        const std::filesystem::path dir = std::filesystem::path(IMPULSE_BINARY_DIR) / "golden-failures";
        std::filesystem::create_directories(dir);
        render::write_png(dir / (name + ".actual.png"), actual);
        render::write_png(dir / (name + ".diff.png"), d.diff);
        WARN("wrote " << (dir / (name + ".actual.png")).string() << " and the diff beside it");
    }
    INFO("size " << actual.width << "x" << actual.height << " vs " << expected.width << "x" << expected.height
                 << ", max " << d.max << " (allowed " << t.max << "), mean " << d.mean << " (allowed " << t.mean
                 << "), differing pixels " << d.differing << " (allowed " << t.max_differing << ")"
                 << (t.flat_exact ? ", flat pixels differing " + std::to_string(flat_bad) + " of " + std::to_string(flat) : ""));
    CHECK(ok);
}

}  // namespace impulse::test
