// impulse paper [--out DIR] [--quick] [--jobs J] [--quiet]
// (impulse paper --study NAME ...: cmd_paper_study.cpp.)
// Every figure of the paper from one command: a flow-velocity sweep over hopper openings
// (2e6 events each, 1.5e5 discarded, as in the paper; --quick: 2e5 and 3e4, fewer points, for
// CI), then Fig. 1 (P(I) for every flow velocity; insets: the ratio against v_f with its
// extrapolation, and the small-I region on a logarithmic I axis),
// Fig. 2a/b (snapshots with frequent disks coloured at the two velocities nearest the paper's
// 2.03 and 0.96, and their movies), Fig. 2c/d (P(I) of all, frequent and rare collisions there),
// Fig. 3a (S P(S) for three flow rates with the fitted S_max), Fig. 3b (the model's P(I) for
// increasing S_max with the middle point's measured P(v), over it the model at that point's own
// S_max and its simulated P(I); inset ratio against 1/S_max with the simulated points), and
// report.md with the numbers behind each figure (the model at each point's own S_max and
// measured P(v)) and a comparison with the paper's statements.
// The point folders are ordinary `run` folders and the sweep is resumable like `sweep`'s.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>

#include "analysis/model.h"
#include "cli/commands.h"
#include "paper/paper_points.h"
#include "run/figures.h"
#include "run/interrupt.h"
#include "run/output.h"
#include "run/sweep.h"
#include "scene_keys.h"

