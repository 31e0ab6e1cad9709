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
#include <vector>

#include "bench/bench_measure.h"
#include "cli/commands.h"
#include "paper/paper_points.h"
#include "run/figures.h"
#include "run/interrupt.h"
#include "run/output.h"
#include "run/sweep.h"
#include "scene_keys.h"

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
         "re-injected at rest, not with the exit velocity. A disk at rest stays on the injection line for over a "
         "time unit, so the line fills and about half the disks wait for room; the pile only fills the funnel, the "
         "v_f band (1 to 6 d above the funnel) then samples falling disks, and this v_f is not the pile's",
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

// The runs: every choice over the same seeds.
struct Choices {
    std::vector<Choice> choices;
    int seeds = 0;
    bool quick = false;
    PlannedRuns runs;  // choice c, seed s at c * seeds + (s - 1)
    // Per choice: every quantity's seed mean and standard error, the seed-pooled P(I) and the
    // runs that failed their stationarity test.
    std::vector<std::array<SeedStats, kQ>> stats;
    std::vector<int> unsteady;
    std::vector<ImpulseCurve> curves;
    std::string failed;  // the runs that did not finish, as report lines
    double seconds = 0;
    int jobs = 0;
    // z of choice c against the defaults for quantity q (NaN without errors).
    double z(std::size_t c, std::size_t q) const {
        const SeedStats &a = stats[c][q], &b = stats[0][q];
        const double e = std::hypot(a.se, b.se);
        return e > 0 ? (a.mean - b.mean) / e : std::nan("");
    }
};

bool plan_choices(Choices& d, const fs::path& out) {
    const std::vector<std::string> base = d.quick
        ? std::vector<std::string>{"run.events=200000", "run.discard=30000", "run.discard_replacements=0", "output.movie=false"}
        : std::vector<std::string>{"output.movie=false"};
    for (const auto& c : d.choices)
        for (int seed = 1; seed <= d.seeds; ++seed) {
            std::vector<std::string> sets = base;
            sets.insert(sets.end(), c.sets.begin(), c.sets.end());
            sets.push_back("run.seed=" + std::to_string(seed));
            if (!plan_run(d.runs, sets, out / c.name / ("seed=" + std::to_string(seed)),
                          c.name + ", seed " + std::to_string(seed), "choice " + c.name))
                return false;
        }
    return true;
}

