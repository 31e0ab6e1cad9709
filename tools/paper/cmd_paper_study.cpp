// impulse paper --study small-impulses [--out DIR] [--quick] [--jobs J] [--quiet]
// Puts the paper's small-impulse statements to the test: hopper openings from fast flow down
// toward where sustained flow stops (14.5 ... 5 d at sieve p = 0.4) and the second knob, the
// sieve reflection p = 0.6 and 0.8 at 9 d, every point with logarithmic P(I) bins so that the
// region I -> 0 is resolved. Figures: (a) P(I/<I>) log-log for every point (disk-disk), (b) the
// same for every collision (walls and sieve included) at the slowest and fastest point, (c) the
// ratio against v_f with the weighted fit's extrapolation to ratio 1, (d) S P(S) at the slowest
// points; report.md with a table of the points and a verdict on each statement decided by the
// numbers. --quick: 3 points of 2e5 collisions (a CI smoke test, not a result).
// Points that fail (e.g. flow stops before the discard is over) are reported and left out.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>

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

struct StudyPoint {
    double opening = 0, sieve = 0.4;
    std::int64_t events = 0;
};

struct StudyPlan {
    std::vector<StudyPoint> points;
    int seeds = 0;  // every point over seeds 1 .. seeds
    std::int64_t discard = 0;
    double discard_replacements = 1;
};

// Slow flows (openings <= 6 d) need more than 2e6 collisions for one replacement of the 500
// disks: they get 6e6 (7 d and the slower sieve points 3e6), keeping discard_replacements = 1.
// Every point runs over 4 seeds: at v_f ~ 1 the flow switches between a faster state with small
// clusters and a slower one with large clusters, each lasting of order 1e7 collisions, so one
// run's own error bars cannot see the spread of v_f and S_max (docs/statistics.md); the study
// reports the seed mean and the standard error between the seeds.
StudyPlan study_plan(bool quick) {
    StudyPlan p;
    if (quick) {
        for (double o : {14.5, 9.0, 7.0}) p.points.push_back({o, 0.4, 200000});
        p.seeds = 2;
        p.discard = 30000;
        p.discard_replacements = 0;
        return p;
    }
    for (double o : {14.5, 11.0, 9.0, 8.0, 7.0, 6.0, 5.0})
        p.points.push_back({o, 0.4, o <= 6 ? 6000000 : o <= 7 ? 3000000 : 2000000});
    p.points.push_back({9.0, 0.6, 3000000});
    p.points.push_back({9.0, 0.8, 3000000});
    p.seeds = 4;
    p.discard = 150000;
    p.discard_replacements = 1;
    return p;
}

std::string point_name(const StudyPoint& p) {
    return "hopper.opening=" + format_double(p.opening) + ",hopper.sieve_reflect=" + format_double(p.sieve);
}

std::string seed_dir(int seed) { return "seed=" + std::to_string(seed); }

// One point over its seeds: v_f, the ratio, S_max and the small-I exponent as the seed mean
// with the standard error between the seeds (sd / sqrt(n)); the fractions below a threshold
// and the zero count pooled over every disk-disk collision of the seeds; the histograms pooled
// (densities averaged, counts summed: every seed bins I/<I> on the same logarithmic edges).
struct Result {
    StudyPoint at;
    int runs = 0, stationary = 0;  // seeds that finished; of them, passed their stationarity test
    double v_f = 0, v_err = 0, ratio = 0, ratio_err = 0, s_max = 0, s_max_err = 0;
    double slope = 0, slope_err = 0;
    double below[4] = {0, 0, 0, 0};
    double zero = 0, collisions = 0;
    Columns impulse, every;
    std::vector<std::int64_t> clusters;  // cluster counts by size, summed over the seeds
};

// Adds `c` into the pooled `sum` (column "i" kept, count_* summed, the rest summed and divided
// by the number of runs at the end by average_columns).
void pool_columns(Columns& sum, const Columns& c) {
    for (const auto& [name, v] : c) {
        auto& s = sum[name];
        if (name == "i") {
            if (s.empty()) s = v;
            continue;
        }
        if (s.size() < v.size()) s.resize(v.size(), 0);
        for (std::size_t k = 0; k < v.size(); ++k) s[k] += v[k];
    }
}
void average_columns(Columns& sum, int runs) {
    for (auto& [name, v] : sum)
        if (name != "i" && name.rfind("count_", 0) != 0)
            for (auto& x : v) x /= std::max(runs, 1);
}