namespace impulse::cli {

namespace {

// The model variant the report and Fig. 3b use: the paper's own P(I, v, S), a flat bar between
// (1 - eps)^S v and (1 - eps) v ("for two particles ... a bar of height 1 with limits at
// (1 - eps)^2 v and (1 - eps) v", its Fig. 4b). The discrete comb (B) is reported beside it.
constexpr ModelVariant kPaperVariant = ModelVariant::C;
// Fig. 3b's and model_ratio.csv's S_max.
const std::vector<double> kModelSmax = {2, 5, 10, 20, 50, 100};

namespace fs = std::filesystem;

// ---- The points.

struct PaperPlan {
    std::vector<double> openings;
    double fast = 0, slow = 0;     // Fig. 2a (v_f near 2.03) and 2b (near 0.96)
    std::vector<double> clusters;  // Fig. 3a: three flow rates
    std::int64_t events = 0, discard = 0;
    double discard_replacements = 1;  // --quick measures before the disks are replaced
};

// Openings from `impulse sweep --vary hopper.opening=8,10,12,14,16` (README): v_f = 0.83, 1.19,
// 1.56, 1.95, 2.40; 9 gives 1.00 and 14.5 gives 2.08 (the shipped slow- and fast-flow scenes).
PaperPlan plan_for(bool quick) {
    PaperPlan p;
    if (quick) {
        p.openings = {9, 11.5, 14.5};
        p.events = 200000;
        p.discard = 30000;
        p.discard_replacements = 0;
    } else {
        p.openings = {8.5, 9, 10, 11, 12, 13, 14, 14.5, 15};
        p.events = 2000000;
        p.discard = 150000;
    }
    p.fast = 14.5;
    p.slow = 9;
    p.clusters = quick ? std::vector<double>{9, 11.5, 14.5} : std::vector<double>{9, 12, 14.5};
    return p;
}

std::string point_name(double opening) { return "hopper.opening=" + format_double(opening); }

// The --set list every point shares.
std::vector<std::string> common_sets(const PaperPlan& plan) {
    return {"run.events=" + std::to_string(plan.events), "run.discard=" + std::to_string(plan.discard),
            "run.discard_replacements=" + format_double(plan.discard_replacements), "output.movie=false"};
}

// One scene per opening; the two Fig. 2 points keep their movie and a PNG every 500 snapshots
// (the last one is the figure).
bool plan_points(const PaperPlan& plan, bool quick, const fs::path& out, PlannedRuns& runs) {
    for (double o : plan.openings) {
        std::vector<std::string> sets = common_sets(plan);
        sets.push_back("hopper.opening=" + format_double(o));
        if (o == plan.fast || o == plan.slow) {
            // The default encoder settings (superfast, crf 25: 3.8 Mbit/s, bench render), as a
            // user's run of the same scene makes them.
            sets.push_back("output.movie=true");
            sets.push_back("output.frames=true");
            sets.push_back("output.frame_every=" + std::string(quick ? "50" : "500"));
        }
        if (!plan_run(runs, sets, out / point_name(o), "opening " + format_double(o), "paper point " + fmt("%g", o)))
            return false;
    }
    return true;
}

struct PointResult : PointRun {
    double opening = 0, mean_i = 0, freq = 0, aspect = 0, eps = 0, ratio_freq = 0, ratio_rare = 0;
    // The model's P(v) for this point: its measured approach speeds (velocity.csv), or when that
    // cannot be read its summary's parametric fit, or failing that the illustrative default.
    SpeedDensity pv;
    std::string pv_words;  // which, in words
    bool pv_measured = false;
    SpeedDistribution fit;  // the summary's parametric fit (the default P(v) when absent)
    bool fit_ok = false;
};

void read_point_speeds(PointResult& r) {
    r.fit.v0 = summary_nested(r.summary, "speed_fit", "v0");
    r.fit.s = summary_nested(r.summary, "speed_fit", "s");
    r.fit.v_star = summary_nested(r.summary, "speed_fit", "v_star");
    r.fit_ok = r.fit.s > 0 && r.fit.v_star > r.fit.v0 && r.fit.v0 >= 0;
    if (!r.fit_ok) r.fit = SpeedDistribution{};
    ApproachSpeeds a;
    std::string err = read_approach_speeds(r.dir, a);
    if (err.empty()) {
        try {
            r.pv = TabulatedSpeed::from_histogram(a.v, a.count);
            r.pv_measured = true;
            r.pv_words = a.describe();
            return;
        } catch (const std::invalid_argument& e) {
            err = e.what();
        }
    }
    r.pv = r.fit;
    r.pv_words = std::string(r.fit_ok ? "the parametric fit in summary.json" : "the illustrative default P(v)") +
                 " (velocity.csv unusable: " + err + ")";
}

PointResult read_point(const fs::path& out, double opening) {
    PointResult r;
    static_cast<PointRun&>(r) = read_point_run(out / point_name(opening));
    r.opening = opening;
    const std::string& s = r.summary;
    r.mean_i = summary_number(s, "mean_impulse");
    r.freq = summary_number(s, "frequent_fraction");
    r.aspect = summary_number(s, "cluster_aspect");
    r.eps = summary_number(s, "events_per_second");
    r.ratio_freq = summary_number(s, "ratio_peak_min_frequent");
    r.ratio_rare = summary_number(s, "ratio_peak_min_rare");
    read_point_speeds(r);
    return r;
}

// ---- What the figures and the report are made of.

// The model at one point's own S_max and P(v) (NaN where it has no ratio or the point no S_max).
struct ModelAt {
    double paper = std::nan(""), fit = std::nan(""), comb = std::nan("");
    double lo = std::nan(""), hi = std::nan("");  // at S_max + and - its error
};

ModelAt model_at(const PointResult& p, double mu, double i_min) {
    ModelAt m;
    if (!(p.s_max > 0)) return m;
    auto ratio = [&](const SpeedDensity& pv, double s_max, ModelVariant v, double& to) {
        if (auto x = ImpulseModel(pv, mu, s_max, v).ratio(i_min, true)) to = *x;
    };
    ratio(p.pv, p.s_max, ModelVariant::B, m.comb);
    ratio(p.pv, p.s_max, kPaperVariant, m.paper);
    ratio(p.fit, p.s_max, kPaperVariant, m.fit);
    // The model's ratio falls as S_max grows: S_max + its error gives the low end.
    ratio(p.pv, p.s_max + p.s_max_err, kPaperVariant, m.lo);
    ratio(p.pv, std::max(0.05, p.s_max - p.s_max_err), kPaperVariant, m.hi);
    return m;
}

// The model's P(i) on 241 points over (0, 6].
ImpulseCurve model_curve(const ImpulseModel& m, const std::string& label) {
    ImpulseCurve c{label, {}, {}};
    for (int k = 0; k <= 240; ++k) {
        const double i = 0.005 + 6.0 * k / 240.0;
        c.i.push_back(i);
        c.p.push_back(m.density(i));
    }
    return c;
}

struct Paper {
    PaperPlan plan;
    bool quick = false;
    fs::path out;
    std::vector<PointResult> pts;  // by flow velocity
    const PointResult *fast = nullptr, *slow = nullptr, *mid = nullptr;  // Fig. 2a, 2b; Fig. 3b's P(v)
    double i_min = 0, mu = 0, sieve = 0;
    std::uint64_t seed = 0;
    std::vector<RatioPoint> rp;
    RatioFit fit;
    int tail_bins = 0, small_bins = 0;
    double tail = 0, small = 0;  // spread of log10 P(I) in the tail and at small I
    // The model with the middle point's P(v) at kModelSmax: curves and ratios.
    std::vector<ImpulseCurve> sweep_curves;
    std::vector<std::optional<double>> sweep_ratio;
    std::vector<ModelAt> model;  // at each point
    std::string fast_frame, slow_frame;
    double sim_seconds = 0;
    int jobs = 0;
};

// log10 P spread (max - min over curves, mean over bins where every curve is positive) for
// I/<I> in [lo, hi]: how far apart the scaled distributions lie there.
double spread(const std::vector<PointResult>& pts, double lo, double hi, int* bins_used) {
    if (pts.empty()) return std::nan("");
    const auto& i0 = pts[0].impulse.at("i");
    double sum = 0;
    int n = 0;
    for (std::size_t k = 0; k < i0.size(); ++k) {
        if (i0[k] < lo || i0[k] > hi) continue;
        double a = INFINITY, b = -INFINITY;
        bool ok = true;
        for (const auto& p : pts) {
            const auto& pa = p.impulse.at("p_all");
            if (k >= pa.size() || !(pa[k] > 0)) {
                ok = false;
                break;
            }
            a = std::min(a, std::log10(pa[k]));
            b = std::max(b, std::log10(pa[k]));
        }
        if (!ok) continue;
        sum += b - a;
        ++n;
    }
    if (bins_used) *bins_used = n;
    return n > 0 ? sum / n : std::nan("");
}

// The point at `opening` (the first point when none is).
const PointResult& at_opening(const std::vector<PointResult>& pts, double opening) {
    for (const auto& p : pts)
        if (p.opening == opening) return p;
    return pts.front();
}

// Reads the finished points and computes every number the figures and the report show.
// (Filled in place: the figures point into d.pts.)
void gather(Paper& d, const PaperPlan& plan, bool quick, const fs::path& out, const SceneDef& scene) {
    d.plan = plan;
    d.quick = quick;
    d.out = out;
    for (double o : plan.openings) d.pts.push_back(read_point(out, o));
    std::sort(d.pts.begin(), d.pts.end(), [](const PointResult& a, const PointResult& b) { return a.v_f < b.v_f; });
    d.fast = &at_opening(d.pts, plan.fast);
    d.slow = &at_opening(d.pts, plan.slow);
    d.mid = &d.pts[d.pts.size() / 2];
    d.i_min = scene.analysis.i_min;
    d.mu = scene.physics.restitution;
    d.sieve = scene.hopper.sieve_reflect;
    d.seed = scene.run.seed;
    for (const auto& p : d.pts) d.rp.push_back({p.v_f, p.v_err, p.ratio, p.ratio_err});
    d.fit = fit_ratio(d.rp);
    d.tail = spread(d.pts, 1.5, 4.0, &d.tail_bins);
    d.small = spread(d.pts, 0.0, 0.1, &d.small_bins);
    for (double s : kModelSmax) {
        const ImpulseModel m(d.mid->pv, d.mu, s, kPaperVariant);
        d.sweep_curves.push_back(model_curve(m, "S_max = " + format_double(s).substr(0, format_double(s).find('.'))));
        d.sweep_ratio.push_back(m.ratio(d.i_min, true));
    }
    for (const auto& p : d.pts) d.model.push_back(model_at(p, d.mu, d.i_min));
}

// ---- The figures, one declaration each.

// An inset in the bottom left corner, where P(I) < 0.01 holds no data at small I; the legend
// top right.
void place_inset(render::PlotSpec& f, std::shared_ptr<render::PlotSpec> inset) {
    f.insets.push_back({std::move(inset), 0.03f, 0.5f, 0.52f, 0.97f});
    f.legend = render::Corner::TopRight;
}

render::PlotSpec fig1(const Paper& d) {
    std::vector<ImpulseCurve> curves;
    for (const auto& p : d.pts) curves.push_back({"v_f = " + fmt("%.2f", p.v_f), p.impulse.at("i"), p.impulse.at("p_all")});
    render::PlotSpec f = impulse_family_plot(curves, "Fig. 1: P(I) scaled by ⟨I⟩, flow velocities in √(gd)");
    auto inset = std::make_shared<render::PlotSpec>(ratio_plot(d.rp, ""));
    for (auto& s : inset->series) s.label.clear();
    inset->x.title = "v_f";
    inset->y.title = "ratio";
    place_inset(f, inset);
    // The small-I region, where the ratio's P(I_min) is read, on a logarithmic I axis: bottom
    // right, beside the ratio and under the tail. In the full paper (2e6 collisions a point)
    // the tail reaches 1e-5 and stays above ~2e-3 up to 6 <I>, so both insets sit in empty
    // space; top middle hid the curves between 2.3 and 3 <I>. --quick's shorter runs end their
    // tail around 1e-2 and cross it: a CI check, not a figure to read.
    if (auto view = small_impulse_view(f.series, d.i_min)) f.insets.push_back({view, 0.585f, 0.60f, 0.975f, 0.965f});
    return f;
}

// P(I) of all, frequent and rare collisions at one point, from its impulse.csv.
render::PlotSpec point_figure(const Paper& d, const PointResult& p, const char* tag) {
    MeasureResults m;
    auto fill = [&](Histogram& h, const char* col) {
        h.centre = p.impulse.at("i");
        h.density = p.impulse.at(col);
    };
    fill(m.p_all, "p_all");
    fill(m.p_frequent, "p_frequent");
    fill(m.p_rare, "p_rare");
    if (p.impulse.count("p_mixed")) fill(m.p_mixed, "p_mixed");  // the title's "mixed"
    m.mean_impulse = p.mean_i;
    m.ratio.value = p.ratio;
    m.ratio.error = p.ratio_err;
    return impulse_plot(m, d.i_min,
                        std::string(tag) + ": P(I), v_f = " + fmt("%.2f", p.v_f) + " (frequent + rare + mixed = all)");
}

render::PlotSpec fig3a(const Paper& d) {
    std::vector<ClusterCurve> cc;
    for (double o : d.plan.clusters) {
        const PointResult& p = at_opening(d.pts, o);
        cc.push_back({"v_f = " + fmt("%.2f", p.v_f), cluster_counts(p.dir), p.s_max, p.s_max_err});
    }
    return cluster_family_plot(cc, "Fig. 3a: clusters of frequent colliders");
}

// Fig. 3b's inset: the model's ratio against 1/S_max, with the simulated points at their
// measured S_max.
std::shared_ptr<render::PlotSpec> fig3b_inset(const Paper& d) {
    render::Series model, sim;
    model.label = "model";
    model.markers = true;
    sim.label = "simulation";
    sim.line = false;
    sim.markers = true;
    sim.colour = render::series_colour(1);
    for (std::size_t k = 0; k < kModelSmax.size(); ++k)
        if (d.sweep_ratio[k]) {
            model.x.push_back(1 / kModelSmax[k]);
            model.y.push_back(*d.sweep_ratio[k]);
        }
    for (const auto& p : d.pts)
        if (p.s_max > 0 && std::isfinite(p.ratio)) {
            sim.x.push_back(1 / p.s_max);
            sim.y.push_back(p.ratio);
            sim.y_error.push_back(p.ratio_err);
        }
    auto inset = std::make_shared<render::PlotSpec>();
    inset->x.title = "1 / S_max";
    inset->y.title = "ratio";
    inset->y.log = true;
    inset->series = {model, sim};
    inset->legend = render::Corner::TopRight;
    return inset;
}

// Fig. 3b: the model (variant C) with the middle point's measured P(v), for increasing S_max;
// over it the model at that point's own S_max (dashed) and its simulated P(I) (markers).
render::PlotSpec fig3b(const Paper& d) {
    const PointResult& mid = *d.mid;
    render::PlotSpec f = impulse_family_plot(
        d.sweep_curves, "Fig. 3b: the model's P(I) for increasing S_max, P(v) measured at v_f = " + fmt("%.2f", mid.v_f));
    if (mid.s_max > 0) {
        const ImpulseCurve own = model_curve(ImpulseModel(mid.pv, d.mu, mid.s_max, kPaperVariant), "");
        render::Series s = impulse_series(own);
        s.label = "model at S_max = " + fmt("%.1f", mid.s_max) + " (v_f = " + fmt("%.2f", mid.v_f) + ")";
        s.colour = {0, 0, 0, 255};
        s.dashed = true;
        s.width = 2.5f;
        f.series.push_back(s);
    }
    if (mid.impulse.count("i") && mid.impulse.count("p_all")) {
        const auto& i = mid.impulse.at("i");
        const auto& p = mid.impulse.at("p_all");
        const bool errs = mid.impulse.count("err_all") && mid.impulse.at("err_all").size() == p.size();
        render::Series s;
        s.label = "simulation, v_f = " + fmt("%.2f", mid.v_f);
        s.colour = {90, 90, 90, 255};
        s.line = false;
        s.markers = true;
        // Every bin below I = 0.1 <I> (where I_min lies), every third above.
        for (std::size_t k = 0; k < i.size() && k < p.size(); ++k) {
            if (i[k] > 6 || !(p[k] > 0) || (i[k] > 0.1 && k % 3 != 0)) continue;
            s.x.push_back(i[k]);
            s.y.push_back(p[k]);
            if (errs) s.y_error.push_back(mid.impulse.at("err_all")[k]);
        }
        f.series.push_back(s);
    }
    place_inset(f, fig3b_inset(d));
    return f;
}

struct Figure {
    const char* file;
    render::PlotSpec (*make)(const Paper&);
};
const Figure kFigures[] = {
    {"fig1_impulse.png", fig1},
    {"fig1_ratio.png",
     [](const Paper& d) { return ratio_plot(d.rp, "Fig. 1 inset: P(I_peak)/P(I_min) against flow velocity"); }},
    {"fig2c_impulse.png", [](const Paper& d) { return point_figure(d, *d.fast, "Fig. 2c"); }},
    {"fig2d_impulse.png", [](const Paper& d) { return point_figure(d, *d.slow, "Fig. 2d"); }},
    {"fig3a_clusters.png", fig3a},
    {"fig3b_model.png", fig3b},
};

// The newest PNG frame a point wrote (frames are kept every `frame_every` snapshots).
fs::path last_frame(const fs::path& dir) {
    fs::path best;
    std::error_code ec;
    for (const auto& f : fs::directory_iterator(dir / "frames", ec))
        if (f.path().extension() == ".png" && f.path().filename() > best.filename()) best = f.path();
    return best;
}

// Fig. 2a/b: the last kept frame of a movie point, copied; returns where it came from.
std::string copy_frame(const Paper& d, const PointResult& p, const char* name) {
    const fs::path f = last_frame(p.dir);
    if (f.empty()) return std::string("(no frame)");
    fs::copy_file(f, d.out / name, fs::copy_options::overwrite_existing);
    return (fs::path(point_name(p.opening)) / "frames" / f.filename()).string();
}

// ---- The tables beside the figures.

std::string fmt_or_empty(double x) { return std::isfinite(x) ? format_double(x) : ""; }

std::string model_ratio_csv(const Paper& d) {
    std::string csv = "s_max,inv_s_max,model_ratio\n";
    for (std::size_t k = 0; k < kModelSmax.size(); ++k) {
        const double s = kModelSmax[k];
        csv += format_double(s) + "," + format_double(1 / s) + "," +
               (d.sweep_ratio[k] ? format_double(*d.sweep_ratio[k]) : "") + "\n";
    }
    return csv;
}

// Model against simulation at each point's S_max and measured P(v); the parametric fit's
// prediction beside it, for comparison.
std::string model_vs_simulation_csv(const Paper& d) {
    std::string csv =
        "hopper.opening,flow_velocity,s_max,ratio_simulated,ratio_error,ratio_model,ratio_model_fit,ratio_model_comb,p_v\n";
    for (std::size_t k = 0; k < d.pts.size(); ++k) {
        const PointResult& p = d.pts[k];
        const ModelAt& m = d.model[k];
        csv += format_double(p.opening) + "," + format_double(p.v_f) + "," + format_double(p.s_max) + "," +
               format_double(p.ratio) + "," + format_double(p.ratio_err) + "," + fmt_or_empty(m.paper) + "," +
               fmt_or_empty(m.fit) + "," + fmt_or_empty(m.comb) + "," +
               (p.pv_measured ? "measured" : p.fit_ok ? "fit" : "default") + "\n";
    }
    return csv;
}

// ---- report.md, section by section.

std::string report_header(const Paper& d) {
    const PaperPlan& plan = d.plan;
    std::string r = "# impulse paper: the figures of Ferguson, Fisher & Chakraborty (EPL 66, 277, 2004)\n\n";
    r += "Made by `impulse paper" + std::string(d.quick ? " --quick" : "") + "`: " + std::to_string(d.pts.size()) +
         " hopper openings, " + std::to_string(plan.events) + " events each (at least " + std::to_string(plan.discard) +
         " discarded" + (plan.discard_replacements > 0 ? ", and until " + fmt("%g", plan.discard_replacements) + " replacement(s) of the disks" : std::string()) +
         "), mu = " + fmt("%.3g", d.mu) + ", sieve p = " + fmt("%.3g", d.sieve) + ", seed " + std::to_string(d.seed) +
         ". Simulation and rendering took " + fmt("%.1f", d.sim_seconds) + " s of wall time (" +
         std::to_string(d.jobs) + " points at a time).";
    if (d.quick) r += " **Quick run: short runs, for CI; the numbers are noisy and the comparison below is not a result.**";
    r += "\n\nEvery point is an ordinary run folder (`" + point_name(plan.openings[0]) +
         "/` ...: summary.json, impulse.csv, clusters.csv, plots); `sweep.csv` has one row per point.\n\n";
    return r;
}

std::string report_points(const Paper& d) {
    std::string r = "## The points (sweep.csv)\n\n";
    r += "| hopper.opening | flow_velocity | flow_velocity_error | mean_impulse | ratio_peak_min | ratio_error | s_max | "
         "s_max_error | frequent_fraction | cluster_aspect | events_per_second |\n|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& p : d.pts)
        r += "| " + format_double(p.opening) + " | " + fmt("%.4f", p.v_f) + " | " + fmt("%.4f", p.v_err) + " | " +
             fmt("%.5f", p.mean_i) + " | " + fmt("%.3f", p.ratio) + " | " + fmt("%.3f", p.ratio_err) + " | " +
             fmt("%.3f", p.s_max) + " | " + fmt("%.3f", p.s_max_err) + " | " + fmt("%.4f", p.freq) + " | " +
             fmt("%.3f", p.aspect) + " | " + fmt("%.0f", p.eps) + " |\n";
    r += "\nFlow velocity v_f in sqrt(g d) (d = 1: the paper's units; its 2.03 and 0.96 are 35.6 and 16.9 cm/s), "
         "impulses in m sqrt(g d), errors blocked over each run (docs/statistics.md says how, and where "
         "they are too small: v_f and S_max at slow flow).\n\n";
    std::string unsteady;
    for (const auto& p : d.pts)
        if (!p.stationary) unsteady += (unsteady.empty() ? "" : ", ") + fmt("%g d", p.opening);
    r += "Stationarity (each run's first against second measured half, |z| > 3 for v_f, <I>, the ratio or "
         "S_max fails): " +
         (unsteady.empty() ? std::string("every point passes.")
                           : "not passed at " + unsteady + " (see `stationarity` in its summary.json).") +
         "\n\n";
    return r;
}

std::string report_fig1_fig2(const Paper& d) {
    std::string r = "## Fig. 1: P(I) collapses at large I and fills up at small I\n\n";
    r += plot_link("Fig. 1", "fig1_impulse.png") + "\n\n" + plot_link("Fig. 1 inset", "fig1_ratio.png") + "\n\n";
    r += "Spread of log10 P(I) between the flow velocities (max - min, mean over bins): " + fmt("%.3f", d.tail) +
         " for I/<I> in [1.5, 4] (" + std::to_string(d.tail_bins) + " bins), " + fmt("%.3f", d.small) +
         " for I/<I> in [0, 0.1] (" + std::to_string(d.small_bins) + " bins).\n\n";
    r += "Weighted linear fit of the ratio against v_f: ratio = " + fmt("%.2f", d.fit.intercept) + " + " +
         fmt("%.2f", d.fit.slope) + " v_f; it reaches 1 at v_f = " + fmt("%.2f", d.fit.v_at_one) + " +- " +
         fmt("%.2f", d.fit.v_at_one_error) + ".\n\n";
    r += "## Fig. 2: frequently colliding disks at two flow velocities\n\n";
    r += "| | v_f | opening | snapshot | movie | ratio all | ratio frequent | ratio rare | frequent fraction |\n"
         "|---|---|---|---|---|---|---|---|---|\n";
    auto ratio_or_dash = [&](double x) { return x > 0 ? fmt("%.2f", x) : std::string("- (no peak)"); };
    auto row = [&](const char* tag, const PointResult& p, const std::string& frame) {
        return std::string("| ") + tag + " | " + fmt("%.2f", p.v_f) + " | " + format_double(p.opening) + " | `" +
               frame + "` | `" + point_name(p.opening) + "/movie.mp4` | " + fmt("%.2f", p.ratio) + " | " +
               ratio_or_dash(p.ratio_freq) + " | " + ratio_or_dash(p.ratio_rare) + " | " + fmt("%.4f", p.freq) + " |\n";
    };
    r += row("2a (fast)", *d.fast, d.fast_frame) + row("2b (slow)", *d.slow, d.slow_frame);
    r += "\n![Fig. 2a](fig2a_snapshot.png) ![Fig. 2b](fig2b_snapshot.png)\n\n";
    r += plot_link("Fig. 2c", "fig2c_impulse.png") + "\n\n" + plot_link("Fig. 2d", "fig2d_impulse.png") + "\n\n";
    return r;
}

std::string report_fig3(const Paper& d) {
    const PointResult& mid = *d.mid;
    std::string r = "## Fig. 3: cluster sizes, and the model\n\n" + plot_link("Fig. 3a", "fig3a_clusters.png") +
                    "\n\n" + plot_link("Fig. 3b", "fig3b_model.png") + "\n\n";
    r += "Model (variant C: P(I | v, S) the paper's flat bar on [q^S v, q v]; `impulse model` prints the discrete "
         "comb variants A and B beside it) with P(v) from the point at v_f = " + fmt("%.2f", mid.v_f) + ": " + mid.pv_words +
         (mid.pv_measured ? ", piecewise linear through the bin centres and vanishing linearly at v = 0, as "
                            "approach speeds of collisions do (a pair collides at a rate growing with its "
                            "approach speed)"
                          : "") +
         " (model_ratio.csv). Dashed in the figure: the model at that point's own S_max = " +
         fmt("%.2f", mid.s_max) + "; markers: its simulated P(I).\n\n";
    r += "| S_max | 1/S_max | model ratio |\n|---|---|---|\n";
    for (std::size_t k = 0; k < kModelSmax.size(); ++k)
        r += "| " + fmt("%g", kModelSmax[k]) + " | " + fmt("%.4f", 1 / kModelSmax[k]) + " | " +
             fmt("%.2f", d.sweep_ratio[k] ? *d.sweep_ratio[k] : std::nan("")) + " |\n";
    r += "\nModel at each point's own S_max and measured P(v), against the simulation (model_vs_simulation.csv; "
         "the last column uses the parametric fit of summary.json's speed_fit instead, a Gaussian core and "
         "exponential tail that stays finite at v = 0, for comparison; and variant B, the discrete comb of "
         "impulses q^k v with P(I | v, S) normalised, at the same S_max and P(v)):\n\n";
    r += "| v_f | S_max | simulated ratio | model ratio | model at S_max -+ its error | model, fitted P(v) | model, comb (B) |\n"
         "|---|---|---|---|---|---|---|\n";
    for (std::size_t k = 0; k < d.pts.size(); ++k) {
        const PointResult& p = d.pts[k];
        const ModelAt& m = d.model[k];
        r += "| " + fmt("%.2f", p.v_f) + " | " + fmt("%.2f", p.s_max) + " +- " + fmt("%.2f", p.s_max_err) + " | " +
             fmt("%.2f", p.ratio) + " +- " + fmt("%.2f", p.ratio_err) + " | " + fmt("%.2f", m.paper) + " | " +
             fmt("%.2f", m.hi) + " .. " + fmt("%.2f", m.lo) + " | " + fmt("%.2f", m.fit) + " | " + fmt("%.2f", m.comb) +
             " |\n";
    }
    for (const auto& p : d.pts)
        if (!p.pv_measured) r += "\nAt v_f = " + fmt("%.2f", p.v_f) + " the model used " + p.pv_words + ".\n";
    return r;
}

// ---- The paper's statements, each decided by the numbers above: its words, then the check
// (with its threshold) that gives the verdict and the numbers behind it.

std::string collapse_check(const Paper& d) {
    return std::string(d.tail < d.small ? "**Yes**" : "**No**") + ": the curves lie " + fmt("%.3f", d.tail) +
           " decades apart in the tail against " + fmt("%.3f", d.small) + " at small I.";
}

std::string filling_check(const Paper& d) {
    const RatioFit& fit = d.fit;
    std::string r = std::string(fit.ok && fit.slope > 0 ? "**Yes**" : "**No**") + ": slope " + fmt("%.2f", fit.slope) +
                    " per unit v_f.";
    if (fit.ok && std::isfinite(fit.v_at_one))
        r += fit.v_at_one > 0 ? " Extrapolated, the ratio reaches 1 at v_f = " + fmt("%.2f", fit.v_at_one) +
                                    " > 0, as the paper says."
                              : " But the straight line reaches ratio 1 only at v_f = " + fmt("%.2f", fit.v_at_one) +
                                    " < 0: **unlike the paper**, these points do not extrapolate to ratio 1 at a "
                                    "non-zero flow rate (the ratios here are larger than the paper's and change "
                                    "slowly with v_f).";
    return r;
}

// Linear: mean aspect ratio below 0.5. Growing: S_max never rises with v_f by more than twice
// the larger error of two neighbours.
std::string clusters_check(const Paper& d) {
    const auto& pts = d.pts;
    bool growing = true;
    for (std::size_t k = 1; k < pts.size(); ++k)
        if (!(pts[k].s_max <= pts[k - 1].s_max + 2 * std::max(pts[k].s_max_err, pts[k - 1].s_max_err))) growing = false;
    double aspect = 0;
    for (const auto& p : pts) aspect += p.aspect / static_cast<double>(pts.size());
    return std::string("Linear: ") + (aspect < 0.5 ? "**yes**" : "**no**") + ", mean aspect ratio " +
           fmt("%.2f", aspect) + " (0 = a line, 1 = round). Growing: " + (growing ? "**yes**" : "**not monotone**") +
           ", S_max from " + fmt("%.1f", pts.back().s_max) + " at v_f = " + fmt("%.2f", pts.back().v_f) + " to " +
           fmt("%.1f", pts.front().s_max) + " at v_f = " + fmt("%.2f", pts.front().v_f) + ".";
}

// Within 25% of the simulated ratio at the points nearest v_f = 1 and v_f = 2, and within 3
// sigma at every point, sigma counted as at least 5% of the ratio (so 15% always passes: the
// model's own inputs, S_max and P(v), carry errors the ratio's sigma does not include).
std::string model_check(const Paper& d) {
    const auto& pts = d.pts;
    int matched = 0, compared = 0;
    for (std::size_t k = 0; k < pts.size(); ++k)
        if (std::isfinite(d.model[k].paper) && std::isfinite(pts[k].ratio)) {
            ++compared;
            if (std::fabs(d.model[k].paper - pts[k].ratio) <= 3 * std::max(pts[k].ratio_err, 0.05 * pts[k].ratio))
                ++matched;
        }
    std::string near_words;
    int near_ok = 0, near_n = 0;
    for (double target : {1.0, 2.0}) {
        std::size_t best = 0;
        for (std::size_t k = 1; k < pts.size(); ++k)
            if (std::fabs(pts[k].v_f - target) < std::fabs(pts[best].v_f - target)) best = k;
        const double sim = pts[best].ratio, mod = d.model[best].paper;
        const bool ok = std::isfinite(mod) && std::isfinite(sim) && sim > 0 && std::fabs(mod - sim) <= 0.25 * sim;
        ++near_n;
        near_ok += ok;
        near_words += (near_words.empty() ? "" : "; ") + std::string("at v_f = ") + fmt("%.2f", pts[best].v_f) +
                      " the model gives " + fmt("%.2f", mod) + " against " + fmt("%.2f", sim) + " (" +
                      (std::isfinite(mod) && sim > 0 ? fmt("%+.0f", 100 * (mod - sim) / sim) + "%" : "-") +
                      (ok ? ", within 25%" : ", not within 25%") + "; " + fmt("%.2f", d.model[best].hi) + " .. " +
                      fmt("%.2f", d.model[best].lo) + " with S_max -+ its error)";
    }
    const bool all_near = near_ok == near_n, all_matched = compared > 0 && matched == compared;
    return std::string(all_near && all_matched ? "**Yes**" : near_ok > 0 || matched > 0 ? "**Partly**" : "**No**") +
           ", with each point's measured P(v): " + near_words + "; " + std::to_string(matched) + " of " +
           std::to_string(compared) +
           " points within 3 sigma (sigma counted as at least 5% of the ratio). The model's trend (ratio falling as S_max grows) is the paper's; its "
           "level depends on P(v) near v = 0 (the parametric fit, finite there, gives far smaller ratios, see the "
           "table) and on I_min's bin.";
}

std::string frequent_check(const Paper& d) {
    const PointResult& slow = *d.slow;
    return "At v_f = " + fmt("%.2f", slow.v_f) + " the ratio of frequent-collider P(I) is " + fmt("%.2f", slow.ratio_freq) +
           " against " + fmt("%.2f", slow.ratio_rare) + " for rare ones" +
           (slow.ratio_freq < slow.ratio_rare ? ": **yes**, the frequent part is flatter at small I." : ": **no**.");
}

struct Statement {
    const char* words;                     // the paper's statement
    std::string (*check)(const Paper& d);  // the verdict and the numbers behind it
};
const Statement kStatements[] = {
    {"The tail collapses when scaled by <I>.", collapse_check},
    {"P(I) fills up at small I as the flow slows (the ratio falls as v_f falls).", filling_check},
    {"Frequent colliders form linear clusters that grow as the flow slows.", clusters_check},
    {"The model predicts the ratio from S_max.", model_check},
    {"Frequent colliders make the small-I excess (Fig. 2c/d).", frequent_check},
};

std::string report(const Paper& d) {
    std::string r = report_header(d) + report_points(d) + report_fig1_fig2(d) + report_fig3(d);
    r += "\n## Against the paper's statements\n\n";
    for (const Statement& s : kStatements) r += std::string("- *") + s.words + "* " + s.check(d) + "\n";
    r += "\nFiles: ";
    for (const Figure& f : kFigures) r += std::string("`") + f.file + "`, ";
    r += "`fig2a_snapshot.png`, `fig2b_snapshot.png`, `sweep.csv`, `model_ratio.csv`, `model_vs_simulation.csv`.\n";
    return r;
}

// ---- The command: run the points not finished yet, then the figures and the report.

int paper_command(const fs::path& out, bool quick, int jobs, bool quiet) {
    const auto t_start = std::chrono::steady_clock::now();
    const PaperPlan plan = plan_for(quick);
    PlannedRuns runs;
    if (!plan_points(plan, quick, out, runs)) return 1;
    if (auto err = make_output_dir(out); !err.empty()) {
        std::cerr << "impulse: " << err << "\n";
        return 2;
    }
    Vary vary{"hopper.opening", {}};
    for (double o : plan.openings) vary.values.push_back(format_double(o));
    if (auto err = write_sweep_plan(out, "", common_sets(plan), {vary}); !err.empty()) {
        std::cerr << "impulse: " << err << "\n";  // e.g. a --quick paper's folder, then a full one
        return 2;
    }
    // The two movie points first (they take longest).
    const auto todo = runs_to_do(runs, [&](std::size_t a, std::size_t b) {
        return runs.scenes[a].output.movie > runs.scenes[b].output.movie;
    });
    if (!quiet)
        std::cout << "impulse paper: " << runs.scenes.size() << " flow velocities, " << plan.events << " events each ("
                  << plan.discard << " discarded); " << todo.size() << " to run\n";
    const int failed = run_points(runs.scenes, runs.dirs, runs.labels, todo, jobs, quiet);
    if (int sig = interrupt_signal()) return 128 + sig;
    if (failed) {
        std::cerr << "impulse: " << failed << " paper points failed; see their summary.json\n";
        return 1;
    }
    merge(out, true);
    Paper d;
    d.sim_seconds = seconds_since(t_start);
    gather(d, plan, quick, out, runs.scenes.front());
    d.jobs = jobs_used(jobs);
    Figures figures;
    for (const Figure& f : kFigures) figures.emplace_back(f.make(d), out / f.file);
    write_file_atomic(out / "model_ratio.csv", model_ratio_csv(d));
    if (!write_figures(figures)) return 1;
    d.fast_frame = copy_frame(d, *d.fast, "fig2a_snapshot.png");
    d.slow_frame = copy_frame(d, *d.slow, "fig2b_snapshot.png");
    write_file_atomic(out / "model_vs_simulation.csv", model_vs_simulation_csv(d));
    write_file_atomic(out / "report.md", report(d));
    if (!quiet)
        std::cout << "impulse: wrote " << (out / "report.md").string() << " and " << figures.size() + 2
                  << " figures in " << fmt("%.1f", d.sim_seconds) << " s\n";
    return 0;
}

}  // namespace

void add_paper_command(CLI::App& app, int& exit_code) {
    struct Args {
        std::string out;  // default: paper, or the study's name
        std::string study;
        bool quick = false, quiet = false;
        int jobs = 0;
    };
    auto a = std::make_shared<Args>();
    CLI::App* p = app.add_subcommand("paper", "Regenerate every figure of the paper, with report.md");
    p->add_option("--out", a->out, "output folder (default paper, or the study's name)");
    p->add_option("--study", a->study, "run a study instead of the figures: small-impulses (the paper's small-impulse "
                                       "statements tested, log-binned P(I) down to where flow stops) or choices "
                                       "(the modelling choices the paper leaves open, each against the defaults)");
    p->add_flag("--quick", a->quick, "short runs and 3 flow velocities (for CI; not a result)");
    p->add_option("--jobs,-j", a->jobs, "points run at once (default: the number of cores)")->check(CLI::Range(1, 1024));
    p->add_flag("--quiet,-q", a->quiet, "print nothing but errors");
    p->callback([a, &exit_code] {
        if (a->study.empty()) {
            exit_code = paper_command(a->out.empty() ? "paper" : a->out, a->quick, a->jobs, a->quiet);
            return;
        }
        const auto& names = paper_studies();
        if (std::find(names.begin(), names.end(), a->study) == names.end()) {
            std::string valid;
            for (const auto& n : names) valid += (valid.empty() ? "" : ", ") + n;
            std::cerr << "impulse: paper --study " << a->study << ": unknown study; valid studies: " << valid << "\n";
            exit_code = 2;
            return;
        }
        exit_code = paper_study_command(a->study, a->out.empty() ? a->study : a->out, a->quick, a->jobs, a->quiet);
    });
}

}  // namespace impulse::cli
