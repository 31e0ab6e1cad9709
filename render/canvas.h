// Canvas: the one drawing surface of the renderer. Disks, thick segments, rectangles and text in
// pixel coordinates (origin top-left, y down), batched and drawn by the embedded GLSL programs
// into a framebuffer object of any size, then read back as an Image. Snapshot frames
// (disk_renderer) and plots (plot) are both drawn through it, so they share antialiasing and text.
//
// Needs a current GlContext on the calling thread; one Canvas per thread.
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "image.h"

namespace impulse::render {

struct Rgba {
    std::uint8_t r = 0, g = 0, b = 0, a = 255;
};

// How edges are smoothed. Smooth: analytic coverage, a one-pixel ramp (the default: free on the
// CPU rasteriser). None: hard edges. Msaa4: hard edges at 4 samples per pixel, resolved.
enum class Antialias : std::uint8_t { None, Smooth, Msaa4 };

enum class Align : std::uint8_t { Start, Centre, End };

struct P2 {
    float x = 0, y = 0;
};

// A piece of a label with its own size and baseline (down positive, pixels): subscripts and
// superscripts are pieces smaller and shifted.
struct TextSpan {
    std::string utf8;
    float size_px = 0;
    float rise_px = 0;
};

class Font;

class Canvas {
public:
    Canvas();  // compiles the programs; throws RenderError
    ~Canvas();
    Canvas(const Canvas&) = delete;
    Canvas& operator=(const Canvas&) = delete;

    // Starts a frame: clears the batches, sizes the framebuffer.
    void begin(int width, int height, Rgba background, Antialias aa = Antialias::Smooth);
    int width() const { return width_; }
    int height() const { return height_; }

    void disk(P2 centre, float radius, Rgba fill, Rgba edge = {}, float edge_width = 0);
    void segment(P2 a, P2 b, float width, Rgba colour, bool round_caps = true);
    void rect(float x0, float y0, float x1, float y1, Rgba colour);
    // Text at `anchor`, aligned horizontally (h) and vertically (v: Start = top) about it;
    // angle in degrees counter-clockwise (90 for a y-axis title). Returns the advance width.
    float text(const std::string& utf8, P2 anchor, float size_px, Rgba colour,
               Align h = Align::Start, Align v = Align::Start, float angle_deg = 0);
    float text_width(const std::string& utf8, float size_px);
    // The same for a label of several pieces set one after another; vertical alignment is by the
    // font's ascender and descender at `size_px` (the label's main size).
    float text(const std::vector<TextSpan>& spans, P2 anchor, float size_px, Rgba colour,
               Align h = Align::Start, Align v = Align::Start, float angle_deg = 0);
    float text_width(const std::vector<TextSpan>& spans);
    // Metrics of the font the text is drawn in (sizes rounded to whole pixels, as drawn).
    float font_ascender(float size_px);
    float font_descender(float size_px);
    const std::string& font_family();

    // Draws the batches in order: disks, then segments, then text (text stays readable over
    // curves); `layer()` closes a layer so later primitives draw over earlier ones.
    void layer();
    // Renders and reads back into `out` (resized as needed).
    void end(Image& out);
    Image end() {
        Image i;
        end(i);
        return i;
    }

private:
    Font& font();  // loaded on first use
    struct Gl;
    std::unique_ptr<Gl> gl_;
    std::unique_ptr<Font> font_;
    int width_ = 0, height_ = 0;
    Rgba background_;
    Antialias aa_ = Antialias::Smooth;
    struct DiskInstance {
        float cx, cy, r, edge;
        std::uint8_t fill[4], edge_colour[4];
    };
    struct SegmentInstance {
        float x0, y0, x1, y1, half_width, butt;
        std::uint8_t colour[4];
    };
    struct GlyphVertex {
        float x, y, u, v;
        std::uint8_t colour[4];
    };
    struct Layer {
        std::vector<DiskInstance> disks;
        std::vector<SegmentInstance> segments;
        std::vector<GlyphVertex> glyphs;
    };
    std::vector<Layer> layers_;
    std::size_t used_ = 0;  // layers in use this frame (kept allocated between frames)
    Layer& current() { return layers_[used_ - 1]; }
};

}  // namespace impulse::render
