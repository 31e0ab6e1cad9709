#include "plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace impulse::render {

namespace {

std::vector<TextSpan> spans(const std::vector<TextRun>& runs, float size) {
    std::vector<TextSpan> out;
    out.reserve(runs.size());
    for (const auto& r : runs) out.push_back({r.text, run_size(r, size), run_rise(r, size)});
    return out;
}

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

// Collects the layout's primitives; text is measured with the canvas's font as it is added.
class Out {
public:
    Out(Canvas& c, PlotDrawing& d) : c_(c), d_(d) {}
    void layer() { d_.items.emplace_back(DrawLayer{}); }
    void segment(Role role, P2 a, P2 b, float width, Rgba colour, bool round_caps = true) {
        d_.items.emplace_back(DrawLine{role, {a, b}, width, colour, round_caps});
    }
    void line(DrawLine l) {
        if (l.points.size() >= 2) d_.items.emplace_back(std::move(l));
    }
    void rect(Role role, float x0, float y0, float x1, float y1, Rgba colour) {
        d_.items.emplace_back(DrawRect{role, x0, y0, x1, y1, colour});
    }
    void disk(Role role, P2 centre, float radius, Rgba fill, Rgba edge, float edge_width) {
        d_.items.emplace_back(DrawDisk{role, centre, radius, fill, edge, edge_width});
    }
    float text_width(const std::string& label, float size) { return c_.text_width(spans(text_runs(label), size)); }
    float text(Role role, const std::string& label, P2 anchor, float size, Rgba colour, Align h, Align v,
               float angle = 0) {
        if (label.empty()) return 0;
        DrawText t{role, label, text_runs(label), anchor, size, colour, h, v, angle};
        t.width = c_.text_width(spans(t.runs, size));
        t.ascent = c_.font_ascender(size);
        t.descent = c_.font_descender(size);
        const float w = t.width;
        d_.items.emplace_back(std::move(t));
        return w;
    }

private:
    Canvas& c_;
    PlotDrawing& d_;
};
// Where one plot (the figure or an inset) lies: its plot rectangle in pixels, the axes' mappings
// into it, the scale f of every size (1 at the reference height of 700) and whether it is an
// inset (narrower margins, a white background).
struct Area {
    float left, top, right, bottom;
    Mapping mx, my;
    float f;
    bool inset;
    float line() const { return std::max(1.0f, 1.2f * f); }  // grid, tick and frame width
    P2 point(double x, double y) const { return {mx(x), my(y)}; }
};

Area place_area(const PlotSpec& spec, float X0, float Y0, float X1, float Y1, float f, bool inset) {
    const float left = X0 + (inset ? 62 : 92) * f, right = X1 - (inset ? 10 : 28) * f;
    const float top = Y0 + (spec.title.empty() ? 16 : 46) * f, bottom = Y1 - (inset ? 46 : 72) * f;
    return {left,
            top,
            right,
            bottom,
            {spec.x.lo, spec.x.hi, spec.x.log, left, right},
            {spec.y.lo, spec.y.hi, spec.y.log, bottom, top},
            f,
            inset};
}

// A series' curve as polylines inside the plot rectangle: a polyline ends where a point is
// unusable or the curve leaves the rectangle; each starts at its distance along the whole curve,
// so dashes run on across the gaps.
void curve(Out& o, const Series& s, const PlotSpec& spec, const Area& a) {
    DrawLine cur{Role::Curve, {}, s.width * a.f, s.colour, !s.dashed, s.dashed ? 10 * a.f : 0.0f};
    auto flush = [&] {
        o.line(cur);
        cur.points.clear();
    };
    float run = 0;  // distance along the curve, for dashes
    for (std::size_t k = 1; k < s.x.size() && k < s.y.size(); ++k) {
        if (!usable(s.x[k - 1], spec.x.log) || !usable(s.y[k - 1], spec.y.log) || !usable(s.x[k], spec.x.log) ||
            !usable(s.y[k], spec.y.log)) {
            flush();
            continue;
        }
        const P2 a0 = a.point(s.x[k - 1], s.y[k - 1]), b0 = a.point(s.x[k], s.y[k]);
        P2 p = a0, q = b0;
        const float len = std::hypot(b0.x - a0.x, b0.y - a0.y);
        if (!clip(p, q, a.left, a.top, a.right, a.bottom)) {
            flush();
            run += len;
            continue;
        }
        const bool cut_start = p.x != a0.x || p.y != a0.y, cut_end = q.x != b0.x || q.y != b0.y;
        if (cur.points.empty() || cut_start) {
            flush();
            cur.dash_offset = run + std::hypot(p.x - a0.x, p.y - a0.y);
            cur.points.push_back(p);
        }
        cur.points.push_back(q);
        run += len;
        if (cut_end) flush();
    }
    flush();
}

bool in_range(const Axis& a, double v) {
    const double eps = 1e-9 * (a.log ? v : std::max(std::fabs(a.hi - a.lo), 1e-300));
    return v >= a.lo - eps && v <= a.hi + eps;
}

std::vector<double> ticks_of(const Axis& a) { return a.log ? log_ticks(a.lo, a.hi) : linear_ticks(a.lo, a.hi); }

// The grid under everything, then (a layer up) the major ticks with their labels on both axes
// and the minor ticks of log axes. Returns the widest y tick label, for the y axis title.
float grid_and_ticks(Out& c, const PlotSpec& spec, const Area& a) {
    const auto xt = ticks_of(spec.x), yt = ticks_of(spec.y);
    const double xs = xt.size() > 1 ? xt[1] - xt[0] : 1, ys = yt.size() > 1 ? yt[1] - yt[0] : 1;
    const float major = 8 * a.f, tick_font = 16 * a.f, line = a.line();
    for (double v : xt)
        if (in_range(spec.x, v)) c.segment(Role::Grid, {a.mx(v), a.top}, {a.mx(v), a.bottom}, line, kGrid, false);
    for (double v : yt)
        if (in_range(spec.y, v)) c.segment(Role::Grid, {a.left, a.my(v)}, {a.right, a.my(v)}, line, kGrid, false);
    c.layer();
    for (double v : xt) {
        if (!in_range(spec.x, v)) continue;
        const float px = a.mx(v);
        c.segment(Role::Tick, {px, a.bottom}, {px, a.bottom - major}, line, kInk, false);
        c.segment(Role::Tick, {px, a.top}, {px, a.top + major}, line, kInk, false);
        c.text(Role::TickLabelX, tick_label(v, xs, spec.x.log), {px, a.bottom + 6 * a.f}, tick_font, kInk,
               Align::Centre, Align::Start);
    }
    float widest = 0;
    for (double v : yt) {
        if (!in_range(spec.y, v)) continue;
        const float py = a.my(v);
        c.segment(Role::Tick, {a.left, py}, {a.left + major, py}, line, kInk, false);
        c.segment(Role::Tick, {a.right, py}, {a.right - major, py}, line, kInk, false);
        widest = std::max(widest, c.text(Role::TickLabelY, tick_label(v, ys, spec.y.log), {a.left - 6 * a.f, py},
                                         tick_font, kInk, Align::End, Align::Centre));
    }
    auto minor_ticks = [&](const Axis& axis, bool is_x) {
        if (!axis.log) return;
        const float minor = 4 * a.f;
        for (double d = std::pow(10.0, std::floor(std::log10(axis.lo))); d < axis.hi; d *= 10)
            for (int m = 2; m <= 9; ++m) {
                const double v = d * m;
                if (v <= axis.lo || v >= axis.hi) continue;
                if (is_x)
                    c.segment(Role::Tick, {a.mx(v), a.bottom}, {a.mx(v), a.bottom - minor}, line, kInk, false);
                else
                    c.segment(Role::Tick, {a.left, a.my(v)}, {a.left + minor, a.my(v)}, line, kInk, false);
            }
    };
    minor_ticks(spec.x, true);
    minor_ticks(spec.y, false);
    return widest;
}

// The frame round the plot rectangle and the axis titles (the y title clear of its widest label).
void frame_and_axis_titles(Out& c, const PlotSpec& spec, const Area& a, float widest) {
    const float line = a.line(), title_font = 19 * a.f;
    c.segment(Role::Frame, {a.left, a.top}, {a.right, a.top}, line, kInk, false);
    c.segment(Role::Frame, {a.left, a.bottom}, {a.right, a.bottom}, line, kInk, false);
    c.segment(Role::Frame, {a.left, a.top}, {a.left, a.bottom}, line, kInk, false);
    c.segment(Role::Frame, {a.right, a.top}, {a.right, a.bottom}, line, kInk, false);
    c.text(Role::AxisTitle, spec.x.title, {0.5f * (a.left + a.right), a.bottom + (a.inset ? 24 : 32) * a.f},
           title_font, kInk, Align::Centre, Align::Start);
    c.text(Role::AxisTitle, spec.y.title, {a.left - widest - 14 * a.f, 0.5f * (a.top + a.bottom)}, title_font, kInk,
           Align::Centre, Align::End, 90);
}

// Curves, then (a layer up) markers and error bars over them.
void series_marks(Out& c, const PlotSpec& spec, const Area& a) {
    const float f = a.f;
    c.layer();
    for (const auto& s : spec.series)
        if (s.line) curve(c, s, spec, a);
    c.layer();
    for (const auto& s : spec.series) {
        for (std::size_t k = 0; k < s.x.size() && k < s.y.size(); ++k) {
            if (!usable(s.x[k], spec.x.log) || !usable(s.y[k], spec.y.log)) continue;
            const P2 p = a.point(s.x[k], s.y[k]);
            if (p.x < a.left - 1 || p.x > a.right + 1 || p.y < a.top - 1 || p.y > a.bottom + 1) continue;
            if (k < s.y_error.size() && std::isfinite(s.y_error[k]) && s.y_error[k] > 0) {
                double lo = s.y[k] - s.y_error[k];
                if (spec.y.log && lo <= 0) lo = spec.y.lo;
                P2 e0 = a.point(s.x[k], lo), e1 = a.point(s.x[k], s.y[k] + s.y_error[k]);
                if (clip(e0, e1, a.left, a.top, a.right, a.bottom)) {
                    c.segment(Role::ErrorBar, e0, e1, 1.5f * f, s.colour, false);
                    c.segment(Role::ErrorBar, {p.x - 5 * f, e0.y}, {p.x + 5 * f, e0.y}, 1.5f * f, s.colour, false);
                    c.segment(Role::ErrorBar, {p.x - 5 * f, e1.y}, {p.x + 5 * f, e1.y}, 1.5f * f, s.colour, false);
                }
            }
            if (s.markers) c.disk(Role::Marker, p, 4.5f * f, s.colour, kInk, 1.0f * f);
        }
    }
}

// Legend and notes in their corner, a layer up. Each swatch is drawn as its curve is: dashed with
// the curve's dash, a marker for marker-only series, line and marker for both.
void legend(Out& c, const PlotSpec& spec, const Area& a) {
    std::vector<const Series*> entries;
    for (const auto& s : spec.series)
        if (!s.label.empty()) entries.push_back(&s);
    if (entries.empty() && spec.notes.empty()) return;
    const float f = a.f;
    c.layer();
    const float lf = (a.inset ? 14 : 16) * f, row = lf * 1.5f, sample = 28 * f;
    float wmax = 0;
    for (auto* e : entries) wmax = std::max(wmax, sample + 8 * f + c.text_width(e->label, lf));
    for (const auto& n : spec.notes) wmax = std::max(wmax, c.text_width(n, lf));
    const float bw = wmax + 20 * f, bh = row * static_cast<float>(entries.size() + spec.notes.size()) + 12 * f;
    const bool at_right = spec.legend == Corner::TopRight || spec.legend == Corner::BottomRight;
    const bool at_top = spec.legend == Corner::TopRight || spec.legend == Corner::TopLeft;
    const float bx = at_right ? a.right - bw - 10 * f : a.left + 10 * f;
    const float by = at_top ? a.top + 10 * f : a.bottom - bh - 10 * f;
    c.rect(Role::Legend, bx, by, bx + bw, by + bh, Rgba{255, 255, 255, 235});
    c.layer();
    float y = by + 6 * f + 0.5f * row;
    for (auto* e : entries) {
        const float x = bx + 10 * f;
        if (e->line)
            c.line(DrawLine{Role::Swatch, {{x, y}, {x + sample, y}}, e->width * f, e->colour, !e->dashed,
                            e->dashed ? 10 * f : 0.0f});
        if (e->markers) c.disk(Role::Swatch, {x + 0.5f * sample, y}, 4.5f * f, e->colour, kInk, 1.0f * f);
        c.text(Role::LegendText, e->label, {x + sample + 8 * f, y}, lf, kInk, Align::Start, Align::Centre);
        y += row;
    }
    for (const auto& n : spec.notes) {
        c.text(Role::Note, n, {bx + 10 * f, y}, lf, kInk, Align::Start, Align::Centre);
        y += row;
    }
}

// One plot into the box (X0, Y0)-(X1, Y1): its ranges, background (an inset's), title, grid and
// ticks, frame, curves and marks, then its insets, and the legend over all of them.
void draw_into(Out& c, PlotSpec spec, float X0, float Y0, float X1, float Y1, float f, bool inset) {
    auto_range(spec.x, spec.series, true);
    auto_range(spec.y, spec.series, false);
    const Area a = place_area(spec, X0, Y0, X1, Y1, f, inset);
    if (inset) {
        c.layer();
        c.rect(Role::Background, X0, Y0, X1, Y1, kWhite);
    }
    if (!spec.title.empty())
        c.text(Role::Title, spec.title, {0.5f * (a.left + a.right), Y0 + 12 * f}, 20 * f, kInk, Align::Centre,
               Align::Start);
    const float widest = grid_and_ticks(c, spec, a);
    frame_and_axis_titles(c, spec, a, widest);
    series_marks(c, spec, a);
    const float iw = a.right - a.left, ih = a.bottom - a.top;
    for (const Inset& i : spec.insets)
        if (i.spec)
            draw_into(c, *i.spec, a.left + i.x0 * iw, a.top + i.y0 * ih, a.left + i.x1 * iw, a.top + i.y1 * ih,
                      f * 0.8f, true);
    legend(c, spec, a);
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
        // Every decade as 10^k, 1 and 10 included, so one axis never mixes 0.01 with 10^-3.
        const int e = static_cast<int>(std::lround(std::log10(v)));
        return "10^{" + std::string(e < 0 ? "−" : "") + std::to_string(std::abs(e)) + "}";
    }
    const int decimals = step >= 1 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
    std::snprintf(buf, sizeof buf, "%.*f", std::clamp(decimals, 0, 8), v);
    return buf;
}