Result read_result(const std::vector<fs::path>& dirs, const StudyPoint& at) {
    Result r;
    r.at = at;
    std::vector<double> v, ratio, s_max, slope;
    const char* names[4] = {"1e-3", "1e-6", "1e-9", "1e-12"};
    for (const fs::path& dir : dirs) {
        const PointRun p = read_point_run(dir);
        const std::string& s = p.summary;
        ++r.runs;
        r.stationary += p.stationary;
        v.push_back(p.v_f);
        ratio.push_back(p.ratio);
        s_max.push_back(p.s_max);
        slope.push_back(summary_number(s, "small_impulse_slope"));
        const double n = summary_number(s, "impulse_collisions");
        r.collisions += n;
        r.zero += summary_number(s, "zero_impulses");
        for (int k = 0; k < 4; ++k) r.below[k] += n * summary_nested(s, "impulse_fraction_below", names[k]);
        pool_columns(r.impulse, p.impulse);
        pool_columns(r.every, read_csv(dir / "impulse_every.csv"));
        const std::vector<std::int64_t> c = cluster_counts(dir);
        if (r.clusters.size() < c.size()) r.clusters.resize(c.size(), 0);
        for (std::size_t k = 0; k < c.size(); ++k) r.clusters[k] += c[k];
    }
    for (auto& b : r.below) b /= std::max(r.collisions, 1.0);
    average_columns(r.impulse, r.runs);
    average_columns(r.every, r.runs);
    auto stat = [](const std::vector<double>& x, double& mean, double& se) {
        const SeedStats st = finite_seed_stats(x);
        mean = st.mean;
        se = st.se;
    };
    stat(v, r.v_f, r.v_err);
    stat(ratio, r.ratio, r.ratio_err);
    stat(s_max, r.s_max, r.s_max_err);
    stat(slope, r.slope, r.slope_err);
    return r;
}

// Exponent a of P ~ I^a over [lo, hi] from a logarithmically binned histogram: least squares
// of log P against log I over the bins with counts, each weighted by its count (Var log P ~
// 1/count); the error from the fit.
struct Slope {
    double a = std::nan(""), error = std::nan("");
    int bins = 0;
};
Slope histogram_slope(const Columns& c, const std::string& name, double lo, double hi) {
    Slope s;
    if (!c.count("i") || !c.count("p_" + name) || !c.count("count_" + name)) return s;
    const auto& i = c.at("i");
    const auto& p = c.at("p_" + name);
    const auto& n = c.at("count_" + name);
    double sw = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (std::size_t k = 0; k < i.size() && k < p.size() && k < n.size(); ++k) {
        if (i[k] < lo || i[k] > hi || !(n[k] > 0) || !(p[k] > 0)) continue;
        const double x = std::log(i[k]), y = std::log(p[k]), w = n[k];
        sw += w;
        sx += w * x;
        sy += w * y;
        sxx += w * x * x;
        sxy += w * x * y;
        ++s.bins;
    }
    const double det = sw * sxx - sx * sx;
    if (s.bins < 2 || !(det > 0)) return s;
    s.a = (sw * sxy - sx * sy) / det;
    s.error = std::sqrt(sw / det);
    return s;
}

// Fraction of a histogram's samples in bins whose centre lies below `i` (the histogram's
// density times width gives each bin's fraction of all samples, in range or not).
double fraction_below_centre(const Columns& c, const std::string& name, double i_top) {
    if (!c.count("i") || !c.count("p_" + name)) return std::nan("");
    const auto& i = c.at("i");
    const auto& p = c.at("p_" + name);
    if (i.size() < 2) return std::nan("");
    const double r = std::sqrt(i[1] / i[0]);  // log bins: edges at centre / r and centre * r
    double f = 0;
    for (std::size_t k = 0; k < i.size() && k < p.size(); ++k)
        if (i[k] < i_top) f += p[k] * i[k] * (r - 1 / r);
    return f;
}

