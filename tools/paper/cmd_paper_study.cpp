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
#include <thread>

#include "cli/commands.h"
#include "run/figures.h"
#include "run/interrupt.h"
#include "run/output.h"
#include "run/results_io.h"
#include "run/scene_file.h"
#include "scene_keys.h"
#include "run/simulate.h"
#include "run/sweep.h"

namespace impulse::cli {

namespace {

namespace fs = std::filesystem;

struct StudyPoint {
    double opening = 0, sieve = 0.4;
    std::int64_t events = 0;
};

struct StudyPlan {
    std::vector<StudyPoint> points;
    std::int64_t discard = 0;
    double discard_replacements = 1;
};

// Slow flows (openings <= 6 d) need more than 2e6 collisions for one replacement of the 500
// disks: they get 6e6 (7 d and the slower sieve points 3e6), keeping discard_replacements = 1.
StudyPlan study_plan(bool quick) {
    StudyPlan p;
    if (quick) {
        for (double o : {14.5, 9.0, 7.0}) p.points.push_back({o, 0.4, 200000});
        p.discard = 30000;
        p.discard_replacements = 0;
        return p;
    }
    for (double o : {14.5, 11.0, 9.0, 8.0, 7.0, 6.0, 5.0})
        p.points.push_back({o, 0.4, o <= 6 ? 6000000 : o <= 7 ? 3000000 : 2000000});
    p.points.push_back({9.0, 0.6, 3000000});
    p.points.push_back({9.0, 0.8, 3000000});
    p.discard = 150000;
    p.discard_replacements = 1;
    return p;
}

std::string point_name(const StudyPoint& p) {
    return "hopper.opening=" + format_double(p.opening) + ",hopper.sieve_reflect=" + format_double(p.sieve);
}

struct Result {
    StudyPoint at;
    fs::path dir;
    std::string summary;
    double v_f = 0, v_err = 0, ratio = 0, ratio_err = 0, slope = 0, slope_err = 0, s_max = 0, s_max_err = 0;
    double below[4] = {0, 0, 0, 0};
    double zero = 0, collisions = 0;
    bool stationary = true;
    Columns impulse, every;
};

Result read_result(const fs::path& out, const StudyPoint& at) {
    Result r;
    r.at = at;
    r.dir = out / point_name(at);
    r.summary = slurp(r.dir / "summary.json");
    const std::string& s = r.summary;
    r.v_f = summary_number(s, "flow_velocity");
    r.v_err = summary_number(s, "flow_velocity_error");
    r.ratio = summary_number(s, "ratio_peak_min");
    r.ratio_err = summary_number(s, "ratio_error");
    r.slope = summary_number(s, "small_impulse_slope");
    r.slope_err = summary_number(s, "small_impulse_slope_error");
    r.s_max = summary_number(s, "s_max");
    r.s_max_err = summary_number(s, "s_max_error");
    r.zero = summary_number(s, "zero_impulses");
    r.collisions = summary_number(s, "impulse_collisions");
    const char* names[4] = {"1e-3", "1e-6", "1e-9", "1e-12"};
    for (int k = 0; k < 4; ++k) r.below[k] = summary_nested(s, "impulse_fraction_below", names[k]);
    r.stationary = summary_field(s, "stationary") != "false";
    r.impulse = read_csv(r.dir / "impulse.csv");
    r.every = read_csv(r.dir / "impulse_every.csv");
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
// bins those of the cluster figure (single sizes to 10, then widths 2 to 20, 5 to 50, 10 beyond).
// Returns its S, or NaN when there is none.
double second_hump(const std::vector<std::int64_t>& count, double s_max) {
    std::vector<double> centre, sp, n;
    double total = 0;
    for (std::size_t k = 1; k < count.size(); ++k) total += static_cast<double>(count[k]);
    const auto last = static_cast<std::int64_t>(count.size()) - 1;
    for (std::int64_t a0 = 1; a0 <= last && total > 0;) {
        const std::int64_t w = a0 < 10 ? 1 : a0 < 20 ? 2 : a0 < 50 ? 5 : 10;
        double c = 0, s_sum = 0;
        for (std::int64_t k = a0; k < a0 + w && k <= last; ++k) {
            c += static_cast<double>(count[k]);
            s_sum += static_cast<double>(k * count[k]);
        }
        if (c > 0) {
            centre.push_back(s_sum / c);
            sp.push_back(s_sum / c * c / (total * static_cast<double>(w)));
            n.push_back(c);
        }
        a0 += w;
    }
    for (std::size_t k = 1; k + 1 < sp.size(); ++k)
        if (centre[k] > 2 * s_max && n[k] >= 20 && sp[k] > sp[k - 1] && sp[k] > sp[k + 1]) return centre[k];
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

}  // namespace

const std::vector<std::string>& paper_studies() {
    static const std::vector<std::string> s = {"small-impulses", "choices"};
    return s;
}

int paper_study_command(const std::string& study, const fs::path& out, bool quick, int jobs, bool quiet) {
    if (study == "choices") return paper_choices_command(out, quick, jobs, quiet);
    const auto t_start = std::chrono::steady_clock::now();
    const StudyPlan plan = study_plan(quick);
    const std::vector<std::string> sets = {"run.discard=" + std::to_string(plan.discard),
                                           "run.discard_replacements=" + format_double(plan.discard_replacements),
                                           "analysis.bins=\"log\"", "analysis.bin_count=160", "output.movie=false"};
    std::vector<SceneDef> scenes;
    std::vector<fs::path> dirs;
    std::vector<std::string> labels;
    for (const auto& p : plan.points) {
        SceneSource src;
        src.sets = sets;
        src.sets.push_back("run.events=" + std::to_string(p.events));
        src.sets.push_back("hopper.opening=" + format_double(p.opening));
        src.sets.push_back("hopper.sieve_reflect=" + format_double(p.sieve));
        SceneResult r = load_scene(src);
        if (!r.error.empty()) {
            std::cerr << "impulse: study point " << point_name(p) << ": " << r.error << "\n";
            return 1;
        }
        scenes.push_back(r.scene);
        dirs.push_back(out / point_name(p));
        labels.push_back("opening " + fmt("%g", p.opening) + ", sieve p " + fmt("%g", p.sieve));
    }
    if (auto err = make_output_dir(out); !err.empty()) {
        std::cerr << "impulse: " << err << "\n";
        return 2;
    }
    // Longest first, so that the pool ends together; finished points are not run again.
    std::vector<std::size_t> todo;
    for (std::size_t k = 0; k < scenes.size(); ++k)
        if (!completed(dirs[k])) todo.push_back(k);
    std::stable_sort(todo.begin(), todo.end(),
                     [&](std::size_t a, std::size_t b) { return plan.points[a].events > plan.points[b].events; });
    if (!quiet)
        std::cout << "impulse paper --study small-impulses: " << scenes.size() << " points; " << todo.size()
                  << " to run\n";
    run_points(scenes, dirs, labels, todo, jobs, quiet);
    const int j = jobs > 0 ? jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    if (int sig = interrupt_signal()) return 128 + sig;
    const double sim_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();

    // The points that finished, slowest first; the others are reported with their error.
    std::vector<Result> pts;
    std::string dropped;
    for (std::size_t k = 0; k < plan.points.size(); ++k) {
        if (completed(dirs[k])) {
            pts.push_back(read_result(out, plan.points[k]));
            continue;
        }
        std::string why = summary_field(slurp(dirs[k] / "summary.json"), "error");
        dropped += "- " + labels[k] + " (" + std::to_string(plan.points[k].events) + " collisions): " +
                   (why.empty() ? std::string("did not finish") : why) + "\n";
    }
    if (pts.size() < 2) {
        std::cerr << "impulse: only " << pts.size() << " study points finished; nothing to compare\n";
        return 1;
    }
    std::sort(pts.begin(), pts.end(), [](const Result& a, const Result& b) { return a.v_f < b.v_f; });
    const Result& slowest = pts.front();
    const Result& fastest = pts.back();
    std::vector<const Result*> series;  // the opening series at p = 0.4, slowest first
    for (const auto& p : pts)
        if (p.at.sieve == 0.4) series.push_back(&p);

    // ---- Figures.
    std::vector<std::pair<render::PlotSpec, fs::path>> plots;
    {
        std::vector<ImpulseCurve> curves;
        for (const auto& p : pts) curves.push_back({label(p), p.impulse.at("i"), p.impulse.at("p_all")});
        plots.emplace_back(loglog(impulse_family_plot(curves, "(a) P(I/⟨I⟩), disk-disk collisions, log-log")),
                           out / "small_a_impulse.png");
    }
    {
        std::vector<ImpulseCurve> curves;
        for (const Result* p : {&slowest, &fastest}) {
            curves.push_back({"disk-disk, " + label(*p), p->impulse.at("i"), p->impulse.at("p_all")});
            if (p->every.count("p_every"))
                curves.push_back({"every collision, " + label(*p), p->every.at("i"), p->every.at("p_every")});
        }
        render::PlotSpec b = loglog(
            impulse_family_plot(curves, "(b) P(I/⟨I⟩): disk-disk against every collision (walls, sieve)"));
        for (std::size_t k = 0; k < b.series.size(); ++k) {
            b.series[k].colour = render::series_colour(k < 2 ? 0 : 1);
            b.series[k].dashed = k % 2 == 1;
        }
        plots.emplace_back(b, out / "small_b_every.png");
    }
    std::vector<RatioPoint> rp;
    for (const Result* p : series) rp.push_back({p->v_f, p->v_err, p->ratio, p->ratio_err});
    const RatioFit fit = fit_ratio(rp);
    {
        render::PlotSpec c = ratio_plot(rp, "(c) P(I_peak)/P(I_min) against v_f, fit over the sieve p = 0.4 points");
        if (!c.series.empty()) c.series[0].label = "sieve p = 0.4 (openings)";
        render::Series other;
        other.label = "sieve p = 0.6, 0.8 at 9 d (not fitted)";
        other.line = false;
        other.markers = true;
        other.colour = render::series_colour(2);
        for (const auto& p : pts)
            if (p.at.sieve != 0.4) {
                other.x.push_back(p.v_f);
                other.y.push_back(p.ratio);
                other.y_error.push_back(p.ratio_err);
            }
        if (!other.x.empty()) c.series.push_back(other);
        plots.emplace_back(c, out / "small_c_ratio.png");
    }
    const std::size_t n_slow = std::min<std::size_t>(3, pts.size());
    {
        std::vector<ClusterCurve> cc;
        for (std::size_t k = 0; k < n_slow; ++k)
            cc.push_back({label(pts[k]), cluster_counts(pts[k].dir), pts[k].s_max, pts[k].s_max_err});
        plots.emplace_back(cluster_family_plot(cc, "(d) S · P(S) at the slowest flows"), out / "small_d_clusters.png");
    }
    try {
        write_plots(plots);
    } catch (const std::exception& e) {
        std::cerr << "impulse: figures: " << e.what() << "\n";
        return 1;
    }

    // ---- report.md
    std::string r;
    r += "# The paper's small-impulse statements, tested\n\n";
    r += "Made by `impulse paper --study small-impulses" + std::string(quick ? " --quick" : "") + "`: " +
         std::to_string(plan.points.size()) + " points (" + std::to_string(pts.size()) + " finished), P(I) in " +
         "160 logarithmic bins from 1e-4 <I> (analysis.bins = \"log\"), at least " + std::to_string(plan.discard) +
         " collisions discarded" +
         (plan.discard_replacements > 0
              ? " and until " + fmt("%g", plan.discard_replacements) + " replacement(s) of the disks"
              : std::string(" (no replacement required)")) +
         "; 2e6 collisions per point, 3e6 at 7 d and at sieve p = 0.6 and 0.8, 6e6 at 6 and 5 d (slow flows need "
         "more for one replacement). Simulation and figures took " +
         fmt("%.1f", sim_seconds) + " s of wall time (" + std::to_string(j) + " points at a time).";
    if (quick)
        r += " **Quick run: 2e5 collisions, no replacement discarded, for CI; the numbers are noisy and the "
             "verdicts below are not a result.**";
    r += "\n\n";
    if (!dropped.empty()) r += "Points that did not finish, left out of everything below:\n\n" + dropped + "\n";
    r += "## The points\n\n";
    r += "| opening | sieve p | v_f | ratio | small-I exponent | below 1e-3 | below 1e-6 | below 1e-9 | below 1e-12 | "
         "zero_impulses | s_max | stationary |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& p : pts)
        r += "| " + fmt("%g", p.at.opening) + " | " + fmt("%g", p.at.sieve) + " | " + pm(p.v_f, p.v_err, "%.4f") +
             " | " + pm(p.ratio, p.ratio_err) + " | " + pm(p.slope, p.slope_err) + " | " + fmt("%.3g", p.below[0]) +
             " | " + fmt("%.3g", p.below[1]) + " | " + fmt("%.3g", p.below[2]) + " | " + fmt("%.3g", p.below[3]) +
             " | " + fmt("%.0f", p.zero) + " | " + pm(p.s_max, p.s_max_err, "%.2f") + " | " +
             (p.stationary ? "yes" : "no") + " |\n";
    r += "\nv_f in sqrt(g d); the ratio is P(I_peak)/P(I_min); the small-I exponent a is that of P(I) ~ I^a over "
         "I/<I> in [1e-3, 3e-2] (1: P vanishes linearly, no plateau; 0: a plateau); \"below X\" is the fraction of "
         "disk-disk impulses below X <I>; zero_impulses counts impulses exactly 0. Errors are blocked over each run "
         "(docs/statistics.md).\n\n";
    {
        std::string unsteady;
        for (const auto& p : pts)
            if (!p.stationary) unsteady += (unsteady.empty() ? "" : "; ") + label(p);
        r += "Stationarity (first against second measured half, |z| > 3 for v_f, <I>, the ratio or S_max fails): " +
             (unsteady.empty() ? std::string("every finished point passes.") : "failed at " + unsteady + ".") + "\n\n";
    }
    r += "## Figures\n\n";
    r += "(a) P(I/<I>) of disk-disk collisions, log-log, every point: ![small_a_impulse](small_a_impulse.png)\n\n";
    r += "(b) every collision (impulse_every.csv: disk-disk, wall and sieve reflections, in units of the disk-disk "
         "<I>; dashed) against disk-disk only (solid) at the slowest and the fastest point: "
         "![small_b_every](small_b_every.png)\n\n";
    r += "(c) the ratio against v_f with the weighted linear fit over the p = 0.4 openings and its extrapolation to "
         "ratio 1: ![small_c_ratio](small_c_ratio.png)\n\n";
    r += "(d) S · P(S) at the " + std::to_string(n_slow) + " slowest points with exp(-S/S_max): "
         "![small_d_clusters](small_d_clusters.png)\n\n";

    r += "## The paper's statements\n\n";
    // (i) plateau.
    std::vector<double> sv, sa, se, sf9;
    for (const Result* p : series) {
        sv.push_back(p->v_f);
        sa.push_back(p->slope);
        se.push_back(p->slope_err);
        sf9.push_back(p->below[2]);
    }
    const double a_err = std::max(slowest.slope_err, 1e-3);
    const bool plateau = std::isfinite(slowest.slope) && std::fabs(slowest.slope) <= 2 * a_err;
    const Line trend = weighted_line(sv, sa, se, 1e-3);
    const bool falls = std::isfinite(trend.slope) && trend.slope > 2 * trend.slope_error;
    r += "- (i) *P(I) develops a plateau at small I as the flow slows.* " + verdict(plateau) +
         ": at the slowest point (" + label(slowest) + ") the exponent is " + pm(slowest.slope, slowest.slope_err) +
         (plateau ? ", consistent with 0 (a plateau) within 2 sigma"
                  : std::fabs(slowest.slope - 1) <= 2 * a_err ? ", consistent with 1 (no plateau) within 2 sigma"
                                                              : ", neither 0 nor 1 within 2 sigma") +
         "; at the fastest (" + label(fastest) + ") " + pm(fastest.slope, fastest.slope_err) +
         ". Over the p = 0.4 openings the exponent changes by " + pm(trend.slope, trend.slope_error) +
         " per unit v_f (weighted line): " +
         (falls ? "it decreases as v_f falls" : "it does not decrease as v_f falls by more than 2 sigma") + ".\n";
    // (ii) upturn at I = 0.
    const double rho = rank_correlation(sv, sf9);
    const bool positive = slowest.below[2] > 0;
    const bool grows = slowest.below[2] > fastest.below[2] && std::isfinite(rho) && rho < 0;
    r += "- (ii) *A sharp upturn at I = 0 that grows as the flow slows.* \"I = 0\" here means I < 1e-9 <I> (a "
         "peak at zero shows as a fraction that stays finite as the threshold falls 1e-3, 1e-6, 1e-9, 1e-12; "
         "impulses exactly 0 are zero_impulses). " +
         verdict(positive && grows) + ": the fraction below 1e-9 <I> is " + fmt("%.3g", slowest.below[2]) +
         " at the slowest point (" + fmt("%.0f", slowest.below[2] * slowest.collisions) + " of " +
         fmt("%.0f", slowest.collisions) + " disk-disk collisions; below 1e-12: " + fmt("%.3g", slowest.below[3]) +
         ", exactly 0: " + fmt("%.0f", slowest.zero) + ") and " + fmt("%.3g", fastest.below[2]) +
         " at the fastest; rank correlation with v_f over the p = 0.4 openings " +
         (std::isfinite(rho) ? fmt("%.2f", rho) : std::string("undefined (the fractions are all equal)")) + " (" +
         (grows ? "grows as v_f falls" : "does not grow as v_f falls") + ").\n";
    // (iii) extrapolation of the ratio.
    const bool at_one = fit.ok && std::isfinite(fit.v_at_one) && fit.v_at_one > 2 * fit.v_at_one_error;
    r += "- (iii) *The ratio extrapolates to 1 at a non-zero flow rate.* " + verdict(at_one) +
         ": the weighted linear fit over the p = 0.4 openings, ratio = " + fmt("%.3f", fit.intercept) + " + " +
         fmt("%.3f", fit.slope) + " v_f, reaches 1 at v_f = " + pm(fit.v_at_one, fit.v_at_one_error) +
         (at_one ? " (> 0 by more than 2 sigma)." : " (not > 0 by more than 2 sigma).") + "\n";
    // (iv) every collision instead of disk-disk only.
    const Slope s_all = histogram_slope(slowest.impulse, "all", 1e-3, 3e-2);
    const Slope s_every = histogram_slope(slowest.every, "every", 1e-3, 3e-2);
    const double low_all = fraction_below_centre(slowest.impulse, "all", 1e-3);
    const double low_every = fraction_below_centre(slowest.every, "every", 1e-3);
    const double ev_err = std::max(s_every.error, 1e-3);
    const bool plateau_every = std::isfinite(s_every.a) && std::fabs(s_every.a) <= 2 * ev_err;
    const bool differ = std::fabs(s_every.a - s_all.a) > 2 * std::hypot(s_every.error, s_all.error);
    r += "- (iv) *Counting every collision (walls and sieve included) instead of disk-disk only.* The plateau of "
         "(i) with every collision: " +
         verdict(plateau_every) + ". At the slowest point the exponent over [1e-3, 3e-2] <I>, fitted the same way "
         "to both histograms (count-weighted least squares of log P over the bins with counts; dropping empty "
         "bins biases it, alike for both, so it serves this comparison only), is " +
         pm(s_every.a, s_every.error) + " for every collision against " + pm(s_all.a, s_all.error) +
         " for disk-disk only (" + (differ ? "different by more than 2 sigma" : "the same within 2 sigma") +
         "); the fraction of collisions in the bins below 1e-3 <I> is " + fmt("%.3g", low_every) + " against " +
         fmt("%.3g", low_all) + ". Counting every collision " +
         (plateau_every == plateau && !differ ? "does not change" : "changes") + " the answer to (i)" +
         ((low_every > 0) == (low_all > 0) ? "" : " and to (ii)") + ".\n";
    // (v) clusters near jamming.
    std::string smax_words, hump_words;
    bool any_hump = false;
    for (std::size_t k = 0; k < n_slow; ++k) {
        const double h = second_hump(cluster_counts(pts[k].dir), pts[k].s_max);
        smax_words += (k ? ", " : "") + pm(pts[k].s_max, pts[k].s_max_err, "%.2f") + " (" + label(pts[k]) + ")";
        if (std::isfinite(h)) {
            any_hump = true;
            hump_words += (hump_words.empty() ? "" : ", ") + fmt("S = %.1f", h) + " (" + label(pts[k]) + ")";
        }
    }
    const bool smax_grows =
        slowest.s_max > fastest.s_max + 2 * std::hypot(slowest.s_max_err, fastest.s_max_err);
    r += "- (v) *P(S) ~ exp(-S/S_max)/S with S_max growing as the flow slows toward jamming.* " +
         verdict(smax_grows && !any_hump) + ": S_max at the slowest points " + smax_words + ", against " +
         pm(fastest.s_max, fastest.s_max_err, "%.2f") + " at the fastest (" +
         (smax_grows ? "larger by more than 2 sigma" : "not larger by more than 2 sigma") + "). Second hump of "
         "S · P(S) (a local maximum at S > 2 S_max over bins with at least 20 counts): " +
         (any_hump ? "yes, at " + hump_words : std::string("none")) + ".\n";
    r += "\nFiles: `small_a_impulse.png`, `small_b_every.png`, `small_c_ratio.png`, `small_d_clusters.png`, and one "
         "run folder per point (`" + point_name(plan.points.front()) +
         "/`: summary.json, impulse.csv, impulse_every.csv, clusters.csv).\n";
    write_file_atomic(out / "report.md", r);
    if (!quiet)
        std::cout << "impulse: wrote " << (out / "report.md").string() << " and " << plots.size() << " figures in "
                  << fmt("%.1f", sim_seconds) << " s\n";
    return 0;
}

}  // namespace impulse::cli
