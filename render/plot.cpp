#include "plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace impulse::render {

namespace {

constexpr Rgba kInk{30, 30, 30, 255};
constexpr Rgba kGrid{225, 225, 225, 255};
constexpr Rgba kWhite{255, 255, 255, 255};

struct Mapping {
    double lo, hi;
    bool log;
    float p0, p1;  // pixel ends (p0 for lo)
    double t(double v) const { return log ? std::log10(v) : v; }
    float operator()(double v) const {
        return static_cast<float>(p0 + (p1 - p0) * (t(v) - t(lo)) / (t(hi) - t(lo)));
    }
};

bool usable(double v, bool log) { return std::isfinite(v) && (!log || v > 0); }

// Range from the data where the spec leaves it open: log axes to whole decades, linear ones to
// the nearest tick beyond the data (with zero included when the data come near it).
void auto_range(Axis& a, const std::vector<Series>& series, bool is_x) {
    double lo = INFINITY, hi = -INFINITY;
    for (const auto& s : series) {
        const auto& v = is_x ? s.x : s.y;
        for (std::size_t k = 0; k < v.size(); ++k) {
            if (!usable(v[k], a.log)) continue;
            if (!is_x && k < s.x.size() && !std::isfinite(s.x[k])) continue;
            double e = (!is_x && k < s.y_error.size() && std::isfinite(s.y_error[k])) ? s.y_error[k] : 0;
            double l = v[k] - e, h = v[k] + e;
            if (a.log && l <= 0) l = v[k];
            lo = std::min(lo, l);
            hi = std::max(hi, h);
        }
    }
    if (!std::isfinite(lo)) throw RenderError("plot \"" + a.title + "\": no finite data to draw");
    if (a.log) {
        if (std::isnan(a.lo)) a.lo = std::pow(10.0, std::floor(std::log10(lo)));
        if (std::isnan(a.hi)) a.hi = std::pow(10.0, std::ceil(std::log10(hi)));
        if (a.hi <= a.lo) a.hi = a.lo * 10;
        return;
    }
    if (hi - lo <= 0) {
        const double pad = lo != 0 ? std::fabs(lo) * 0.1 : 1.0;
        lo -= pad;
        hi += pad;
    }
    if (lo > 0 && lo < 0.25 * (hi - lo)) lo = 0;
    const auto t = linear_ticks(lo, hi);
    const double step = t.size() > 1 ? t[1] - t[0] : (hi - lo);
    if (std::isnan(a.lo)) a.lo = std::floor(lo / step + 1e-9) * step;
    if (std::isnan(a.hi)) a.hi = std::ceil(hi / step - 1e-9) * step;
}

// Liang-Barsky clip of a segment to the plot rectangle; false when nothing is left.
bool clip(P2& a, P2& b, float x0, float y0, float x1, float y1) {
    float t0 = 0, t1 = 1;
    const float dx = b.x - a.x, dy = b.y - a.y;
    const float p[4] = {-dx, dx, -dy, dy};
    const float q[4] = {a.x - x0, x1 - a.x, a.y - y0, y1 - a.y};
    for (int k = 0; k < 4; ++k) {
        if (p[k] == 0) {
            if (q[k] < 0) return false;
            continue;
        }
        const float r = q[k] / p[k];
        if (p[k] < 0)
            t0 = std::max(t0, r);
        else
            t1 = std::min(t1, r);
        if (t0 > t1) return false;
    }
    const P2 a0 = a;
    a = {a0.x + t0 * dx, a0.y + t0 * dy};
    b = {a0.x + t1 * dx, a0.y + t1 * dy};
    return true;
}

void draw_into(Canvas& c, PlotSpec spec, float X0, float Y0, float X1, float Y1, float f, bool inset) {
    auto_range(spec.x, spec.series, true);
    auto_range(spec.y, spec.series, false);
    const float tick_font = 16 * f, title_font = 19 * f;
    const float left = X0 + (inset ? 62 : 92) * f, right = X1 - (inset ? 10 : 28) * f;
    const float top = Y0 + (spec.title.empty() ? 16 : 46) * f, bottom = Y1 - (inset ? 46 : 72) * f;
    if (inset) {
        c.layer();
        c.rect(X0, Y0, X1, Y1, kWhite);
    }
    if (!spec.title.empty())
        c.text(spec.title, {0.5f * (left + right), Y0 + 12 * f}, 20 * f, kInk, Align::Centre, Align::Start);
    const Mapping mx{spec.x.lo, spec.x.hi, spec.x.log, left, right};
    const Mapping my{spec.y.lo, spec.y.hi, spec.y.log, bottom, top};

    // Grid and ticks.
    auto ticks_of = [](const Axis& a) { return a.log ? log_ticks(a.lo, a.hi) : linear_ticks(a.lo, a.hi); };
    const auto xt = ticks_of(spec.x), yt = ticks_of(spec.y);
    const double xs = xt.size() > 1 ? xt[1] - xt[0] : 1, ys = yt.size() > 1 ? yt[1] - yt[0] : 1;
    const float major = 8 * f, minor = 4 * f, line = std::max(1.0f, 1.2f * f);
    auto in_range = [](const Axis& a, double v) {
        const double eps = 1e-9 * (a.log ? v : std::max(std::fabs(a.hi - a.lo), 1e-300));
        return v >= a.lo - eps && v <= a.hi + eps;
    };
    for (double v : xt) {
        if (!in_range(spec.x, v)) continue;
        const float px = mx(v);
        c.segment({px, top}, {px, bottom}, line, kGrid, false);
    }
    for (double v : yt) {
        if (!in_range(spec.y, v)) continue;
        const float py = my(v);
        c.segment({left, py}, {right, py}, line, kGrid, false);
    }
    c.layer();
    for (double v : xt) {
        if (!in_range(spec.x, v)) continue;
        const float px = mx(v);
        c.segment({px, bottom}, {px, bottom - major}, line, kInk, false);
        c.segment({px, top}, {px, top + major}, line, kInk, false);
        c.text(tick_label(v, xs, spec.x.log), {px, bottom + 6 * f}, tick_font, kInk, Align::Centre, Align::Start);
    }
    float widest = 0;
    for (double v : yt) {
        if (!in_range(spec.y, v)) continue;
        const float py = my(v);
        c.segment({left, py}, {left + major, py}, line, kInk, false);
        c.segment({right, py}, {right - major, py}, line, kInk, false);
        widest = std::max(widest, c.text(tick_label(v, ys, spec.y.log), {left - 6 * f, py}, tick_font, kInk,
                                         Align::End, Align::Centre));
    }
    auto minor_ticks = [&](const Axis& a, bool is_x) {
        if (!a.log) return;
        for (double d = std::pow(10.0, std::floor(std::log10(a.lo))); d < a.hi; d *= 10)
            for (int m = 2; m <= 9; ++m) {
                const double v = d * m;
                if (v <= a.lo || v >= a.hi) continue;
                if (is_x) {
                    const float px = mx(v);
                    c.segment({px, bottom}, {px, bottom - minor}, line, kInk, false);
                } else {
                    const float py = my(v);
                    c.segment({left, py}, {left + minor, py}, line, kInk, false);
                }
            }
    };
    minor_ticks(spec.x, true);
    minor_ticks(spec.y, false);
    c.segment({left, top}, {right, top}, line, kInk, false);
    c.segment({left, bottom}, {right, bottom}, line, kInk, false);
    c.segment({left, top}, {left, bottom}, line, kInk, false);
    c.segment({right, top}, {right, bottom}, line, kInk, false);
    c.text(spec.x.title, {0.5f * (left + right), bottom + (inset ? 24 : 32) * f}, title_font, kInk,
           Align::Centre, Align::Start);
    c.text(spec.y.title, {left - widest - 14 * f, 0.5f * (top + bottom)}, title_font, kInk, Align::Centre,
           Align::End, 90);

    // Curves, then markers and error bars over them.
    c.layer();
    auto point = [&](double x, double y) { return P2{mx(x), my(y)}; };
    for (const auto& s : spec.series) {
        if (!s.line) continue;
        const float w = s.width * f;
        const float dash = 10 * f;
        float run = 0;  // distance along the curve, for dashes
        for (std::size_t k = 1; k < s.x.size() && k < s.y.size(); ++k) {
            if (!usable(s.x[k - 1], spec.x.log) || !usable(s.y[k - 1], spec.y.log) ||
                !usable(s.x[k], spec.x.log) || !usable(s.y[k], spec.y.log))
                continue;
            P2 a = point(s.x[k - 1], s.y[k - 1]), b = point(s.x[k], s.y[k]);
            const float len = std::hypot(b.x - a.x, b.y - a.y);
            if (!clip(a, b, left, top, right, bottom)) {
                run += len;
                continue;
            }
            if (!s.dashed) {
                c.segment(a, b, w, s.colour);
                continue;
            }
            const float l = std::hypot(b.x - a.x, b.y - a.y);
            for (float u = 0; u < l;) {
                const float phase = std::fmod(run + u, 2 * dash);
                const float piece = std::min(l - u, (phase < dash ? dash : 2 * dash) - phase);
                if (phase < dash && l > 0)
                    c.segment({a.x + (b.x - a.x) * u / l, a.y + (b.y - a.y) * u / l},
                              {a.x + (b.x - a.x) * (u + piece) / l, a.y + (b.y - a.y) * (u + piece) / l}, w,
                              s.colour, false);
                u += std::max(piece, 1e-3f);
            }
            run += len;
        }
    }
    c.layer();
    for (const auto& s : spec.series) {
        for (std::size_t k = 0; k < s.x.size() && k < s.y.size(); ++k) {
            if (!usable(s.x[k], spec.x.log) || !usable(s.y[k], spec.y.log)) continue;
            const P2 p = point(s.x[k], s.y[k]);
            if (p.x < left - 1 || p.x > right + 1 || p.y < top - 1 || p.y > bottom + 1) continue;
            if (k < s.y_error.size() && std::isfinite(s.y_error[k]) && s.y_error[k] > 0) {
                double lo = s.y[k] - s.y_error[k];
                if (spec.y.log && lo <= 0) lo = spec.y.lo;
                P2 a = point(s.x[k], lo), b = point(s.x[k], s.y[k] + s.y_error[k]);
                if (clip(a, b, left, top, right, bottom)) {
                    c.segment(a, b, 1.5f * f, s.colour, false);
                    c.segment({p.x - 5 * f, a.y}, {p.x + 5 * f, a.y}, 1.5f * f, s.colour, false);
                    c.segment({p.x - 5 * f, b.y}, {p.x + 5 * f, b.y}, 1.5f * f, s.colour, false);
                }
            }
            if (s.markers) c.disk(p, 4.5f * f, s.colour, kInk, 1.0f * f);
        }
    }

    if (spec.inset) {
        const float iw = right - left, ih = bottom - top;
        draw_into(c, *spec.inset, left + spec.inset_x0 * iw, top + spec.inset_y0 * ih, left + spec.inset_x1 * iw,
                  top + spec.inset_y1 * ih, f * 0.8f, true);
    }
    // Legend and notes, over the inset.
    std::vector<const Series*> entries;
    for (const auto& s : spec.series)
        if (!s.label.empty()) entries.push_back(&s);
    if (!entries.empty() || !spec.notes.empty()) {
        c.layer();
        const float lf = (inset ? 14 : 16) * f, row = lf * 1.5f, sample = 28 * f;
        float wmax = 0;
        for (auto* e : entries) wmax = std::max(wmax, sample + 8 * f + c.text_width(e->label, lf));
        for (const auto& n : spec.notes) wmax = std::max(wmax, c.text_width(n, lf));
        const float bw = wmax + 20 * f, bh = row * static_cast<float>(entries.size() + spec.notes.size()) + 12 * f;
        const bool at_right = spec.legend == Corner::TopRight || spec.legend == Corner::BottomRight;
        const bool at_top = spec.legend == Corner::TopRight || spec.legend == Corner::TopLeft;
        const float bx = at_right ? right - bw - 10 * f : left + 10 * f;
        const float by = at_top ? top + 10 * f : bottom - bh - 10 * f;
        c.rect(bx, by, bx + bw, by + bh, Rgba{255, 255, 255, 235});
        c.layer();
        float y = by + 6 * f + 0.5f * row;
        for (auto* e : entries) {
            const float x = bx + 10 * f;
            if (e->line) c.segment({x, y}, {x + sample, y}, e->width * f, e->colour);
            if (e->markers) c.disk({x + 0.5f * sample, y}, 4.5f * f, e->colour, kInk, 1.0f * f);
            c.text(e->label, {x + sample + 8 * f, y}, lf, kInk, Align::Start, Align::Centre);
            y += row;
        }
        for (const auto& n : spec.notes) {
            c.text(n, {bx + 10 * f, y}, lf, kInk, Align::Start, Align::Centre);
            y += row;
        }
    }
}

}  // namespace