std::vector<TextRun> text_runs(const std::string& s) {
    std::vector<TextRun> runs;
    std::string plain;
    auto push = [&](std::string text, int shift) {
        if (text.empty()) return;
        if (!runs.empty() && runs.back().shift == shift)
            runs.back().text += text;
        else
            runs.push_back({std::move(text), shift});
    };
    auto ends_script = [](char ch) {
        return ch == ' ' || ch == ')' || ch == '(' || ch == ',' || ch == '/' || ch == '_' || ch == '^';
    };
    for (std::size_t i = 0; i < s.size();) {
        const char ch = s[i];
        if (ch == '\\' && i + 1 < s.size() && (s[i + 1] == '_' || s[i + 1] == '^')) {
            plain += s[i + 1];
            i += 2;
            continue;
        }
        if ((ch == '_' || ch == '^') && i + 1 < s.size()) {
            const int shift = ch == '_' ? -1 : 1;
            std::string script;
            std::size_t next = i + 1;
            if (s[i + 1] == '{') {
                const std::size_t close = s.find('}', i + 2);
                if (close != std::string::npos) {
                    script = s.substr(i + 2, close - i - 2);
                    next = close + 1;
                }
            } else {
                std::size_t j = i + 1;
                while (j < s.size() && !ends_script(s[j])) ++j;
                script = s.substr(i + 1, j - i - 1);
                next = j;
            }
            if (!script.empty()) {
                push(std::move(plain), 0);
                plain.clear();
                push(std::move(script), shift);
                i = next;
                continue;
            }
        }
        plain += ch;
        ++i;
    }
    push(std::move(plain), 0);
    if (runs.empty()) runs.push_back({"", 0});
    return runs;
}

