#include "disk_renderer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace impulse::render {

namespace {
// Margin around the scene's bounds, in disk diameters: room for the wall strokes.
constexpr double kMargin = 0.6;
int round_up_even(double x) {
    const int n = static_cast<int>(std::ceil(x - 1e-9));
    return std::max(2, n + (n & 1));
}
}  // namespace

namespace {
double sieve_length(const SceneView& v) {
    for (const Wall& w : v.walls)
        if (w.kind == WallKind::Sieve) return w.length;
    return 0;
}
}  // namespace

float label_font_size(int height) { return std::max(10.0f, static_cast<float>(height) / 64.0f); }

float label_band_height(const SceneView& v, const FrameStyle& style, int height) {
    if (!style.show_time) return 0;
    const int rows = sieve_length(v) > 0 ? 3 : 2;
    const float band = label_font_size(height) * (1.5f * static_cast<float>(rows) + 0.4f);
    return band <= 0.25f * static_cast<float>(height) ? std::ceil(band) : 0.0f;
}

void frame_size(const SceneView& v, const FrameStyle& style, int& width, int& height) {
    height = round_up_even(style.height);
    if (style.width > 0) {
        width = round_up_even(style.width);
        return;
    }
    const double m = 2 * kMargin * v.diameter;
    const double aspect = (v.hi.x() - v.lo.x() + m) / (v.hi.y() - v.lo.y() + m);
    width = round_up_even((static_cast<double>(height) - label_band_height(v, style, height)) * aspect);
}

DiskRenderer::DiskRenderer(SceneView view, FrameStyle style) : view_(std::move(view)), style_(style) {
    frame_size(view_, style_, width_, height_);
    band_ = label_band_height(view_, style_, height_);
    opening_ = sieve_length(view_) / view_.diameter;
    const double m = kMargin * view_.diameter;
    const double lx = view_.hi.x() - view_.lo.x() + 2 * m, ly = view_.hi.y() - view_.lo.y() + 2 * m;
    const double scene_h = static_cast<double>(height_) - band_;
    scale_ = std::min(width_ / lx, scene_h / ly);
    // Centre the scene below the band; world y up becomes pixel y down.
    x0_ = 0.5 * (width_ - scale_ * (view_.hi.x() - view_.lo.x())) - scale_ * view_.lo.x();
    y0_ = band_ + 0.5 * (scene_h + scale_ * (view_.hi.y() - view_.lo.y())) + scale_ * view_.lo.y();
}

P2 DiskRenderer::to_pixels(const Vec2& r) const {
    return {static_cast<float>(x0_ + scale_ * r.x()), static_cast<float>(y0_ - scale_ * r.y())};
}

Rgba viridis(double t) {
    static constexpr std::uint8_t k[9][3] = {{68, 1, 84},    {71, 44, 122},  {59, 81, 139},
                                             {44, 113, 142}, {33, 144, 141}, {39, 173, 129},
                                             {92, 200, 99},  {170, 220, 50}, {253, 231, 37}};
    t = std::clamp(std::isfinite(t) ? t : 0.0, 0.0, 1.0) * 8;
    const int i = std::min(7, static_cast<int>(t));
    const double f = t - i;
    auto mix = [&](int c) {
        return static_cast<std::uint8_t>(std::lround(k[i][c] + f * (k[i + 1][c] - k[i][c])));
    };
    return {mix(0), mix(1), mix(2), 255};
}

Rgba DiskRenderer::colour_of(const Snapshot& s, std::size_t i) const {
    const DiskClass c = i < s.classes.size() ? s.classes[i] : DiskClass::Rare;
    switch (style_.colour_by) {
        case ColourBy::Class:
            return c == DiskClass::Frequent ? kFrequent : kRare;
        case ColourBy::Speed: {
            const double top = style_.colour_max > 0 ? style_.colour_max : 4.0;
            const double v = i < s.velocities.size() ? s.velocities[i].norm() : 0.0;
            return viridis(v / (top * view_.speed_scale));
        }
        case ColourBy::Impulse: {
            const double top = style_.colour_max > 0 ? style_.colour_max : 3.0;
            const double imp = i < s.last_impulse.size() ? s.last_impulse[i] : 0.0;
            return viridis(imp / (top * view_.mean_impulse));
        }
    }
    return kRare;
}

