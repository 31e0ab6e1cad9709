// Plots drawn by the renderer itself: linear or logarithmic axes with ticks, tick labels, axis
// titles, a legend, curves, markers and error bars, and insets. Used for impulse.png
// (semi-log P(I)), clusters.png (S P(S)), the sweep's ratio plot and the paper's figures.
//
// One layout pass (layout_plot) turns a PlotSpec into a PlotDrawing: a list of primitives in
// pixel coordinates (polylines with an optional dash, disks, rectangles, text with size and
// anchor). Two backends draw that same list: the raster Canvas (PNG) and an SVG writer, so the
// vector file is the same figure as the PNG without a second copy of the layout.
//
// Text in labels is lightly marked up: "_x" sets x as a subscript up to a space or one of
// ( ) , / _ ^ (or "_{x y}" up to the closing brace), "^x" / "^{x}" likewise as a superscript, so
// "P(I_peak)" prints I with a subscript "peak" and a log axis labels its decades "10^{−3}".
// "\_" and "\^" print the mark itself (literal_label escapes a text so, e.g. a scene key).
#pragma once
#include <limits>
#include <memory>
#include <string>
#include <variant>
#include <vector>

#include "canvas.h"

namespace impulse::render {

struct Series {
    std::string label;  // empty: not in the legend
    std::vector<double> x, y;
    std::vector<double> y_error;  // empty, or one per point: error bars of +-y_error
    Rgba colour{31, 119, 180, 255};
    bool line = true;
    bool markers = false;
    bool dashed = false;
    float width = 2.5f;  // line width, pixels at the reference height of 700
};

struct Axis {
    std::string title;
    bool log = false;
    // Range; NaN: from the data (log axes to whole decades).
    double lo = std::numeric_limits<double>::quiet_NaN();
    double hi = std::numeric_limits<double>::quiet_NaN();
};

enum class Corner : std::uint8_t { TopRight, TopLeft, BottomRight, BottomLeft };

struct PlotSpec;
// A plot drawn inside another's plot area, over its curves and under its legend, in the box
// x0..x1, y0..y1 given in fractions of that area (x from the left, y from the top).
struct Inset {
    std::shared_ptr<PlotSpec> spec;
    float x0 = 0.55f, y0 = 0.08f, x1 = 0.95f, y1 = 0.5f;
};

struct PlotSpec {
    std::string title;
    Axis x, y;
    std::vector<Series> series;
    std::vector<std::string> notes;  // lines of text under the legend (e.g. fitted values)
    Corner legend = Corner::TopRight;
    int width = 1000, height = 700;
    std::vector<Inset> insets;  // drawn in order, each over the one before
};

// What a primitive is part of: SVG elements carry it as their class, and tests count by it.
enum class Role : std::uint8_t {
    Background, Grid, Tick, Frame, Title, TickLabelX, TickLabelY, AxisTitle, Curve, ErrorBar, Marker,
    Legend, Swatch, LegendText, Note
};
const char* role_name(Role r);

// A polyline; dash > 0: on for `dash` pixels, off for `dash`, starting `dash_offset` pixels into
// the pattern (so a curve broken by clipping keeps its phase).
struct DrawLine {
    Role role;
    std::vector<P2> points;
    float width;
    Rgba colour;
    bool round_caps = true;
    float dash = 0, dash_offset = 0;
};
struct DrawDisk {
    Role role;
    P2 centre;
    float radius;  // outer radius, outline included
    Rgba fill, edge;
    float edge_width;
};
struct DrawRect {
    Role role;
    float x0, y0, x1, y1;
    Rgba colour;
};
// Text at `anchor`, aligned about it like Canvas::text; `runs` is the parsed markup, and
// width/ascent/descent the font's metrics at `size` (measured once at layout, so both backends
// place the text identically).
struct TextRun {
    std::string text;
    int shift = 0;  // 0 normal, -1 subscript, +1 superscript
};
struct DrawText {
    Role role;
    std::string source;  // the label as given, markup included
    std::vector<TextRun> runs;
    P2 anchor;
    float size;
    Rgba colour;
    Align h = Align::Start, v = Align::Start;
    float angle = 0;
    float width = 0, ascent = 0, descent = 0;
};
// Later layers draw over earlier ones; within a layer disks, then lines and rectangles, then text
// (the Canvas's order, which the SVG writer follows).
struct DrawLayer {};
using DrawItem = std::variant<DrawLayer, DrawLine, DrawDisk, DrawRect, DrawText>;

struct PlotDrawing {
    int width = 0, height = 0;
    Rgba background{255, 255, 255, 255};
    std::vector<DrawItem> items;
    std::string font_family;  // of the font the layout measured text with
};

// Lays the plot out; `canvas` only measures text (its font). Throws RenderError when the spec has
// nothing drawable (every series empty) so that an empty plot never passes silently.
PlotDrawing layout_plot(Canvas& canvas, const PlotSpec& spec);
// Draws a layout into `out` (size drawing.width x drawing.height).
void draw_plot(Canvas& canvas, const PlotDrawing& drawing, Image& out);
// The same layout as an SVG 1.1 document (text as <text>, in the layout's font family).
std::string plot_svg(const PlotDrawing& drawing);
// layout_plot then draw_plot.
void render_plot(Canvas& canvas, const PlotSpec& spec, Image& out);

// Label markup to runs (see the top of this file). Plain text is one run.
std::vector<TextRun> text_runs(const std::string& label);
// `text` as a label that prints as it is: each '_' and '^' escaped.
std::string literal_label(const std::string& text);
// Size and baseline offset (pixels, down positive) of a run at text size `size`.
float run_size(const TextRun& r, float size);
float run_rise(const TextRun& r, float size);

// Tick positions (exposed for tests): "nice" steps 1, 2, 5 x 10^k for linear axes, whole decades
// for log axes. Log-axis labels are all "10^{k}" (k with a real minus sign), linear ones plain
// numbers with the decimals the step needs.
std::vector<double> linear_ticks(double lo, double hi, int target = 6);
std::vector<double> log_ticks(double lo, double hi);
std::string tick_label(double v, double step, bool log);

// Colours for several series (matplotlib's tab10 order).
Rgba series_colour(int k);

}  // namespace impulse::render