// Weighted straight line y = a + b x with the slope's error (sigma floored at `floor`).
struct Line {
    double slope = std::nan(""), slope_error = std::nan("");
};
Line weighted_line(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& e,
                   double floor) {
    double sw = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
    int n = 0;
    for (std::size_t k = 0; k < x.size(); ++k) {
        if (!std::isfinite(x[k]) || !std::isfinite(y[k])) continue;
        const double sigma = std::max(std::isfinite(e[k]) ? e[k] : 0.0, floor);
        const double w = 1 / (sigma * sigma);
        sw += w;
        sx += w * x[k];
        sy += w * y[k];
        sxx += w * x[k] * x[k];
        sxy += w * x[k] * y[k];
        ++n;
    }
    Line l;
    const double det = sw * sxx - sx * sx;
    if (n < 2 || !(det > 0)) return l;
    l.slope = (sw * sxy - sx * sy) / det;
    l.slope_error = std::sqrt(sw / det);
    return l;
}

// A second hump of S P(S): a local maximum at S > 2 S_max over bins of at least 20 counts, the
// bins those of the cluster figure. Returns its S, or NaN when there is none.
double second_hump(const std::vector<std::int64_t>& count, double s_max) {
    const std::vector<ClusterBin> b = cluster_bins(count);
    for (std::size_t k = 1; k + 1 < b.size(); ++k)
        if (b[k].centre > 2 * s_max && b[k].count >= 20 && b[k].sp > b[k - 1].sp && b[k].sp > b[k + 1].sp)
            return b[k].centre;
    return std::nan("");
}

// Spearman's rank correlation of two equally long series (NaN with fewer than 3 points).
double rank_correlation(const std::vector<double>& x, const std::vector<double>& y) {
    const std::size_t n = x.size();
    if (n < 3) return std::nan("");
    auto ranks = [&](const std::vector<double>& v) {
        std::vector<std::size_t> idx(n);
        for (std::size_t k = 0; k < n; ++k) idx[k] = k;
        std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return v[a] < v[b]; });
        std::vector<double> r(n);
        for (std::size_t k = 0; k < n;) {
            std::size_t j = k;
            while (j + 1 < n && v[idx[j + 1]] == v[idx[k]]) ++j;
            for (std::size_t m = k; m <= j; ++m) r[idx[m]] = 0.5 * static_cast<double>(k + j);
            k = j + 1;
        }
        return r;
    };
    const auto rx = ranks(x), ry = ranks(y);
    double mx = 0, my = 0;
    for (std::size_t k = 0; k < n; ++k) {
        mx += rx[k] / static_cast<double>(n);
        my += ry[k] / static_cast<double>(n);
    }
    double sxy = 0, sxx = 0, syy = 0;
    for (std::size_t k = 0; k < n; ++k) {
        sxy += (rx[k] - mx) * (ry[k] - my);
        sxx += (rx[k] - mx) * (rx[k] - mx);
        syy += (ry[k] - my) * (ry[k] - my);
    }
    // Ranks differ by at least 1/2 unless all tie: below that the sums are rounding (all equal).
    return sxx > 0.1 && syy > 0.1 ? sxy / std::sqrt(sxx * syy) : std::nan("");
}

std::string pm(double v, double e, const char* f = "%.3f") { return fmt(f, v) + " ± " + fmt(f, e); }
std::string verdict(bool yes) { return yes ? "**reproduced**" : "**not reproduced**"; }
std::string label(const Result& p) {
    return "d = " + fmt("%g", p.at.opening) + ", p = " + fmt("%g", p.at.sieve) + ", v_f = " + fmt("%.2f", p.v_f);
}

// Log-log P(I): the family plot on logarithmic axes from the first bin at 1e-4 <I>.
render::PlotSpec loglog(render::PlotSpec p) {
    p.x.log = true;
    p.x.lo = 1e-4;
    p.x.hi = 10;
    p.legend = render::Corner::BottomLeft;
    return p;
}

// The finished points and what the figures and the statements read from them.
struct Study {
    StudyPlan plan;
    bool quick = false;
    std::vector<Result> pts;  // the points that finished, slowest first
    std::string dropped;      // the others, with their error, as report lines
    const Result *slowest = nullptr, *fastest = nullptr;
    std::vector<const Result*> series;  // the opening series at p = 0.4, slowest first
    std::vector<RatioPoint> rp;         // of the series
    RatioFit fit;
    std::size_t n_slow = 0;  // the slowest points of Fig. (d) and statement (v)
    double sim_seconds = 0;
    int jobs = 0;
};

