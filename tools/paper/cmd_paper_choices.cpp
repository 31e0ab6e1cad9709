// impulse paper --study choices [--out DIR] [--quick] [--jobs J] [--quiet]
// The modelling choices the paper leaves open, side by side at the default opening (9 d,
// v_f ~ 1): normal wall restitution, wall friction, the velocity a re-injected disk gets, the
// hopper's width, and how the frequent-collider criterion 1/(50 tau_bar) counts (by rate or by
// a fixed count in the window; and omega0 halved and doubled). Each choice runs over the same
// seeds as the defaults; report.md gives the seed mean and standard error of v_f, the ratio, the
// small-impulse exponent, the fraction of impulses below 1e-3 <I>, S_max and the frequent
// fraction, with z against the defaults, and says which choices change which answer.
// choices.csv has the same numbers; choices_impulse.png shows the seed-pooled P(I/<I>) of each,
// log-log. --quick: 2 seeds of 2e5 collisions and three choices (a CI smoke test).
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include "bench/bench_measure.h"
#include "cli/commands.h"
#include "run/figures.h"
#include "run/interrupt.h"
#include "run/output.h"
#include "run/results_io.h"
#include "run/scene_file.h"
#include "scene_keys.h"
#include "run/sweep.h"

namespace impulse::cli {

namespace {

namespace fs = std::filesystem;

struct Choice {
    std::string name, words;
    std::vector<std::string> sets;
    bool dynamics = true;  // false: the same runs, measured differently (only the analysis changes)
};

const std::vector<Choice>& all_choices() {
    static const std::vector<Choice> c = {
        {"defaults", "the defaults: walls e_w = 1 and beta_w = 0.9, re-injected with the exit velocity, 20 d wide, frequent by rate", {}},
        {"walls-inelastic", "walls inelastic in the normal direction too (e_w = 0.9)", {"physics.wall_restitution=0.9"}},
        {"walls-smooth", "smooth walls, no tangential loss (beta_w = 1)", {"physics.wall_tangential=1"}},
        {"inject-at-rest",
         "re-injected at rest, not with the exit velocity. Disks then fall for longer, most of them are in the air "
         "at any time, and the pile only fills the funnel: the v_f band (1 to 6 d above the funnel) then samples "
         "falling disks, and this v_f is not the pile's",
         {"hopper.inject_velocity=\"rest\""}},
        {"wide-30", "a hopper 30 d wide instead of 20 (the paper gives no size), with 750 disks so that the pile "
                    "stands as high above the funnel, and 4e6 collisions for the longer replacement discard",
         {"hopper.width=30", "particles.count=750", "run.events=4000000"}},
        {"frequent-by-count", "frequent by a fixed count: more than 1/50 of the window's collisions (20 of 1000), not by rate",
         {"analysis.frequent_rule=\"count\""}, false},
        {"omega0-doubled", "omega0 = 1/(25 tau_bar)", {"analysis.frequent_factor=25"}, false},
        {"omega0-halved", "omega0 = 1/(100 tau_bar)", {"analysis.frequent_factor=100"}, false},
    };
    return c;
}

// The quantities compared, as summary.json keys, with how each is printed.
struct Quantity {
    const char *key, *words, *format;
};
const Quantity kQuantities[] = {
    {"flow_velocity", "v_f", "%.3f"},
    {"ratio_peak_min", "ratio", "%.2f"},
    {"small_impulse_slope", "small-I exponent", "%.3f"},
    {"fraction_below_1e-3", "below 1e-3 <I>", "%.2e"},
    {"s_max", "S_max", "%.2f"},
    {"frequent_fraction", "frequent fraction", "%.4f"},
    {"regularised_fraction", "regularised", "%.2e"},
};
constexpr std::size_t kQ = sizeof(kQuantities) / sizeof(kQuantities[0]);

double read_quantity(const std::string& summary, const std::string& key) {
    if (key == "fraction_below_1e-3") return summary_nested(summary, "impulse_fraction_below", "1e-3");
    return summary_number(summary, key);
}

// A quantity's seed statistics over the runs that reported it (NaN where one did not).
SeedStats stat(const std::vector<double>& x) {
    std::vector<double> v;
    for (double e : x)
        if (std::isfinite(e)) v.push_back(e);
    return seed_stats(v);
}

}  // namespace

int paper_choices_command(const fs::path& out, bool quick, int jobs, bool quiet) {
    const auto t_start = std::chrono::steady_clock::now();
    std::vector<Choice> choices = all_choices();
    if (quick) choices = {choices[0], choices[2], choices[5]};
    const int seeds = quick ? 2 : 4;
    const std::vector<std::string> base = quick
        ? std::vector<std::string>{"run.events=200000", "run.discard=30000", "run.discard_replacements=0", "output.movie=false"}
        : std::vector<std::string>{"output.movie=false"};
    std::vector<SceneDef> scenes;
    std::vector<fs::path> dirs;
    std::vector<std::string> labels;
    for (const auto& c : choices)
        for (int seed = 1; seed <= seeds; ++seed) {
            SceneSource src;
            src.sets = base;
            src.sets.insert(src.sets.end(), c.sets.begin(), c.sets.end());
            src.sets.push_back("run.seed=" + std::to_string(seed));
            SceneResult r = load_scene(src);
            if (!r.error.empty()) {
                std::cerr << "impulse: choice " << c.name << ": " << r.error << "\n";
                return 1;
            }
            scenes.push_back(r.scene);
            dirs.push_back(out / c.name / ("seed=" + std::to_string(seed)));
            labels.push_back(c.name + ", seed " + std::to_string(seed));
        }
    if (auto err = make_output_dir(out); !err.empty()) {
        std::cerr << "impulse: " << err << "\n";
        return 2;
    }
    std::vector<std::size_t> todo;
    for (std::size_t k = 0; k < scenes.size(); ++k)
        if (!completed(dirs[k])) {
            std::error_code ec;
            fs::create_directories(dirs[k].parent_path(), ec);
            todo.push_back(k);
        }
    if (!quiet)
        std::cout << "impulse paper --study choices: " << choices.size() << " choices x " << seeds << " seeds; "
                  << todo.size() << " runs to do\n";
    run_points(scenes, dirs, labels, todo, jobs, quiet);
    if (int sig = interrupt_signal()) return 128 + sig;
    const int j = jobs > 0 ? jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();

    // Per choice: every quantity's seed mean and standard error, and the seed-pooled P(I).
    std::vector<std::array<SeedStats, kQ>> stats(choices.size());
    std::vector<int> unsteady(choices.size(), 0);  // runs that failed their stationarity test
    std::vector<ImpulseCurve> curves;
    std::string failed;
    for (std::size_t c = 0; c < choices.size(); ++c) {
        std::array<std::vector<double>, kQ> values;
        ImpulseCurve curve{choices[c].name, {}, {}};
        int pooled = 0, not_stationary = 0;
        for (int seed = 1; seed <= seeds; ++seed) {
            const fs::path dir = dirs[c * static_cast<std::size_t>(seeds) + static_cast<std::size_t>(seed - 1)];
            if (!completed(dir)) {
                failed += "- " + choices[c].name + ", seed " + std::to_string(seed) + ": " +
                          summary_field(slurp(dir / "summary.json"), "error") + "\n";
                continue;
            }
            const std::string s = slurp(dir / "summary.json");
            not_stationary += summary_field(s, "stationary") == "false";
            for (std::size_t q = 0; q < kQ; ++q) values[q].push_back(read_quantity(s, kQuantities[q].key));
            const Columns p = read_csv(dir / "impulse.csv");
            if (!p.count("i") || !p.count("p_all")) continue;
            if (curve.i.empty()) {
                curve.i = p.at("i");
                curve.p.assign(curve.i.size(), 0);
            }
            for (std::size_t k = 0; k < curve.p.size() && k < p.at("p_all").size(); ++k) curve.p[k] += p.at("p_all")[k];
            ++pooled;
        }
        for (auto& v : curve.p) v /= std::max(pooled, 1);
        for (std::size_t q = 0; q < kQ; ++q) stats[c][q] = stat(values[q]);
        unsteady[c] = not_stationary;
        if (pooled > 0) curves.push_back(curve);
    }
    if (stats.empty() || stats[0][0].n < 2) {
        std::cerr << "impulse: the defaults did not finish in at least 2 seeds; nothing to compare\n";
        return 1;
    }
    auto z_of = [&](std::size_t c, std::size_t q) {
        const SeedStats &a = stats[c][q], &b = stats[0][q];
        const double e = std::hypot(a.se, b.se);
        return e > 0 ? (a.mean - b.mean) / e : std::nan("");
    };

    // (The --set values of each choice are listed in report.md: they hold quotes.)
    std::string csv = "choice,seeds";
    for (const auto& q : kQuantities) csv += std::string(",") + q.key + "," + q.key + "_error," + q.key + "_z";
    csv += "\n";
    for (std::size_t c = 0; c < choices.size(); ++c) {
        csv += choices[c].name + "," + std::to_string(stats[c][0].n);
        for (std::size_t q = 0; q < kQ; ++q)
            csv += "," + format_double(stats[c][q].mean) + "," + format_double(stats[c][q].se) + "," +
                   (c == 0 ? std::string() : format_double(z_of(c, q)));
        csv += "\n";
    }
    write_file_atomic(out / "choices.csv", csv);
    try {
        render::PlotSpec f = impulse_family_plot(curves, "P(I/⟨I⟩) for each modelling choice at 9 d, " +
                                                             std::to_string(seeds) + " seeds pooled, log-log");
        f.x.log = true;
        f.x.lo = 1e-3;
        f.x.hi = 10;
        f.legend = render::Corner::BottomLeft;
        write_plots({{f, out / "choices_impulse.png"}});
    } catch (const std::exception& e) {
        std::cerr << "impulse: figures: " << e.what() << "\n";
        return 1;
    }

    std::string r = "# Modelling choices the paper leaves open, side by side\n\n";
    r += "Made by `impulse paper --study choices" + std::string(quick ? " --quick" : "") + "`: " +
         std::to_string(choices.size()) + " choices at the default opening (9 d), seeds 1.." + std::to_string(seeds) +
         " each, " + (quick ? std::string("2e5 collisions") : std::string("the default run (2e6 collisions, discarded "
                                                                           "until one replacement)")) +
         "; " + fmt("%.0f", seconds) + " s of wall time, " + std::to_string(j) + " runs at a time. ± is the standard "
         "error of the seed mean; z = (choice − defaults) / combined error. The exponent a of P(I) ∝ I^a is fitted "
         "on [1e-3, 3e-2] <I> (a plateau would be a = 0).";
    std::string analysis_only;
    for (const auto& c : choices)
        if (!c.dynamics) analysis_only += (analysis_only.empty() ? "" : ", ") + c.name;
    if (!analysis_only.empty())
        r += " " + analysis_only + " change only the analysis, not the dynamics: the same runs, so their v_f, "
             "ratio and exponent equal the defaults'.";
    if (quick) r += " **Quick run for CI: the numbers are noise, not a result.**";
    r += "\n\n";
    if (!failed.empty()) r += "Runs that did not finish, left out:\n\n" + failed + "\n";
    r += "| choice |";
    for (const auto& q : kQuantities) r += std::string(" ") + q.words + " | z |";
    r += "\n|---|";
    for (std::size_t q = 0; q < kQ; ++q) r += "---|---|";
    r += "\n";
    for (std::size_t c = 0; c < choices.size(); ++c) {
        r += "| " + choices[c].name + " |";
        for (std::size_t q = 0; q < kQ; ++q) {
            r += " " + fmt(kQuantities[q].format, stats[c][q].mean) + " ± " + fmt(kQuantities[q].format, stats[c][q].se) +
                 " | " + (c == 0 ? std::string("") : fmt("%+.1f", z_of(c, q))) + " |";
        }
        r += "\n";
    }
    r += "\n## What each choice is\n\n";
    for (const auto& c : choices) {
        std::string sets;
        for (const auto& s : c.sets) sets += (sets.empty() ? "" : " ") + ("`--set " + s + "`");
        r += "- **" + c.name + "**: " + c.words + (sets.empty() ? "" : " (" + sets + ")") + ".\n";
    }
    r += "\n## Does a choice change the answer?\n\n";
    r += "A choice changes a number when |z| > 3 (with " + std::to_string(seeds) +
         " seeds a chance |z| > 3 is rare, but not impossible over the " + std::to_string(kQ * (choices.size() - 1)) +
         " comparisons).\n\n";
    for (std::size_t c = 1; c < choices.size(); ++c) {
        std::string changed;
        for (std::size_t q = 0; q < kQ; ++q) {
            const double z = z_of(c, q);
            if (std::isfinite(z) && std::fabs(z) > 3)
                changed += (changed.empty() ? "" : ", ") + std::string(kQuantities[q].words) + " " +
                           fmt(kQuantities[q].format, stats[0][q].mean) + " → " + fmt(kQuantities[q].format, stats[c][q].mean) +
                           " (z = " + fmt("%+.1f", z) + ")";
        }
        const double a = stats[c][2].mean, ae = stats[c][2].se;
        const bool plateau = std::isfinite(a) && std::isfinite(ae) && std::fabs(a) < 2 * ae + 0.1;
        r += "- **" + choices[c].name + "**: " + (changed.empty() ? "changes none of them" : "changes " + changed) +
             "; small-I exponent " + fmt("%.2f", a) + " ± " + fmt("%.2f", ae) +
             (plateau ? ", a plateau as the paper describes" : ", no plateau (P(I) still falls towards I = 0)") + ".";
        // A result the collapse remedy shapes, or one that drifts, is not a property of the choice.
        const double reg = stats[c][kQ - 1].mean;
        if (std::isfinite(reg) && reg > 0.01)
            r += " **Caution:** " + fmt("%.0f", 100 * reg) + "% of its collisions were made elastic by the collapse "
                 "remedy (defaults: " + fmt("%.2f", 100 * stats[0][kQ - 1].mean) + "%), so these numbers are shaped by "
                 "the remedy rather than by the choice alone.";
        if (unsteady[c] > 0)
            r += " " + std::to_string(unsteady[c]) + " of its " + std::to_string(stats[c][0].n) +
                 " runs failed their own stationarity test.";
        r += "\n";
    }
    r += "\n![P(I) for each choice](choices_impulse.png)\n";
    write_file_atomic(out / "report.md", r);
    if (!quiet) std::cout << "wrote " << (out / "report.md").string() << ", choices.csv, choices_impulse.png\n";
    return 0;
}

}  // namespace impulse::cli