std::string literal_label(const std::string& text) {
    std::string out;
    for (char ch : text) {
        if (ch == '_' || ch == '^') out += '\\';
        out += ch;
    }
    return out;
}

// Scripts at 70 % of the text size, a subscript's baseline 0.2 em down, a superscript's 0.36 em
// up (its top then sits about at the digits' top).
float run_size(const TextRun& r, float size) { return r.shift == 0 ? size : 0.7f * size; }
float run_rise(const TextRun& r, float size) { return r.shift < 0 ? 0.2f * size : r.shift > 0 ? -0.36f * size : 0.0f; }

const char* role_name(Role r) {
    switch (r) {
        case Role::Background: return "background";
        case Role::Grid: return "grid";
        case Role::Tick: return "tick";
        case Role::Frame: return "frame";
        case Role::Title: return "title";
        case Role::TickLabelX: return "tick-label-x";
        case Role::TickLabelY: return "tick-label-y";
        case Role::AxisTitle: return "axis-title";
        case Role::Curve: return "curve";
        case Role::ErrorBar: return "error-bar";
        case Role::Marker: return "marker";
        case Role::Legend: return "legend";
        case Role::Swatch: return "swatch";
        case Role::LegendText: return "legend-text";
        case Role::Note: return "note";
    }
    return "?";
}