// The legend row: the two classes' disks and names, or the colour scale as a horizontal bar
// from 0 to its top value with the quantity it shows.
void DiskRenderer::legend(Canvas& canvas, float x, float y, float font) const {
    const float mid = y + 0.5f * font, r = 0.42f * font, gap = font;
    if (style_.colour_by == ColourBy::Class) {
        canvas.disk({x + r, mid}, r, kFrequent, kFrequentEdge, 1);
        x += 2 * r + 0.3f * font;
        x += canvas.text("frequent collider", {x, mid}, font, kWall, Align::Start, Align::Centre) + gap;
        canvas.disk({x + r, mid}, r, kRare, kRareEdge, 1);
        x += 2 * r + 0.3f * font;
        canvas.text("rare", {x, mid}, font, kWall, Align::Start, Align::Centre);
        return;
    }
    const bool speed = style_.colour_by == ColourBy::Speed;
    const double top_value = style_.colour_max > 0 ? style_.colour_max : speed ? 4.0 : 3.0;
    char label[32];
    std::snprintf(label, sizeof label, "%g", top_value);
    x += canvas.text(speed ? "speed / √(gd)" : "last impulse / ⟨I⟩", {x, mid}, font, kWall, Align::Start,
                     Align::Centre) + 0.6f * font;
    x += canvas.text("0", {x, mid}, font, kWall, Align::Start, Align::Centre) + 0.3f * font;
    const float right_label = canvas.text_width(label, font) + 0.3f * font;
    const float bar_w = std::max(4 * font, static_cast<float>(width_) - x - right_label - 0.5f * font);
    const int steps = 64;
    for (int k = 0; k < steps; ++k) {
        const float x0 = x + bar_w * static_cast<float>(k) / steps, x1 = x + bar_w * static_cast<float>(k + 1) / steps;
        canvas.rect(x0, mid - 0.4f * font, x1 + 0.5f, mid + 0.4f * font, viridis((k + 0.5) / steps));
    }
    canvas.text(label, {x + bar_w + 0.3f * font, mid}, font, kWall, Align::Start, Align::Centre);
}

// The band above the scene: row 1 the time, row 2 (a hopper) the opening and v_f measured so
// far (left out until the flow observer has measured a window), row 3 the legend; a thin rule
// below it separates it from the scene.
void DiskRenderer::label_band(Canvas& canvas, const Snapshot& s) const {
    const float font = label_font_size(height_), pad = 0.4f * font, row = 1.5f * font;
    float y = pad;
    char label[128];
    std::snprintf(label, sizeof label, "t = %.1f   event %lld", s.t, static_cast<long long>(s.event));
    canvas.text(label, {pad, y}, font, kWall);
    y += row;
    if (opening_ > 0) {
        const int n = std::snprintf(label, sizeof label, "opening %g d", std::round(opening_ * 100) / 100);
        if (std::isfinite(s.flow_velocity) && n > 0)
            std::snprintf(label + n, sizeof label - n, "   v_f = %.2f √(gd)", s.flow_velocity / view_.speed_scale);
        canvas.text(label, {pad, y}, font, kWall);
        y += row;
    }
    legend(canvas, pad, y, font);
    canvas.segment({0, band_ - 0.5f}, {static_cast<float>(width_), band_ - 0.5f}, 1, Rgba{190, 190, 190, 255}, false);
}

void DiskRenderer::draw(Canvas& canvas, const Snapshot& s, Image& out) {
    draw_only(canvas, s);
    canvas.end(out);
}

void DiskRenderer::draw_only(Canvas& canvas, const Snapshot& s) {
    canvas.begin(width_, height_, kBackground, style_.antialias);
    const float r = static_cast<float>(scale_ * s.radius);
    const float edge = std::clamp(r * 0.12f, 0.0f, 2.0f);
    for (std::size_t i = 0; i < s.positions.size(); ++i) {
        const DiskClass c = i < s.classes.size() ? s.classes[i] : DiskClass::Rare;
        if (c == DiskClass::Parked) continue;  // waiting below the sieve for re-injection
        const Rgba fill = colour_of(s, i);
        const Rgba e = style_.colour_by != ColourBy::Class ? Rgba{60, 60, 60, 255}
                       : c == DiskClass::Frequent          ? kFrequentEdge
                                                           : kRareEdge;
        canvas.disk(to_pixels(s.positions[i]), r, fill, e, r > 3 ? edge : 0.0f);
    }
    canvas.layer();
    const float stroke = std::max(1.5f, static_cast<float>(scale_ * 0.12));
    if (view_.periodic) {  // a box: its periodic boundary as a thin grey outline
        const P2 a = to_pixels(view_.lo), b = to_pixels(view_.hi);
        const Rgba grey{150, 150, 150, 255};
        canvas.segment({a.x, a.y}, {b.x, a.y}, 1, grey, false);
        canvas.segment({b.x, a.y}, {b.x, b.y}, 1, grey, false);
        canvas.segment({b.x, b.y}, {a.x, b.y}, 1, grey, false);
        canvas.segment({a.x, b.y}, {a.x, a.y}, 1, grey, false);
    }
    for (const Wall& w : view_.walls) {
        const bool sieve = w.kind == WallKind::Sieve;
        if (!sieve) {
            canvas.segment(to_pixels(w.p0), to_pixels(w.p1), stroke, kWall);
            continue;
        }
        // The sieve dashed: it lets disks through as often as it reflects them.
        const int dashes = std::max(3, static_cast<int>(w.length / (0.5 * view_.diameter)));
        for (int k = 0; k < dashes; k += 2) {
            const Vec2 a = w.p0 + (w.p1 - w.p0) * (static_cast<double>(k) / dashes);
            const Vec2 b = w.p0 + (w.p1 - w.p0) * (static_cast<double>(k + 1) / dashes);
            canvas.segment(to_pixels(a), to_pixels(b), stroke, kSieve, false);
        }
    }
    if (band_ > 0) {
        canvas.layer();
        label_band(canvas, s);
    }
}

}  // namespace impulse::render
