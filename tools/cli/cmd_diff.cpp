// impulse diff A.png B.png [--tolerance T] [--max-pixels N] [--max-fraction F] [--out DIFF.png] [--json]
// The image comparison the golden-image tests use, for users' own CI. A pixel differs when any
// of its channels (R, G, B, A) differs by more than --tolerance. Exit 0 when the count of
// differing pixels is at most --max-pixels and their fraction at most --max-fraction (each limit
// only when given; with neither, no pixel may differ), 1 when not or when the sizes differ, 2 when
// an image cannot be read or the diff image cannot be written.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "image.h"
#include "run/output.h"

namespace impulse::cli {

void add_diff_command(CLI::App& app, int& exit_code) {
    struct Args {
        std::string a, b, out;
        int tolerance = 0;
        std::int64_t max_pixels = -1;  // -1: not given
        double max_fraction = -1;      // -1: not given
        bool json = false;
    };
    auto args = std::make_shared<Args>();
    CLI::App* cmd = app.add_subcommand(
        "diff", "Compare two PNG images channel by channel; exit 0 when within the thresholds, 1 when not");
    cmd->add_option("a", args->a, "first image (PNG)")->required();
    cmd->add_option("b", args->b, "second image (PNG)")->required();
    cmd->add_option("--tolerance", args->tolerance,
                    "a pixel differs when a channel differs by more than this, 0..255 (default 0)")
        ->check(CLI::Range(0, 255));
    cmd->add_option("--max-pixels", args->max_pixels,
                    "at most this many differing pixels (default: 0 unless --max-fraction is given)")
        ->check(CLI::Range(std::int64_t{0}, std::int64_t{1} << 62));
    cmd->add_option("--max-fraction", args->max_fraction,
                    "at most this fraction of the pixels differing, 0..1 (default: no limit)")
        ->check(CLI::Range(0.0, 1.0));
    cmd->add_option("--out", args->out, "write a diff image here (|A-B| per channel x4)");
    cmd->add_flag("--json", args->json, "print the report as one JSON object instead of a line");
    cmd->callback([args, &exit_code] {
        if (std::isnan(args->max_fraction)) {  // the range check lets NaN through: every comparison is false
            std::cerr << "impulse: --max-fraction: nan is not a fraction\n";
            exit_code = 2;
            return;
        }
        if (!args->out.empty()) {
            // The diff image replaces only a regular file (a device or a FIFO is not replaced by
            // a PNG), and never one of the images compared.
            namespace fs = std::filesystem;
            std::error_code ec;
            const fs::path out(args->out);
            const auto st = fs::status(out, ec);
            std::string bad;
            if (fs::exists(st) && !fs::is_regular_file(st)) bad = "exists and is not a regular file";
            for (const std::string& in : {args->a, args->b})
                if (bad.empty() && fs::exists(st) && fs::equivalent(out, in, ec)) bad = "is one of the images compared";
            if (!bad.empty()) {
                std::cerr << "impulse: --out " << args->out << ": " << bad << "\n";
                exit_code = 2;
                return;
            }
        }
        render::Image a, b;
        try {
            a = render::read_png(args->a);
            b = render::read_png(args->b);
        } catch (const render::RenderError& e) {
            std::cerr << "impulse: " << e.what() << "\n";
            exit_code = 2;
            return;
        }
        const render::ImageDiff d = render::compare(a, b, args->tolerance);
        const std::int64_t max_pixels =
            args->max_pixels < 0 && args->max_fraction < 0 ? 0 : args->max_pixels;
        const double fraction = d.pixels > 0 ? static_cast<double>(d.differing) / static_cast<double>(d.pixels) : 0.0;
        const bool within = d.same_size && (max_pixels < 0 || d.differing <= max_pixels) &&
                            (args->max_fraction < 0 || fraction <= args->max_fraction);
        if (args->json) {
            nlohmann::ordered_json j;
            j["a"] = args->a;
            j["b"] = args->b;
            j["same_size"] = d.same_size;
            j["a_size"] = {a.width, a.height};
            j["b_size"] = {b.width, b.height};
            j["tolerance"] = args->tolerance;
            // Channel differences over the common size; null where the sizes differ.
            j["max_channel_difference"] = d.same_size ? nlohmann::ordered_json(d.max) : nullptr;
            j["mean_channel_difference"] = d.same_size ? nlohmann::ordered_json(d.mean) : nullptr;
            j["differing_pixels"] = d.differing;
            j["pixels"] = d.pixels;
            j["differing_fraction"] = fraction;
            j["max_pixels"] = max_pixels < 0 ? nullptr : nlohmann::ordered_json(max_pixels);
            j["max_fraction"] = args->max_fraction < 0 ? nullptr : nlohmann::ordered_json(args->max_fraction);
            j["within"] = within;
            std::cout << json_line(j) << "\n";
        } else if (!d.same_size) {
            std::printf("sizes differ: %dx%d against %dx%d\n", a.width, a.height, b.width, b.height);
        } else {
            std::printf("max %d mean %.4f differing %lld of %lld pixels (%.4f%%) at tolerance %d: %s\n", d.max, d.mean,
                        static_cast<long long>(d.differing), static_cast<long long>(d.pixels), 100.0 * fraction,
                        args->tolerance, within ? "within the limits" : "beyond the limits");
        }
        std::fflush(stdout);
        if (!args->out.empty()) {
            try {
                render::write_png(args->out, d.diff);
            } catch (const render::RenderError& e) {
                std::cerr << "impulse: " << e.what() << "\n";
                exit_code = 2;
                return;
            }
        }
        exit_code = within ? 0 : 1;
    });
}

}  // namespace impulse::cli