Rgba series_colour(int k) {
    static constexpr Rgba c[] = {{31, 119, 180, 255}, {214, 39, 40, 255},  {44, 160, 44, 255},
                                 {255, 127, 14, 255}, {148, 103, 189, 255}, {140, 86, 75, 255},
                                 {227, 119, 194, 255}, {127, 127, 127, 255}, {188, 189, 34, 255},
                                 {23, 190, 207, 255}};
    return c[((k % 10) + 10) % 10];
}

PlotDrawing layout_plot(Canvas& canvas, const PlotSpec& spec) {
    PlotDrawing d;
    d.width = spec.width;
    d.height = spec.height;
    d.background = kWhite;
    d.font_family = canvas.font_family();
    const float f = static_cast<float>(spec.height) / 700.0f;
    Out out(canvas, d);
    draw_into(out, spec, 0, 0, static_cast<float>(spec.width), static_cast<float>(spec.height), f, false);
    return d;
}

namespace {

// A dashed polyline as the Canvas's butt-capped pieces: on for `dash`, off for `dash`, the
// pattern continuing across vertices (as SVG's stroke-dasharray does).
void dashed(Canvas& c, const DrawLine& l) {
    const float period = 2 * l.dash;
    float along = l.dash_offset;
    for (std::size_t k = 1; k < l.points.size(); ++k) {
        const P2 a = l.points[k - 1], b = l.points[k];
        const float len = std::hypot(b.x - a.x, b.y - a.y);
        for (float u = 0; u < len;) {
            const float phase = std::fmod(along + u, period);
            const float piece = std::min(len - u, (phase < l.dash ? l.dash : period) - phase);
            if (phase < l.dash)
                c.segment({a.x + (b.x - a.x) * u / len, a.y + (b.y - a.y) * u / len},
                          {a.x + (b.x - a.x) * (u + piece) / len, a.y + (b.y - a.y) * (u + piece) / len}, l.width,
                          l.colour, false);
            u += std::max(piece, 1e-3f);
        }
        along += len;
    }
}

struct RasterItem {
    Canvas& c;
    void operator()(const DrawLayer&) const { c.layer(); }
    void operator()(const DrawLine& l) const {
        if (l.dash > 0) return dashed(c, l);
        for (std::size_t k = 1; k < l.points.size(); ++k)
            c.segment(l.points[k - 1], l.points[k], l.width, l.colour, l.round_caps);
    }
    void operator()(const DrawDisk& d) const { c.disk(d.centre, d.radius, d.fill, d.edge, d.edge_width); }
    void operator()(const DrawRect& r) const { c.rect(r.x0, r.y0, r.x1, r.y1, r.colour); }
    void operator()(const DrawText& t) const {
        c.text(spans(t.runs, t.size), t.anchor, t.size, t.colour, t.h, t.v, t.angle);
    }
};

// Numbers with at most 2 decimals, trailing zeros dropped: a hundredth of a pixel is exact enough.
std::string num(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2f", v);
    std::string s = buf;
    if (s.find('.') != std::string::npos) {
        while (s.back() == '0') s.pop_back();
        if (s.back() == '.') s.pop_back();
    }
    if (s == "-0") s = "0";
    return s;
}

std::string colour(Rgba c) {
    char buf[8];
    std::snprintf(buf, sizeof buf, "#%02x%02x%02x", c.r, c.g, c.b);
    return buf;
}

// fill="..." or stroke="..." with an opacity where the colour is not opaque.
std::string paint(const char* what, Rgba c) {
    std::string s = std::string(what) + "=\"" + colour(c) + "\"";
    if (c.a != 255) s += std::string(" ") + what + "-opacity=\"" + num(c.a / 255.0) + "\"";
    return s;
}

std::string escape(const std::string& text) {
    std::string out;
    for (char ch : text) {
        switch (ch) {
            case '&': out += "&amp;"; break;
            case '<': out += "&lt;"; break;
            case '>': out += "&gt;"; break;
            case '"': out += "&quot;"; break;
            case '\'': out += "&apos;"; break;
            default: out += ch;
        }
    }
    return out;
}

void svg_item(std::ostringstream& o, const DrawLine& l) {
    o << "<polyline class=\"" << role_name(l.role) << "\" points=\"";
    for (std::size_t k = 0; k < l.points.size(); ++k)
        o << (k ? " " : "") << num(l.points[k].x) << "," << num(l.points[k].y);
    o << "\" fill=\"none\" " << paint("stroke", l.colour) << " stroke-width=\"" << num(l.width)
      << "\" stroke-linecap=\"" << (l.round_caps ? "round" : "butt") << "\" stroke-linejoin=\"round\"";
    if (l.dash > 0)
        o << " stroke-dasharray=\"" << num(l.dash) << " " << num(l.dash) << "\" stroke-dashoffset=\""
          << num(l.dash_offset) << "\"";
    o << "/>\n";
}

void svg_item(std::ostringstream& o, const DrawDisk& d) {
    // The Canvas's outline lies inside the radius; an SVG stroke is centred on the circle.
    const bool edge = d.edge_width > 0;
    o << "<circle class=\"" << role_name(d.role) << "\" cx=\"" << num(d.centre.x) << "\" cy=\"" << num(d.centre.y)
      << "\" r=\"" << num(edge ? d.radius - 0.5f * d.edge_width : d.radius) << "\" " << paint("fill", d.fill);
    if (edge) o << " " << paint("stroke", d.edge) << " stroke-width=\"" << num(d.edge_width) << "\"";
    o << "/>\n";
}

void svg_item(std::ostringstream& o, const DrawRect& r) {
    o << "<rect class=\"" << role_name(r.role) << "\" x=\"" << num(std::min(r.x0, r.x1)) << "\" y=\""
      << num(std::min(r.y0, r.y1)) << "\" width=\"" << num(std::fabs(r.x1 - r.x0)) << "\" height=\""
      << num(std::fabs(r.y1 - r.y0)) << "\" " << paint("fill", r.colour) << "/>\n";
}

void svg_item(std::ostringstream& o, const DrawText& t) {
    // The same anchor and baseline as Canvas::text (whole pixels); text-anchor does the
    // horizontal alignment, so a viewer with a slightly different font still centres it.
    const float ax = std::round(t.anchor.x), ay = std::round(t.anchor.y);
    const float oy = std::round(t.v == Align::Start    ? t.ascent
                                : t.v == Align::Centre ? 0.5f * (t.ascent - t.descent)
                                                       : -t.descent);
    const char* anchor = t.h == Align::Start ? "start" : t.h == Align::Centre ? "middle" : "end";
    o << "<text class=\"" << role_name(t.role) << "\" x=\"" << num(ax) << "\" y=\"" << num(ay + oy)
      << "\" xml:space=\"preserve\" font-size=\"" << num(std::round(t.size)) << "\" text-anchor=\"" << anchor << "\" "
      << paint("fill", t.colour);
    if (t.angle != 0) o << " transform=\"rotate(" << num(-t.angle) << " " << num(ax) << " " << num(ay) << ")\"";
    o << ">";
    if (t.runs.size() == 1 && t.runs[0].shift == 0) {
        o << escape(t.runs[0].text);
    } else {
        float rise = 0;  // dy is relative: each run moves from the last one's baseline
        for (const auto& r : t.runs) {
            const float want = std::round(run_rise(r, t.size));
            o << "<tspan";
            if (r.shift != 0) o << " class=\"" << (r.shift < 0 ? "sub" : "sup") << "\"";
            o << " font-size=\"" << num(std::round(run_size(r, t.size))) << "\"";
            if (want != rise) o << " dy=\"" << num(want - rise) << "\"";
            o << ">" << escape(r.text) << "</tspan>";
            rise = want;
        }
    }
    o << "</text>\n";
}

}  // namespace

