// Golden-image checks: compare a rendered image with media/golden/<name>.png within a per-case
// threshold. On failure the actual and diff images are written to <build>/golden-failures/.
// IMPULSE_UPDATE_GOLDEN=1 rewrites the golden instead (then commit it, and update
// media/golden/README.md if how it is made changed).
#pragma once
#include <catch2/catch.hpp>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "image.h"

namespace impulse::test {

struct GoldenThreshold {
    int max;      // largest channel difference allowed
    double mean;  // mean channel difference allowed
};

inline void check_golden(const std::string& name, const render::Image& actual, GoldenThreshold t) {
    const std::filesystem::path golden = std::filesystem::path(IMPULSE_SOURCE_DIR) / "media/golden" / (name + ".png");
    const char* update = std::getenv("IMPULSE_UPDATE_GOLDEN");
    if (update && std::string(update) == "1") {
        render::write_png(golden, actual, {9, false});  // smallest files for the repository
        WARN("updated " << golden.string());
        return;
    }
    INFO("golden " << golden.string() << " (regenerate with IMPULSE_UPDATE_GOLDEN=1)");
    REQUIRE(std::filesystem::exists(golden));
    const render::Image expected = render::read_png(golden);
    const render::ImageDiff d = render::compare(actual, expected);
    const bool ok = d.same_size && d.max <= t.max && d.mean <= t.mean;
    if (!ok) {
        const std::filesystem::path dir = std::filesystem::path(IMPULSE_BINARY_DIR) / "golden-failures";
        std::filesystem::create_directories(dir);
        render::write_png(dir / (name + ".actual.png"), actual);
        render::write_png(dir / (name + ".diff.png"), d.diff);
        WARN("wrote " << (dir / (name + ".actual.png")).string() << " and the diff beside it");
    }
    INFO("size " << actual.width << "x" << actual.height << " vs " << expected.width << "x" << expected.height
                 << ", max " << d.max << " (allowed " << t.max << "), mean " << d.mean << " (allowed " << t.mean
                 << "), differing pixels " << d.differing);
    CHECK(ok);
}

}  // namespace impulse::test
