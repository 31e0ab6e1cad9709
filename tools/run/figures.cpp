#include "run/figures.h"

#include <cmath>
#include <cstdio>
#include <algorithm>
#include <memory>

#include "gl_context.h"
#include "run/output.h"

namespace impulse::cli {

using render::PlotSpec;
using render::Series;
using render::Corner;

namespace {
std::string sprint(const char* f, double a, double b = 0) {
    char buf[128];
    std::snprintf(buf, sizeof buf, f, a, b);
    return buf;
}
Series histogram_series(const Histogram& h, const std::string& label, int colour) {
    Series s = impulse_series({label, h.centre, h.density});
    s.colour = render::series_colour(colour);
    return s;
}
// P(I) against I/<I> in [0, 6], semi-log.
PlotSpec impulse_axes(const std::string& title) {
    PlotSpec p;
    p.title = title;
    p.x.title = "I / ⟨I⟩";
    p.y.title = "P(I)";
    p.y.log = true;
    p.x.lo = 0;
    p.x.hi = 6;
    return p;
}
}  // namespace

Series impulse_series(const ImpulseCurve& c) {
    Series s;
    s.label = c.label;
    for (std::size_t k = 0; k < c.i.size() && k < c.p.size(); ++k) {
        s.x.push_back(c.i[k]);
        s.y.push_back(c.p[k] > 0 ? c.p[k] : std::nan(""));
    }
    return s;
}

PlotSpec impulse_plot(const MeasureResults& m, double i_min, const std::string& title) {
    PlotSpec p = impulse_axes(title);
    p.series.push_back(histogram_series(m.p_all, "all", 0));
    p.series.push_back(histogram_series(m.p_frequent, "frequent", 1));
    p.series.push_back(histogram_series(m.p_rare, "rare", 7));
    p.series[2].dashed = true;
    if (!m.p_mixed.centre.empty()) p.series.push_back(histogram_series(m.p_mixed, "mixed", 2));
    // Bottom left, below where a run's frequent and mixed curves fall (they reach 1e-3 only past
    // 2.4 <I>), clear of the legend.
    if (auto view = small_impulse_view(p.series, i_min)) p.insets.push_back({view, 0.05f, 0.62f, 0.40f, 0.97f});
    p.notes.push_back(sprint("⟨I⟩ = %.4g", m.mean_impulse));
    p.notes.push_back(sprint("P(I_peak)/P(I_min) = %.3g ± %.2g", m.ratio.value, m.ratio.error));
    p.notes.push_back(sprint("I_min = %.4g ⟨I⟩", i_min));
    return p;
}

std::shared_ptr<PlotSpec> small_impulse_view(const std::vector<Series>& series, double i_min) {
    // The small-I region the ratio reads (I_min is a few thousandths of <I>) lies inside the
    // first pixel of a linear I axis: this view shows it on a logarithmic one, from I_min / 3 to
    // <I>, with I_min marked.
    auto view = std::make_shared<PlotSpec>();
    view->x.title = "I / ⟨I⟩ (log)";
    view->x.log = true;
    view->x.lo = i_min / 3;
    view->x.hi = 1;
    view->y.log = true;
    double y_lo = HUGE_VAL, y_hi = 0;
    for (const Series& s : series) {
        Series small;
        small.colour = s.colour;
        small.dashed = s.dashed;
        small.width = s.width;
        for (std::size_t k = 0; k < s.x.size(); ++k)
            if (s.x[k] <= 1 && std::isfinite(s.y[k])) {
                small.x.push_back(s.x[k]);
                small.y.push_back(s.y[k]);
                y_lo = std::min(y_lo, s.y[k]);
                y_hi = std::max(y_hi, s.y[k]);
            }
        if (!small.x.empty()) view->series.push_back(small);
    }
    if (view->series.empty() || !(i_min > 0)) return nullptr;
    Series mark;  // I_min as a thin dashed vertical line over the curves' range
    mark.x = {i_min, i_min};
    mark.y = {y_lo, y_hi};
    mark.colour = render::Rgba{120, 120, 120, 255};
    mark.dashed = true;
    mark.width = 1.5f;
    view->series.push_back(mark);
    return view;
}

PlotSpec cluster_plot(const MeasureResults& m, const std::string& title) {
    PlotSpec p = cluster_family_plot({{"measured", m.cluster_count, m.s_max, m.s_max_error}}, title);
    p.notes.push_back(sprint("⟨S⟩ = %.3g, frequent fraction %.3g", m.mean_cluster, m.frequent_fraction));
    return p;
}

PlotSpec cluster_family_plot(const std::vector<ClusterCurve>& curves, const std::string& title) {
    PlotSpec p;
    p.title = title;
    p.x.title = "cluster size S";
    p.y.title = "S · P(S)";
    p.y.log = true;
    p.x.lo = 0;
    for (std::size_t c = 0; c < curves.size(); ++c) {
        const ClusterCurve& cc = curves[c];
        const int colour = curves.size() == 1 ? 0 : static_cast<int>(c == 1 ? 2 : c == 2 ? 3 : c);
        Series s;
        s.label = cc.label;
        s.line = false;
        s.markers = true;
        s.colour = render::series_colour(colour);
        double x_top = 0;
        for (const ClusterBin& b : cluster_bins(cc.count)) {
            s.x.push_back(b.centre);
            s.y.push_back(b.sp);
            s.y_error.push_back(b.sp / std::sqrt(b.count));  // Poisson error of the count
            x_top = b.centre;
        }
        const bool have = !s.x.empty();
        p.series.push_back(s);
        if (cc.s_max > 0 && have) {
            // exp(-S/S_max) normalised like the data: sum over S >= 1 of S P(S) = <S>.
            Series fit;
            fit.label = sprint("exp(−S/S_max), S_max = %.3g ± %.2g", cc.s_max, cc.s_max_error);
            fit.colour = render::series_colour(curves.size() == 1 ? 1 : colour);
            fit.dashed = curves.size() > 1;
            double z = 0;
            for (int k = 1; k <= 4000; ++k) z += std::exp(-k / cc.s_max) / k;
            for (double x = 1; x <= x_top; x += 0.25) {
                fit.x.push_back(x);
                fit.y.push_back(std::exp(-x / cc.s_max) / z);
            }
            p.series.push_back(fit);
        }
    }
    return p;
}

std::vector<ClusterBin> cluster_bins(const std::vector<std::int64_t>& count) {
    std::vector<ClusterBin> bins;
    double n = 0;
    for (std::size_t k = 1; k < count.size(); ++k) n += static_cast<double>(count[k]);
    const auto last = static_cast<std::int64_t>(count.size()) - 1;
    for (std::int64_t a0 = 1; a0 <= last && n > 0;) {
        const std::int64_t w = a0 < 10 ? 1 : a0 < 20 ? 2 : a0 < 50 ? 5 : 10;
        double c = 0, s_sum = 0;
        for (std::int64_t k = a0; k < a0 + w && k <= last; ++k) {
            c += static_cast<double>(count[k]);
            s_sum += static_cast<double>(k * count[k]);
        }
        if (c > 0) {
            const double centre = s_sum / c;
            bins.push_back({centre, centre * c / (n * static_cast<double>(w)), c});
        }
        a0 += w;
    }
    return bins;
}

PlotSpec impulse_family_plot(const std::vector<ImpulseCurve>& curves, const std::string& title) {
    PlotSpec p = impulse_axes(title);
    for (std::size_t c = 0; c < curves.size(); ++c) {
        Series s = impulse_series(curves[c]);
        s.colour = render::series_colour(static_cast<int>(c));
        s.width = 2.0f;
        p.series.push_back(s);
    }
    return p;
}

RatioFit fit_ratio(const std::vector<RatioPoint>& pts) {
    // Weighted least squares, weights 1/sigma^2 (sigma floored at 1% of the ratio so a point
    // with a vanishing batch error does not take over the fit).
    double sw = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
    int n = 0;
    for (const auto& p : pts) {
        if (!std::isfinite(p.v_f) || !std::isfinite(p.ratio)) continue;
        const double sigma = std::max(p.ratio_error, 0.01 * std::fabs(p.ratio));
        if (!(sigma > 0)) continue;
        const double w = 1 / (sigma * sigma);
        sw += w;
        sx += w * p.v_f;
        sy += w * p.ratio;
        sxx += w * p.v_f * p.v_f;
        sxy += w * p.v_f * p.ratio;
        ++n;
    }
    RatioFit f;
    const double det = sw * sxx - sx * sx;
    if (n < 2 || !(det > 0)) return f;
    f.slope = (sw * sxy - sx * sy) / det;
    f.intercept = (sxx * sy - sx * sxy) / det;
    f.ok = true;
    if (f.slope != 0) {
        f.v_at_one = (1 - f.intercept) / f.slope;
        // Var(a), Var(b), Cov(a, b) of intercept a and slope b; v = (1 - a)/b.
        const double va = sxx / det, vb = sw / det, cab = -sx / det;
        const double dv_da = -1 / f.slope, dv_db = -(1 - f.intercept) / (f.slope * f.slope);
        f.v_at_one_error = std::sqrt(std::max(0.0, dv_da * dv_da * va + dv_db * dv_db * vb + 2 * dv_da * dv_db * cab));
    } else {
        f.v_at_one = std::nan("");
    }
    return f;
}

PlotSpec ratio_plot(const std::vector<RatioPoint>& pts, const std::string& title) {
    return ratio_groups_plot({{"", pts}}, title);
}

PlotSpec ratio_groups_plot(const std::vector<RatioGroup>& groups, const std::string& title) {
    PlotSpec p;
    p.title = title;
    p.x.title = "flow velocity v_f / √(gd)";
    p.y.title = "P(I_peak) / P(I_min)";
    p.legend = Corner::TopLeft;
    const bool one = groups.size() == 1;
    for (std::size_t g = 0; g < groups.size(); ++g) {
        // One group: blue points, a red fit. Several: each group's points and fit in its colour.
        Series s;
        s.label = one ? "simulation" : groups[g].label;
        s.line = false;
        s.markers = true;
        s.colour = render::series_colour(static_cast<int>(g));
        for (const auto& q : groups[g].points) {
            s.x.push_back(q.v_f);
            s.y.push_back(q.ratio);
            s.y_error.push_back(q.ratio_error);
        }
        p.series.push_back(s);
        const RatioFit f = fit_ratio(groups[g].points);
        if (!f.ok) continue;
        Series line;
        line.dashed = true;
        line.colour = one ? render::series_colour(1) : s.colour;
        double lo = *std::min_element(s.x.begin(), s.x.end()), hi = *std::max_element(s.x.begin(), s.x.end());
        if (std::isfinite(f.v_at_one) && f.v_at_one < lo && f.v_at_one > 0) lo = f.v_at_one;
        line.x = {std::max(0.0, lo), hi};
        line.y = {f.intercept + f.slope * line.x[0], f.intercept + f.slope * line.x[1]};
        line.label = !std::isfinite(f.v_at_one) ? std::string("weighted linear fit")
                     : f.v_at_one > 0
                         ? sprint("weighted linear fit: ratio 1 at v_f = %.2f ± %.2f", f.v_at_one, f.v_at_one_error)
                         : sprint("weighted linear fit: ratio 1 only at v_f = %.2f ± %.2f (< 0)", f.v_at_one,
                               f.v_at_one_error);
        p.series.push_back(line);
        p.x.lo = 0;
        p.y.lo = 0;
    }
    return p;
}

void write_plots(const std::vector<std::pair<PlotSpec, std::filesystem::path>>& plots) {
    if (plots.empty()) return;
    render::GlContext gl;
    render::Canvas canvas;
    render::Image img;
    for (const auto& [spec, path] : plots) {
        // One layout, drawn twice: the PNG and, beside it, the same figure as SVG for papers.
        const render::PlotDrawing drawing = render::layout_plot(canvas, spec);
        render::draw_plot(canvas, drawing, img);
        render::write_png(path, img);
        write_file_atomic(std::filesystem::path(path).replace_extension(".svg"), render::plot_svg(drawing));
    }
}

}  // namespace impulse::cli