void draw_plot(Canvas& canvas, const PlotDrawing& d, Image& out) {
    canvas.begin(d.width, d.height, d.background, Antialias::Smooth);
    for (const auto& item : d.items) std::visit(RasterItem{canvas}, item);
    canvas.end(out);
}

std::string plot_svg(const PlotDrawing& d) {
    std::ostringstream o;
    o << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      << "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"" << d.width << "\" height=\""
      << d.height << "\" viewBox=\"0 0 " << d.width << " " << d.height << "\" font-family=\""
      << escape(d.font_family) << ", sans-serif\">\n"
      << "<rect class=\"page\" width=\"" << d.width << "\" height=\"" << d.height << "\" "
      << paint("fill", d.background) << "/>\n";
    // Within a layer the Canvas draws disks, then segments (lines and rectangles), then text;
    // SVG paints in document order, so each layer is written in that order.
    auto write_layer = [&](std::size_t from, std::size_t to) {
        o << "<g>\n";
        for (std::size_t k = from; k < to; ++k)
            if (auto* p = std::get_if<DrawDisk>(&d.items[k])) svg_item(o, *p);
        for (std::size_t k = from; k < to; ++k) {
            if (auto* p = std::get_if<DrawLine>(&d.items[k])) svg_item(o, *p);
            if (auto* p = std::get_if<DrawRect>(&d.items[k])) svg_item(o, *p);
        }
        for (std::size_t k = from; k < to; ++k)
            if (auto* p = std::get_if<DrawText>(&d.items[k])) svg_item(o, *p);
        o << "</g>\n";
    };
    std::size_t from = 0;
    for (std::size_t k = 0; k <= d.items.size(); ++k)
        if (k == d.items.size() || std::holds_alternative<DrawLayer>(d.items[k])) {
            if (k > from) write_layer(from, k);
            from = k + 1;
        }
    o << "</svg>\n";
    return o.str();
}

void render_plot(Canvas& canvas, const PlotSpec& spec, Image& out) { draw_plot(canvas, layout_plot(canvas, spec), out); }

}  // namespace impulse::render