// Fills `d` in place (its pointers point into d.pts). False when fewer than two points finished.
bool gather(Study& d, const PlannedRuns& runs) {
    const auto seeds = static_cast<std::size_t>(d.plan.seeds);
    for (std::size_t k = 0; k < d.plan.points.size(); ++k) {
        std::vector<fs::path> done;
        for (std::size_t s = 0; s < seeds; ++s) {
            const fs::path& dir = runs.dirs[k * seeds + s];
            if (completed(dir)) {
                done.push_back(dir);
                continue;
            }
            std::string why = summary_field(slurp(dir / "summary.json"), "error");
            d.dropped += "- " + runs.labels[k * seeds + s] + " (" + std::to_string(d.plan.points[k].events) +
                         " collisions): " + (why.empty() ? std::string("did not finish") : why) + "\n";
        }
        if (!done.empty()) d.pts.push_back(read_result(done, d.plan.points[k]));
    }
    if (d.pts.size() < 2) return false;
    std::sort(d.pts.begin(), d.pts.end(), [](const Result& a, const Result& b) { return a.v_f < b.v_f; });
    d.slowest = &d.pts.front();
    d.fastest = &d.pts.back();
    for (const auto& p : d.pts)
        if (p.at.sieve == 0.4) d.series.push_back(&p);
    for (const Result* p : d.series) d.rp.push_back({p->v_f, p->v_err, p->ratio, p->ratio_err});
    d.fit = fit_ratio(d.rp);
    d.n_slow = std::min<std::size_t>(3, d.pts.size());
    return true;
}

const StudyPoint& point_of(const Study& d, std::size_t run) {
    return d.plan.points[run / static_cast<std::size_t>(d.plan.seeds)];
}

// ---- The figures, one declaration each.

render::PlotSpec fig_a(const Study& d) {
    std::vector<ImpulseCurve> curves;
    for (const auto& p : d.pts) curves.push_back({label(p), p.impulse.at("i"), p.impulse.at("p_all")});
    return loglog(impulse_family_plot(curves, "(a) P(I/⟨I⟩), disk-disk collisions, log-log"));
}

render::PlotSpec fig_b(const Study& d) {
    std::vector<ImpulseCurve> curves;
    for (const Result* p : {d.slowest, d.fastest}) {
        curves.push_back({"disk-disk, " + label(*p), p->impulse.at("i"), p->impulse.at("p_all")});
        if (p->every.count("p_every"))
            curves.push_back({"every collision, " + label(*p), p->every.at("i"), p->every.at("p_every")});
    }
    render::PlotSpec b =
        loglog(impulse_family_plot(curves, "(b) P(I/⟨I⟩): disk-disk against every collision (walls, sieve)"));
    for (std::size_t k = 0; k < b.series.size(); ++k) {
        b.series[k].colour = render::series_colour(k < 2 ? 0 : 1);
        b.series[k].dashed = k % 2 == 1;
    }
    return b;
}

render::PlotSpec fig_c(const Study& d) {
    render::PlotSpec c = ratio_plot(d.rp, "(c) P(I_peak)/P(I_min) against v_f, fit over the sieve p = 0.4 points");
    if (!c.series.empty()) c.series[0].label = "sieve p = 0.4 (openings)";
    render::Series other;
    other.label = "sieve p = 0.6, 0.8 at 9 d (not fitted)";
    other.line = false;
    other.markers = true;
    other.colour = render::series_colour(2);
    for (const auto& p : d.pts)
        if (p.at.sieve != 0.4) {
            other.x.push_back(p.v_f);
            other.y.push_back(p.ratio);
            other.y_error.push_back(p.ratio_err);
        }
    if (!other.x.empty()) c.series.push_back(other);
    return c;
}

render::PlotSpec fig_d(const Study& d) {
    std::vector<ClusterCurve> cc;
    for (std::size_t k = 0; k < d.n_slow; ++k)
        cc.push_back({label(d.pts[k]), d.pts[k].clusters, d.pts[k].s_max, d.pts[k].s_max_err});
    return cluster_family_plot(cc, "(d) S · P(S) at the slowest flows");
}

struct Figure {
    const char* file;
    render::PlotSpec (*make)(const Study&);
};
const Figure kFigures[] = {
    {"small_a_impulse.png", fig_a},
    {"small_b_every.png", fig_b},
    {"small_c_ratio.png", fig_c},
    {"small_d_clusters.png", fig_d},
};

// ---- report.md, section by section.

