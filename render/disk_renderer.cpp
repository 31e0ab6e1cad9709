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

void frame_size(const SceneView& v, const FrameStyle& style, int& width, int& height) {
    height = round_up_even(style.height);
    if (style.width > 0) {
        width = round_up_even(style.width);
        return;
    }
    const double m = 2 * kMargin * v.diameter;
    const double aspect = (v.hi.x() - v.lo.x() + m) / (v.hi.y() - v.lo.y() + m);
    width = round_up_even(height * aspect);
}

DiskRenderer::DiskRenderer(SceneView view, FrameStyle style) : view_(std::move(view)), style_(style) {
    frame_size(view_, style_, width_, height_);
    const double m = kMargin * view_.diameter;
    const double lx = view_.hi.x() - view_.lo.x() + 2 * m, ly = view_.hi.y() - view_.lo.y() + 2 * m;
    scale_ = std::min(width_ / lx, height_ / ly);
    // Centre the scene; world y up becomes pixel y down.
    x0_ = 0.5 * (width_ - scale_ * (view_.hi.x() - view_.lo.x())) - scale_ * view_.lo.x();
    y0_ = 0.5 * (height_ + scale_ * (view_.hi.y() - view_.lo.y())) + scale_ * view_.lo.y();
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

void DiskRenderer::colour_bar(Canvas& canvas) const {
    const float w = static_cast<float>(width_), h = static_cast<float>(height_);
    const float font = std::max(10.0f, h / 64.0f), pad = font * 0.4f;
    const bool speed = style_.colour_by == ColourBy::Speed;
    const double top_value = style_.colour_max > 0 ? style_.colour_max : speed ? 4.0 : 3.0;
    const std::string title = speed ? "speed / √(gd)" : "impulse / ⟨I⟩";
    const float bar_w = std::max(6.0f, font * 0.8f), bar_h = h * 0.2f;
    const float label_w = canvas.text_width("0.00", font);
    const float x1 = w - 2 * pad - label_w - 4, x0 = x1 - bar_w, top = 3.2f * font;
    // A white panel keeps the bar readable over the disks.
    const float panel_x0 = std::min(x0, w - canvas.text_width(title, font) - 2 * pad) - pad;
    canvas.rect(panel_x0, top - 1.6f * font, w, top + bar_h + font, Rgba{255, 255, 255, 220});
    canvas.layer();
    const int steps = 64;
    for (int k = 0; k < steps; ++k) {
        const float y0 = top + bar_h * (1 - static_cast<float>(k + 1) / steps);
        const float y1 = top + bar_h * (1 - static_cast<float>(k) / steps);
        canvas.rect(x0, y0, x1, y1 + 0.5f, viridis((k + 0.5) / steps));
    }
    canvas.layer();
    char label[32];
    for (int k = 0; k <= 2; ++k) {
        std::snprintf(label, sizeof label, "%g", top_value * k / 2);
        const float y = top + bar_h * (1 - static_cast<float>(k) / 2);
        canvas.segment({x1, y}, {x1 + 4, y}, 1, kWall, false);
        canvas.text(label, {x1 + 6, y}, font, kWall, Align::Start, Align::Centre);
    }
    canvas.text(title, {w - pad, top - 0.5f * font}, font, kWall, Align::End, Align::End);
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
    if (style_.colour_by != ColourBy::Class) colour_bar(canvas);
    if (style_.show_time) {
        char label[96];
        std::snprintf(label, sizeof label, "t = %.1f   event %lld", s.t, static_cast<long long>(s.event));
        const float font = std::max(10.0f, static_cast<float>(height_) / 64.0f);
        const float pad = font * 0.3f;
        canvas.layer();
        canvas.rect(0, 0, canvas.text_width(label, font) + 4 * pad, font * 1.4f + 2 * pad, Rgba{255, 255, 255, 200});
        canvas.layer();
        canvas.text(label, {2 * pad, pad}, font, kWall);
    }
}

}  // namespace impulse::render