std::vector<double> linear_ticks(double lo, double hi, int target) {
    std::vector<double> t;
    if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi)) return t;
    const double raw = (hi - lo) / std::max(1, target);
    const double mag = std::pow(10.0, std::floor(std::log10(raw)));
    double step = mag;
    for (double m : {1.0, 2.0, 5.0, 10.0})
        if (m * mag >= raw) {
            step = m * mag;
            break;
        }
    for (double v = std::ceil(lo / step - 1e-9) * step; v <= hi + 1e-9 * step; v += step)
        t.push_back(std::fabs(v) < 1e-12 * step ? 0.0 : v);
    return t;
}

std::vector<double> log_ticks(double lo, double hi) {
    std::vector<double> t;
    if (!(lo > 0) || !(hi > lo)) return t;
    const int a = static_cast<int>(std::ceil(std::log10(lo) - 1e-9));
    const int b = static_cast<int>(std::floor(std::log10(hi) + 1e-9));
    // More than ~8 decades crowd the axis: label every other (or every n-th) one.
    const int every = std::max(1, (b - a + 7) / 8);
    for (int k = a; k <= b; ++k)
        if ((k - a) % every == 0) t.push_back(std::pow(10.0, k));
    return t;
}

std::string tick_label(double v, double step, bool log) {
    char buf[48];
    if (log) {
        const int e = static_cast<int>(std::lround(std::log10(v)));
        if (e >= -2 && e <= 3) {
            std::snprintf(buf, sizeof buf, "%g", std::pow(10.0, e));
            return buf;
        }
        static const char* sup[] = {"⁰", "¹", "²", "³", "⁴", "⁵", "⁶", "⁷", "⁸", "⁹"};
        std::string s = "10";
        if (e < 0) s += "⁻";
        for (char ch : std::to_string(std::abs(e))) s += sup[ch - '0'];
        return s;
    }
    const int decimals = step >= 1 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
    std::snprintf(buf, sizeof buf, "%.*f", std::clamp(decimals, 0, 8), v);
    return buf;
}

Rgba series_colour(int k) {
    static constexpr Rgba c[] = {{31, 119, 180, 255}, {214, 39, 40, 255},  {44, 160, 44, 255},
                                 {255, 127, 14, 255}, {148, 103, 189, 255}, {140, 86, 75, 255},
                                 {227, 119, 194, 255}, {127, 127, 127, 255}, {188, 189, 34, 255},
                                 {23, 190, 207, 255}};
    return c[((k % 10) + 10) % 10];
}

void render_plot(Canvas& canvas, const PlotSpec& spec, Image& out) {
    canvas.begin(spec.width, spec.height, kWhite, Antialias::Smooth);
    const float f = static_cast<float>(spec.height) / 700.0f;
    draw_into(canvas, spec, 0, 0, static_cast<float>(spec.width), static_cast<float>(spec.height), f, false);
    canvas.end(out);
}

}  // namespace impulse::render