std::string report_header(const Study& d) {
    const StudyPlan& plan = d.plan;
    std::string r = "# The paper's small-impulse statements, tested\n\n";
    r += "Made by `impulse paper --study small-impulses" + std::string(d.quick ? " --quick" : "") + "`: " +
         std::to_string(plan.points.size()) + " points (" + std::to_string(d.pts.size()) + " finished), each over seeds 1.." +
         std::to_string(plan.seeds) + ", P(I) in " +
         "160 logarithmic bins from 1e-4 <I> (analysis.bins = \"log\"), at least " + std::to_string(plan.discard) +
         " collisions discarded" +
         (plan.discard_replacements > 0
              ? " and until " + fmt("%g", plan.discard_replacements) + " replacement(s) of the disks"
              : std::string(" (no replacement required)")) +
         "; 2e6 collisions per point, 3e6 at 7 d and at sieve p = 0.6 and 0.8, 6e6 at 6 and 5 d (slow flows need "
         "more for one replacement). Simulation and figures took " +
         fmt("%.1f", d.sim_seconds) + " s of wall time (" + std::to_string(d.jobs) + " points at a time).";
    if (d.quick)
        r += " **Quick run: 2e5 collisions, no replacement discarded, for CI; the numbers are noisy and the "
             "verdicts below are not a result.**";
    r += "\n\n";
    if (!d.dropped.empty()) r += "Points that did not finish, left out of everything below:\n\n" + d.dropped + "\n";
    return r;
}

std::string report_points(const Study& d) {
    std::string r = "## The points\n\n";
    r += "| opening | sieve p | v_f | ratio | small-I exponent | below 1e-3 | below 1e-6 | below 1e-9 | below 1e-12 | "
         "zero_impulses | s_max | seeds stationary |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& p : d.pts)
        r += "| " + fmt("%g", p.at.opening) + " | " + fmt("%g", p.at.sieve) + " | " + pm(p.v_f, p.v_err, "%.4f") +
             " | " + pm(p.ratio, p.ratio_err) + " | " + pm(p.slope, p.slope_err) + " | " + fmt("%.3g", p.below[0]) +
             " | " + fmt("%.3g", p.below[1]) + " | " + fmt("%.3g", p.below[2]) + " | " + fmt("%.3g", p.below[3]) +
             " | " + fmt("%.0f", p.zero) + " | " + pm(p.s_max, p.s_max_err, "%.2f") + " | " +
             std::to_string(p.stationary) + " of " + std::to_string(p.runs) + " |\n";
    r += "\nv_f in sqrt(g d); the ratio is P(I_peak)/P(I_min); the small-I exponent a is that of P(I) ~ I^a over "
         "I/<I> in [1e-3, 3e-2] (1: P vanishes linearly, no plateau; 0: a plateau); \"below X\" is the fraction of "
         "disk-disk impulses below X <I>, and zero_impulses the impulses exactly 0, both over every seed's "
         "collisions. v_f, the ratio, the exponent and S_max are the mean over the seeds ± the standard error "
         "between them (sd/sqrt(n)): at v_f ~ 1 the flow switches between a faster state with small clusters and "
         "a slower one with large clusters, each lasting of order 1e7 collisions, which one run's own blocked "
         "error cannot see (docs/statistics.md). The figures pool the seeds' histograms.\n\n";
    std::string unsteady;
    int flagged = 0, runs = 0;
    for (const auto& p : d.pts) {
        flagged += p.runs - p.stationary;
        runs += p.runs;
        if (p.stationary < p.runs)
            unsteady += (unsteady.empty() ? "" : "; ") + label(p) + " (" + std::to_string(p.runs - p.stationary) +
                        " of " + std::to_string(p.runs) + ")";
    }
    r += "Stationarity (each run's first against second measured half, |z| > 3 for v_f, <I>, the ratio or S_max "
         "fails): " +
         (unsteady.empty() ? std::string("every finished run passes.")
                           : std::to_string(flagged) + " of " + std::to_string(runs) + " runs flagged, at " + unsteady +
                                 ". For comparison, over 32 seeds of 2e6 collisions the test flags 2 at 14.5 d and 5 "
                                 "at 9 d (docs/statistics.md); the seed means keep the flagged runs.") +
         "\n\n";
    return r;
}