// One choice's runs read back: the quantities' seed statistics and the pooled P(I).
void collect(Choices& d, std::size_t c) {
    std::array<std::vector<double>, kQ> values;
    ImpulseCurve curve{d.choices[c].name, {}, {}};
    int pooled = 0, not_stationary = 0;
    for (int seed = 1; seed <= d.seeds; ++seed) {
        const fs::path dir = d.runs.dirs[c * static_cast<std::size_t>(d.seeds) + static_cast<std::size_t>(seed - 1)];
        if (!completed(dir)) {
            d.failed += "- " + d.choices[c].name + ", seed " + std::to_string(seed) + ": " +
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
    for (std::size_t q = 0; q < kQ; ++q) d.stats[c][q] = finite_seed_stats(values[q]);
    d.unsteady[c] = not_stationary;
    if (pooled > 0) d.curves.push_back(curve);
}

// (The --set values of each choice are listed in report.md: they hold quotes.)
std::string choices_csv(const Choices& d) {
    std::string csv = "choice,seeds";
    for (const auto& q : kQuantities) csv += std::string(",") + q.key + "," + q.key + "_error," + q.key + "_z";
    csv += "\n";
    for (std::size_t c = 0; c < d.choices.size(); ++c) {
        csv += d.choices[c].name + "," + std::to_string(d.stats[c][0].n);
        for (std::size_t q = 0; q < kQ; ++q)
            csv += "," + format_double(d.stats[c][q].mean) + "," + format_double(d.stats[c][q].se) + "," +
                   (c == 0 ? std::string() : format_double(d.z(c, q)));
        csv += "\n";
    }
    return csv;
}

std::string report_header(const Choices& d) {
    std::string r = "# Modelling choices the paper leaves open, side by side\n\n";
    r += "Made by `impulse paper --study choices" + std::string(d.quick ? " --quick" : "") + "`: " +
         std::to_string(d.choices.size()) + " choices at the default opening (9 d), seeds 1.." + std::to_string(d.seeds) +
         " each, " + (d.quick ? std::string("2e5 collisions") : std::string("the default run (2e6 collisions, discarded "
                                                                             "until one replacement)")) +
         "; " + fmt("%.0f", d.seconds) + " s of wall time, " + std::to_string(d.jobs) + " runs at a time. ± is the standard "
         "error of the seed mean; z = (choice − defaults) / combined error. The exponent a of P(I) ∝ I^a is fitted "
         "on [1e-3, 3e-2] <I> (a plateau would be a = 0).";
    std::string analysis_only;
    for (const auto& c : d.choices)
        if (!c.dynamics) analysis_only += (analysis_only.empty() ? "" : ", ") + c.name;
    if (!analysis_only.empty())
        r += " " + analysis_only + " change only the analysis, not the dynamics: the same runs, so their v_f, "
             "ratio and exponent equal the defaults'.";
    if (d.quick) r += " **Quick run for CI: the numbers are noise, not a result.**";
    r += "\n\n";
    if (!d.failed.empty()) r += "Runs that did not finish, left out:\n\n" + d.failed + "\n";
    return r;
}

std::string report_table(const Choices& d) {
    std::string r = "| choice |";
    for (const auto& q : kQuantities) r += std::string(" ") + q.words + " | z |";
    r += "\n|---|";
    for (std::size_t q = 0; q < kQ; ++q) r += "---|---|";
    r += "\n";
    for (std::size_t c = 0; c < d.choices.size(); ++c) {
        r += "| " + d.choices[c].name + " |";
        for (std::size_t q = 0; q < kQ; ++q) {
            r += " " + fmt(kQuantities[q].format, d.stats[c][q].mean) + " ± " + fmt(kQuantities[q].format, d.stats[c][q].se) +
                 " | " + (c == 0 ? std::string("") : fmt("%+.1f", d.z(c, q))) + " |";
        }
        r += "\n";
    }
    r += "\n## What each choice is\n\n";
    for (const auto& c : d.choices) {
        std::string sets;
        for (const auto& s : c.sets) sets += (sets.empty() ? "" : " ") + ("`--set " + s + "`");
        r += "- **" + c.name + "**: " + c.words + (sets.empty() ? "" : " (" + sets + ")") + ".\n";
    }
    return r;
}

// A choice changes a number when |z| > 3; a plateau is an exponent within 2 sigma + 0.1 of 0.
std::string report_verdicts(const Choices& d) {
    std::string r = "\n## Does a choice change the answer?\n\n";
    r += "A choice changes a number when |z| > 3 (with " + std::to_string(d.seeds) +
         " seeds a chance |z| > 3 is rare, but not impossible over the " + std::to_string(kQ * (d.choices.size() - 1)) +
         " comparisons).\n\n";
    for (std::size_t c = 1; c < d.choices.size(); ++c) {
        std::string changed;
        for (std::size_t q = 0; q < kQ; ++q) {
            const double z = d.z(c, q);
            if (std::isfinite(z) && std::fabs(z) > 3)
                changed += (changed.empty() ? "" : ", ") + std::string(kQuantities[q].words) + " " +
                           fmt(kQuantities[q].format, d.stats[0][q].mean) + " → " +
                           fmt(kQuantities[q].format, d.stats[c][q].mean) + " (z = " + fmt("%+.1f", z) + ")";
        }
        const double a = d.stats[c][2].mean, ae = d.stats[c][2].se;
        const bool plateau = std::isfinite(a) && std::isfinite(ae) && std::fabs(a) < 2 * ae + 0.1;
        r += "- **" + d.choices[c].name + "**: " + (changed.empty() ? "changes none of them" : "changes " + changed) +
             "; small-I exponent " + fmt("%.2f", a) + " ± " + fmt("%.2f", ae) +
             (plateau ? ", a plateau as the paper describes" : ", no plateau (P(I) still falls towards I = 0)") + ".";
        // A result the collapse remedy shapes, or one that drifts, is not a property of the choice.
        const double reg = d.stats[c][kQ - 1].mean;
        if (std::isfinite(reg) && reg > 0.01)
            r += " **Caution:** " + fmt("%.0f", 100 * reg) + "% of its collisions were made elastic by the collapse "
                 "remedy (defaults: " + fmt("%.2f", 100 * d.stats[0][kQ - 1].mean) + "%), so these numbers are shaped by "
                 "the remedy rather than by the choice alone.";
        if (d.unsteady[c] > 0)
            r += " " + std::to_string(d.unsteady[c]) + " of its " + std::to_string(d.stats[c][0].n) +
                 " runs failed their own stationarity test.";
        r += "\n";
    }
    r += "\n" + plot_link("P(I) for each choice", "choices_impulse.png") + "\n";
    return r;
}

render::PlotSpec choices_figure(const Choices& d) {
    render::PlotSpec f = impulse_family_plot(d.curves, "P(I/⟨I⟩) for each modelling choice at 9 d, " +
                                                           std::to_string(d.seeds) + " seeds pooled, log-log");
    f.x.log = true;
    f.x.lo = 1e-3;
    f.x.hi = 10;
    f.legend = render::Corner::BottomLeft;
    return f;
}

}  // namespace

int paper_choices_command(const fs::path& out, bool quick, int jobs, bool quiet) {
    const auto t_start = std::chrono::steady_clock::now();
    Choices d;
    d.choices = all_choices();
    if (quick) d.choices = {d.choices[0], d.choices[2], d.choices[5]};
    d.seeds = quick ? 2 : 4;
    d.quick = quick;
    if (!plan_choices(d, out)) return 1;
    if (auto err = make_output_dir(out); !err.empty()) {
        std::cerr << "impulse: " << err << "\n";
        return 2;
    }
    const auto todo = runs_to_do(d.runs);
    for (std::size_t k : todo) {
        std::error_code ec;
        fs::create_directories(d.runs.dirs[k].parent_path(), ec);
    }
    if (!quiet)
        std::cout << "impulse paper --study choices: " << d.choices.size() << " choices x " << d.seeds << " seeds; "
                  << todo.size() << " runs to do\n";
    run_points(d.runs.scenes, d.runs.dirs, d.runs.labels, todo, jobs, quiet);
    if (int sig = interrupt_signal()) return 128 + sig;
    d.jobs = jobs_used(jobs);
    d.seconds = seconds_since(t_start);
    d.stats.resize(d.choices.size());
    d.unsteady.assign(d.choices.size(), 0);
    for (std::size_t c = 0; c < d.choices.size(); ++c) collect(d, c);
    if (d.stats.empty() || d.stats[0][0].n < 2) {
        std::cerr << "impulse: the defaults did not finish in at least 2 seeds; nothing to compare\n";
        return 1;
    }
    write_file_atomic(out / "choices.csv", choices_csv(d));
    if (!write_figures({{choices_figure(d), out / "choices_impulse.png"}})) return 1;
    write_file_atomic(out / "report.md", report_header(d) + report_table(d) + report_verdicts(d));
    if (!quiet) std::cout << "wrote " << (out / "report.md").string() << ", choices.csv, choices_impulse.png\n";
    return 0;
}

}  // namespace impulse::cli
