// impulse diff A.png B.png [--out DIFF.png] [--max N] [--mean X] [--tolerance T]
// The image comparison the golden-image tests use, for users' own CI: prints the largest and
// mean channel difference and the count of differing pixels; exit 0 within the thresholds,
// 1 outside them, 2 when an image cannot be read.
#include <cstdio>
#include <iostream>

#include "cli/commands.h"
#include "image.h"

namespace impulse::cli {

void add_diff_command(CLI::App& app, int& exit_code) {
    struct Args {
        std::string a, b, out;
        int max = 0;
        double mean = 0;
        int tolerance = 0;
    };
    auto args = std::make_shared<Args>();
    CLI::App* cmd = app.add_subcommand(
        "diff", "Compare two PNG images channel by channel; exit 0 when within the thresholds, 1 when not");
    cmd->add_option("a", args->a, "first image (PNG)")->required();
    cmd->add_option("b", args->b, "second image (PNG)")->required();
    cmd->add_option("--out", args->out, "write a diff image here (|A-B| per channel x4)");
    cmd->add_option("--max", args->max, "largest channel difference allowed, 0..255 (default 0)")
        ->check(CLI::Range(0, 255));
    cmd->add_option("--mean", args->mean, "mean channel difference allowed, 0..255 (default 0)")
        ->check(CLI::Range(0.0, 255.0));
    cmd->add_option("--tolerance", args->tolerance,
                    "channel difference up to which a pixel does not count as differing (default 0)")
        ->check(CLI::Range(0, 255));
    cmd->callback([args, &exit_code] {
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
        if (!d.same_size) {
            std::printf("sizes differ: %dx%d against %dx%d\n", a.width, a.height, b.width, b.height);
        } else {
            std::printf("max %d mean %.4f differing %lld of %lld pixels (%.4f%%)\n", d.max, d.mean,
                        static_cast<long long>(d.differing), static_cast<long long>(d.pixels),
                        d.pixels > 0 ? 100.0 * static_cast<double>(d.differing) / static_cast<double>(d.pixels) : 0.0);
        }
        if (!args->out.empty()) {
            try {
                render::write_png(args->out, d.diff);
            } catch (const render::RenderError& e) {
                std::cerr << "impulse: " << e.what() << "\n";
                exit_code = 2;
                return;
            }
        }
        const bool within = d.same_size && d.max <= args->max && d.mean <= args->mean;
        exit_code = within ? 0 : 1;
    });
}

}  // namespace impulse::cli