std::string report_figures(const Study& d) {
    std::string r = "## Figures\n\n";
    r += "(a) P(I/<I>) of disk-disk collisions, log-log, every point: " +
         plot_link("small_a_impulse", "small_a_impulse.png") + "\n\n";
    r += "(b) every collision (impulse_every.csv: disk-disk, wall and sieve reflections, in units of the disk-disk "
         "<I>; dashed) against disk-disk only (solid) at the slowest and the fastest point: " +
         plot_link("small_b_every", "small_b_every.png") + "\n\n";
    r += "(c) the ratio against v_f with the weighted linear fit over the p = 0.4 openings and its extrapolation to "
         "ratio 1: " +
         plot_link("small_c_ratio", "small_c_ratio.png") + "\n\n";
    r += "(d) S · P(S) at the " + std::to_string(d.n_slow) + " slowest points with exp(-S/S_max): " +
         plot_link("small_d_clusters", "small_d_clusters.png") + "\n\n";
    return r;
}

// ---- The paper's statements: its words, then the check (with its threshold) that gives the
// verdict and the numbers behind it.

// The small-I exponent over the p = 0.4 openings: velocities, exponents, errors.
struct ExponentSeries {
    std::vector<double> v, a, e, below_1e9;
};
ExponentSeries exponents(const Study& d) {
    ExponentSeries s;
    for (const Result* p : d.series) {
        s.v.push_back(p->v_f);
        s.a.push_back(p->slope);
        s.e.push_back(p->slope_err);
        s.below_1e9.push_back(p->below[2]);
    }
    return s;
}

// A plateau: the slowest point's exponent within 2 sigma of 0 (sigma floored at 1e-3).
bool plateau_at_slowest(const Study& d) {
    const double a_err = std::max(d.slowest->slope_err, 1e-3);
    return std::isfinite(d.slowest->slope) && std::fabs(d.slowest->slope) <= 2 * a_err;
}

std::string plateau_check(const Study& d) {
    const Result &slowest = *d.slowest, &fastest = *d.fastest;
    const ExponentSeries s = exponents(d);
    const double a_err = std::max(slowest.slope_err, 1e-3);
    const bool plateau = plateau_at_slowest(d);
    const Line trend = weighted_line(s.v, s.a, s.e, 1e-3);
    const bool falls = std::isfinite(trend.slope) && trend.slope > 2 * trend.slope_error;
    return verdict(plateau) + ": at the slowest point (" + label(slowest) + ") the exponent is " +
           pm(slowest.slope, slowest.slope_err) +
           (plateau ? ", consistent with 0 (a plateau) within 2 sigma"
                    : std::fabs(slowest.slope - 1) <= 2 * a_err ? ", consistent with 1 (no plateau) within 2 sigma"
                                                                : ", neither 0 nor 1 within 2 sigma") +
           "; at the fastest (" + label(fastest) + ") " + pm(fastest.slope, fastest.slope_err) +
           ". Over the p = 0.4 openings the exponent changes by " + pm(trend.slope, trend.slope_error) +
           " per unit v_f (weighted line): " +
           (falls ? "it decreases as v_f falls" : "it does not decrease as v_f falls by more than 2 sigma") + ".";
}

// Reproduced: some impulses below 1e-9 <I> at the slowest point, more than at the fastest, and
// a negative rank correlation with v_f.
std::string upturn_check(const Study& d) {
    const Result &slowest = *d.slowest, &fastest = *d.fastest;
    const ExponentSeries s = exponents(d);
    const double rho = rank_correlation(s.v, s.below_1e9);
    const bool positive = slowest.below[2] > 0;
    const bool grows = slowest.below[2] > fastest.below[2] && std::isfinite(rho) && rho < 0;
    return "\"I = 0\" here means I < 1e-9 <I> (a "
           "peak at zero shows as a fraction that stays finite as the threshold falls 1e-3, 1e-6, 1e-9, 1e-12; "
           "impulses exactly 0 are zero_impulses). " +
           verdict(positive && grows) + ": the fraction below 1e-9 <I> is " + fmt("%.3g", slowest.below[2]) +
           " at the slowest point (" + fmt("%.0f", slowest.below[2] * slowest.collisions) + " of " +
           fmt("%.0f", slowest.collisions) + " disk-disk collisions; below 1e-12: " + fmt("%.3g", slowest.below[3]) +
           ", exactly 0: " + fmt("%.0f", slowest.zero) + ") and " + fmt("%.3g", fastest.below[2]) +
           " at the fastest; rank correlation with v_f over the p = 0.4 openings " +
           (std::isfinite(rho) ? fmt("%.2f", rho) : std::string("undefined (the fractions are all equal)")) + " (" +
           (grows ? "grows as v_f falls" : "does not grow as v_f falls") + ").";
}

