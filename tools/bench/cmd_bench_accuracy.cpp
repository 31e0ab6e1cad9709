// impulse bench accuracy: what accuracy costs in time, every row measured on the paper's hopper.
//   statistics:     runs of growing length against one long reference run (another seed): the
//                   error of the ratio P(I_peak)/P(I_min) and the L1 distance of P(I) from the
//                   reference's, with the wall time each run took;
//   regularisation: the TC model's t_c and the velocity cutoff against collisions per unit of
//                   simulated time, the regularised fraction, wall time, and the change of P(I) at
//                   small I (P(I_min) against the default t_c = 1e-4);
//   rendering:      frame height and antialiasing against ms per frame (median of 5) and the mean
//                   and largest channel difference from a reference drawn 4x larger with smooth
//                   edges and averaged down (16 samples a pixel).
// Writes DIR/bench_accuracy.csv and prints the markdown tables.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "bench/bench_measure.h"
#include "bench/bench_table.h"
#include "canvas.h"
#include "cli/commands.h"
#include "disk_renderer.h"
#include "engine.h"
#include "gl_context.h"
#include "observe/measurements.h"
#include "run/output.h"

namespace impulse::cli {

namespace {

// integral |p - q| di over the common bins (0 for identical distributions, 2 for disjoint).
double l1(const Histogram& p, const Histogram& q) {
    double s = 0;
    for (std::size_t k = 0; k < p.density.size() && k < q.density.size(); ++k) {
        const double w = k + 1 < p.centre.size() ? p.centre[k + 1] - p.centre[k] : p.centre[1] - p.centre[0];
        s += std::fabs(p.density[k] - q.density[k]) * w;
    }
    return s;
}

// P(I) at I_min: the density averaged over the bins within [2/3, 4/3] I_min (as the ratio uses).
double p_at_min(const Histogram& h, double i_min) {
    double s = 0;
    int n = 0;
    for (std::size_t k = 0; k < h.centre.size(); ++k)
        if (h.centre[k] >= i_min * 2 / 3 && h.centre[k] <= i_min * 4 / 3) {
            s += h.density[k];
            ++n;
        }
    if (n == 0)  // bins wider than the interval: the bin holding I_min
        for (std::size_t k = 0; k + 1 < h.centre.size(); ++k)
            if (h.centre[k + 1] > i_min) return h.density[k];
    return n ? s / n : std::nan("");
}

render::Image downsample4(const render::Image& big) {
    render::Image out(big.width / 4, big.height / 4);
    for (int y = 0; y < out.height; ++y)
        for (int x = 0; x < out.width; ++x)
            for (int c = 0; c < 4; ++c) {
                int s = 0;
                for (int dy = 0; dy < 4; ++dy)
                    for (int dx = 0; dx < 4; ++dx) s += big.pixel(4 * x + dx, 4 * y + dy)[c];
                out.pixel(x, y)[c] = static_cast<std::uint8_t>((s + 8) / 16);
            }
    return out;
}

// The CSV of all three parts, a row per measured setting.
struct AccuracyCsv {
    std::string machine;
    std::string text = "part,setting,value,collisions,wall_seconds,metric_1,metric_1_value,metric_2,metric_2_value,"
                       "metric_3,metric_3_value,machine\n";
    void row(const std::string& part, const std::string& setting, double value, std::int64_t n, double sec,
             const char* m1, double v1, const char* m2, double v2, const char* m3, double v3) {
        char b[512];
        std::snprintf(b, sizeof b, "%s,%s,%.6g,%lld,%.4g,%s,%.6g,%s,%.6g,%s,%.6g,\"%s\"\n", part.c_str(), setting.c_str(),
                      value, static_cast<long long>(n), sec, m1, v1, m2, v2, m3, v3, machine.c_str());
        text += b;
    }
};

// (1) Statistics against a long reference run of another seed.
void statistics_part(AccuracyCsv& csv, const SceneDef& base, bool quick) {
    const std::int64_t discard = base.run.discard;
    SceneDef ref_scene = base;
    ref_scene.run.seed = 2;
    const std::int64_t ref_events = quick ? 400000 : 8000000;
    const Measured ref = measure(ref_scene, ref_events, discard);
    std::cout << "Statistics: seed 1 runs against a reference of " << ref_events << " collisions (seed 2; ratio "
              << fmt("%.2f", ref.m.ratio.value) << " +- " << fmt("%.2f", ref.m.ratio.error) << ", " << fmt("%.1f", ref.seconds)
              << " s)\n\n| collisions | wall s | ratio | its error (blocked) | ratio - reference | L1 distance of P(I) |\n"
                 "|---|---|---|---|---|---|\n";
    const std::vector<std::int64_t> lengths =
        quick ? std::vector<std::int64_t>{50000, 100000} : std::vector<std::int64_t>{100000, 300000, 1000000, 3000000};
    for (std::int64_t n : lengths) {
        const Measured r = measure(base, n, discard);
        const double d = l1(r.m.p_all, ref.m.p_all);
        std::cout << "| " << n << " | " << fmt("%.2f", r.seconds) << " | " << fmt("%.2f", r.m.ratio.value) << " | "
                  << fmt("%.2f", r.m.ratio.error) << " | " << fmt("%+.2f", r.m.ratio.value - ref.m.ratio.value) << " | "
                  << fmt("%.4f", d) << " |\n";
        csv.row("statistics", "collisions", static_cast<double>(n), n, r.seconds, "ratio", r.m.ratio.value,
                "ratio_minus_reference", r.m.ratio.value - ref.m.ratio.value, "l1_p_of_i", d);
    }
}

// (2) Collapse regularisation: each remedy setting's cost and its change of P(I_min).
void regularisation_part(AccuracyCsv& csv, const SceneDef& base, bool quick) {
    const std::int64_t discard = base.run.discard;
    const std::int64_t reg_events = quick ? 100000 : 1000000;
    struct Reg {
        const char* name;
        Regularise kind;
        double value;
    };
    const std::vector<Reg> regs = {{"tc", Regularise::TC, 1e-3},     {"tc", Regularise::TC, 1e-4},
                                   {"tc", Regularise::TC, 1e-5},     {"tc", Regularise::TC, 1e-6},
                                   {"cutoff", Regularise::Cutoff, 1e-3}, {"cutoff", Regularise::Cutoff, 1e-4}};
    std::vector<Measured> reg_runs;
    double p_default = std::nan("");
    for (const Reg& g : regs) {
        SceneDef s = base;
        s.physics.regularise = g.kind;
        if (g.kind == Regularise::TC) s.physics.tc = g.value;
        else s.physics.v_cutoff = g.value;
        reg_runs.push_back(measure(s, reg_events, discard));
        if (g.kind == Regularise::TC && g.value == 1e-4) p_default = p_at_min(reg_runs.back().m.p_all, s.analysis.i_min);
    }
    std::cout << "\nRegularisation (" << reg_events << " collisions each after the scene's discard: " << discard
              << " collisions and " << base.run.discard_replacements << " replacement(s) of the disks):\n\n| remedy | value | collisions per unit time | regularised fraction | wall s | "
                 "P(I_min) / P(I_min) at t_c = 1e-4 | ratio |\n|---|---|---|---|---|---|---|\n";
    for (std::size_t k = 0; k < regs.size(); ++k) {
        const Measured& r = reg_runs[k];
        const double rate = static_cast<double>(r.collisions) / r.sim_time;
        const double change = p_at_min(r.m.p_all, base.analysis.i_min) / p_default;
        std::cout << "| " << regs[k].name << " | " << fmt("%g", regs[k].value) << " | " << fmt("%.4g", rate) << " | "
                  << fmt("%.4f", r.regularised) << " | " << fmt("%.2f", r.seconds) << " | " << fmt("%.3f", change) << " | "
                  << fmt("%.2f", r.m.ratio.value) << " |\n";
        csv.row("regularisation", regs[k].name, regs[k].value, r.collisions, r.seconds, "collisions_per_unit_time", rate,
                "regularised_fraction", r.regularised, "p_min_over_default", change);
    }
}

// One hopper frame to draw: the state 1000 collisions after the discard, its disks classified.
struct FrameInput {
    Snapshot snap;
    render::SceneView view;
};

FrameInput frame_input(const SceneDef& base) {
    const std::int64_t discard = base.run.discard;
    Engine e(base);
    e.run(discard);
    MeasureConfig mc;
    mc.impulses = mc.clusters = false;
    Measurements classes(mc, e.size());
    e.run(1000, {&classes});
    FrameInput in{e.snapshot(discard + 1000), {}};
    classes.classify(in.snap);
    in.view.lo = e.geometry().lo;
    in.view.hi = e.geometry().hi;
    in.view.walls = e.geometry().walls;
    return in;
}

// (3) Rendering: frame height x antialiasing against a 16-sample reference.
void rendering_part(AccuracyCsv& csv, const SceneDef& base, int repeats, bool quick) {
    const FrameInput in = frame_input(base);
    const render::SceneView& view = in.view;
    render::GlContext gl;
    render::Canvas canvas;
    std::cout << "\nRendering (one hopper frame, no text; reference: 4x the size, smooth edges, averaged 4x4):\n\n"
                 "| height | antialiasing | ms per frame | mean difference | largest difference |\n|---|---|---|---|---|\n";
    const std::vector<int> heights = quick ? std::vector<int>{160, 320} : std::vector<int>{320, 640, 1280};
    for (int h : heights) {
        render::FrameStyle st;
        st.height = h;
        st.show_time = false;
        int w = 0, hh = 0;
        render::frame_size(view, st, w, hh);
        render::FrameStyle big = st;
        big.width = 4 * w;
        big.height = 4 * hh;
        st.width = w;
        render::Image ref_big;
        render::DiskRenderer(view, big).draw(canvas, in.snap, ref_big);
        const render::Image reference = downsample4(ref_big);
        for (auto [aa, name] : {std::pair{render::Antialias::None, "none"}, std::pair{render::Antialias::Smooth, "smooth"},
                                std::pair{render::Antialias::Msaa4, "msaa4"}}) {
            render::FrameStyle s = st;
            s.antialias = aa;
            render::DiskRenderer r(view, s);
            render::Image img;
            r.draw(canvas, in.snap, img);  // warm-up
            std::vector<double> ms;
            for (int k = 0; k < std::max(repeats, 3); ++k) {
                const auto t0 = std::chrono::steady_clock::now();
                for (int j = 0; j < 10; ++j) r.draw(canvas, in.snap, img);
                ms.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() * 100);
            }
            const render::ImageDiff d = render::compare(img, reference);
            const double med = median(ms);
            std::cout << "| " << hh << " | " << name << " | " << fmt("%.2f", med) << " | " << fmt("%.3f", d.mean) << " | "
                      << d.max << " |\n";
            csv.row("rendering", name, hh, 0, med / 1e3, "ms_per_frame", med, "mean_difference", d.mean,
                    "max_difference", d.max);
        }
    }
}

}  // namespace

int bench_accuracy(const std::filesystem::path& out, int repeats, bool quick) {
    if (auto err = make_output_dir(out); !err.empty()) {
        std::cerr << "impulse: " << err << "\n";
        return 2;
    }
    AccuracyCsv csv{machine_description()};
    std::cout << "impulse bench accuracy: what accuracy costs in time (paper's hopper)\nmachine: " << csv.machine
              << "\n\n";
    const SceneDef base;
    statistics_part(csv, base, quick);
    regularisation_part(csv, base, quick);
    rendering_part(csv, base, repeats, quick);
    write_file_atomic(out / "bench_accuracy.csv", csv.text);
    std::cout << "\nwrote " << (out / "bench_accuracy.csv").string() << "\n";
    return 0;
}

}  // namespace impulse::cli