// Reproduced: the line reaches ratio 1 at a v_f above 0 by more than 2 sigma.
std::string extrapolation_check(const Study& d) {
    const RatioFit& fit = d.fit;
    const bool at_one = fit.ok && std::isfinite(fit.v_at_one) && fit.v_at_one > 2 * fit.v_at_one_error;
    return verdict(at_one) + ": the weighted linear fit over the p = 0.4 openings, ratio = " + fmt("%.3f", fit.intercept) +
           " + " + fmt("%.3f", fit.slope) + " v_f, reaches 1 at v_f = " + pm(fit.v_at_one, fit.v_at_one_error) +
           (at_one ? " (> 0 by more than 2 sigma)." : " (not > 0 by more than 2 sigma).");
}

// (i) again with every collision: the exponents differ when more than 2 combined sigma apart.
std::string every_collision_check(const Study& d) {
    const Result& slowest = *d.slowest;
    const Slope s_all = histogram_slope(slowest.impulse, "all", 1e-3, 3e-2);
    const Slope s_every = histogram_slope(slowest.every, "every", 1e-3, 3e-2);
    const double low_all = fraction_below_centre(slowest.impulse, "all", 1e-3);
    const double low_every = fraction_below_centre(slowest.every, "every", 1e-3);
    const double ev_err = std::max(s_every.error, 1e-3);
    const bool plateau_every = std::isfinite(s_every.a) && std::fabs(s_every.a) <= 2 * ev_err;
    const bool differ = std::fabs(s_every.a - s_all.a) > 2 * std::hypot(s_every.error, s_all.error);
    return "The plateau of (i) with every collision: " + verdict(plateau_every) +
           ". At the slowest point the exponent over [1e-3, 3e-2] <I>, fitted the same way "
           "to both histograms (count-weighted least squares of log P over the bins with counts; dropping empty "
           "bins biases it, alike for both, so it serves this comparison only), is " +
           pm(s_every.a, s_every.error) + " for every collision against " + pm(s_all.a, s_all.error) +
           " for disk-disk only (" + (differ ? "different by more than 2 sigma" : "the same within 2 sigma") +
           "); the fraction of collisions in the bins below 1e-3 <I> is " + fmt("%.3g", low_every) + " against " +
           fmt("%.3g", low_all) + ". Counting every collision " +
           (plateau_every == plateau_at_slowest(d) && !differ ? "does not change" : "changes") + " the answer to (i)" +
           ((low_every > 0) == (low_all > 0) ? "" : " and to (ii)") + ".";
}

// Reproduced: S_max at the slowest point above the fastest's by more than 2 combined sigma, and
// no second hump of S P(S) at the slowest points.
std::string clusters_check(const Study& d) {
    const Result &slowest = *d.slowest, &fastest = *d.fastest;
    std::string smax_words, hump_words;
    bool any_hump = false;
    for (std::size_t k = 0; k < d.n_slow; ++k) {
        const Result& p = d.pts[k];
        const double h = second_hump(p.clusters, p.s_max);
        smax_words += (k ? ", " : "") + pm(p.s_max, p.s_max_err, "%.2f") + " (" + label(p) + ")";
        if (std::isfinite(h)) {
            any_hump = true;
            hump_words += (hump_words.empty() ? "" : ", ") + fmt("S = %.1f", h) + " (" + label(p) + ")";
        }
    }
    const bool smax_grows = slowest.s_max > fastest.s_max + 2 * std::hypot(slowest.s_max_err, fastest.s_max_err);
    return verdict(smax_grows && !any_hump) + ": S_max at the slowest points " + smax_words + ", against " +
           pm(fastest.s_max, fastest.s_max_err, "%.2f") + " at the fastest (" +
           (smax_grows ? "larger by more than 2 sigma" : "not larger by more than 2 sigma") + "). Second hump of "
           "S · P(S) (a local maximum at S > 2 S_max over bins with at least 20 counts): " +
           (any_hump ? "yes, at " + hump_words : std::string("none")) + ".";
}

struct Statement {
    const char *tag, *words;               // "(i)", the paper's statement
    std::string (*check)(const Study& d);  // the verdict and the numbers behind it
};
const Statement kStatements[] = {
    {"(i)", "P(I) develops a plateau at small I as the flow slows.", plateau_check},
    {"(ii)", "A sharp upturn at I = 0 that grows as the flow slows.", upturn_check},
    {"(iii)", "The ratio extrapolates to 1 at a non-zero flow rate.", extrapolation_check},
    {"(iv)", "Counting every collision (walls and sieve included) instead of disk-disk only.", every_collision_check},
    {"(v)", "P(S) ~ exp(-S/S_max)/S with S_max growing as the flow slows toward jamming.", clusters_check},
};

std::string report(const Study& d) {
    std::string r = report_header(d) + report_points(d) + report_figures(d);
    r += "## The paper's statements\n\n";
    for (const Statement& s : kStatements)
        r += std::string("- ") + s.tag + " *" + s.words + "* " + s.check(d) + "\n";
    r += "\nFiles: ";
    for (const Figure& f : kFigures) r += std::string("`") + f.file + "`, ";
    r += "and one run folder per point and seed (`" + point_name(d.plan.points.front()) + "/" + seed_dir(1) +
         "/`: summary.json, impulse.csv, impulse_every.csv, clusters.csv).\n";
    return r;
}

}  // namespace

const std::vector<std::string>& paper_studies() {
    static const std::vector<std::string> s = {"small-impulses", "choices"};
    return s;
}

int paper_study_command(const std::string& study, const fs::path& out, bool quick, int jobs, bool quiet) {
    if (study == "choices") return paper_choices_command(out, quick, jobs, quiet);
    const auto t_start = std::chrono::steady_clock::now();
    Study d;
    d.plan = study_plan(quick);
    d.quick = quick;
    const std::vector<std::string> sets = {"run.discard=" + std::to_string(d.plan.discard),
                                           "run.discard_replacements=" + format_double(d.plan.discard_replacements),
                                           "analysis.bins=\"log\"", "analysis.bin_count=160", "output.movie=false"};
    PlannedRuns runs;  // point k, seed s at k * seeds + (s - 1)
    for (const auto& p : d.plan.points)
        for (int seed = 1; seed <= d.plan.seeds; ++seed) {
            std::vector<std::string> s = sets;
            s.push_back("run.events=" + std::to_string(p.events));
            s.push_back("hopper.opening=" + format_double(p.opening));
            s.push_back("hopper.sieve_reflect=" + format_double(p.sieve));
            s.push_back("run.seed=" + std::to_string(seed));
            if (!plan_run(runs, s, out / point_name(p) / seed_dir(seed),
                          "opening " + fmt("%g", p.opening) + ", sieve p " + fmt("%g", p.sieve) + ", seed " +
                              std::to_string(seed),
                          "study point " + point_name(p)))
                return 1;
        }
    if (auto err = make_output_dir(out); !err.empty()) {
        std::cerr << "impulse: " << err << "\n";
        return 2;
    }
    // Longest first, so that the pool ends together; finished points are not run again.
    const auto todo = runs_to_do(
        runs, [&](std::size_t a, std::size_t b) { return point_of(d, a).events > point_of(d, b).events; });
    if (!quiet)
        std::cout << "impulse paper --study small-impulses: " << d.plan.points.size() << " points x " << d.plan.seeds
                  << " seeds; " << todo.size() << " runs to do\n";
    run_points(runs.scenes, runs.dirs, runs.labels, todo, jobs, quiet);
    d.jobs = jobs_used(jobs);
    if (int sig = interrupt_signal()) return 128 + sig;
    d.sim_seconds = seconds_since(t_start);
    if (!gather(d, runs)) {
        std::cerr << "impulse: only " << d.pts.size() << " study points finished; nothing to compare\n";
        return 1;
    }
    Figures figures;
    for (const Figure& f : kFigures) figures.emplace_back(f.make(d), out / f.file);
    if (!write_figures(figures)) return 1;
    write_file_atomic(out / "report.md", report(d));
    if (!quiet)
        std::cout << "impulse: wrote " << (out / "report.md").string() << " and " << figures.size() << " figures in "
                  << fmt("%.1f", d.sim_seconds) << " s\n";
    return 0;
}

}  // namespace impulse::cli
