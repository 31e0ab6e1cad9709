// Plots drawn by the renderer itself: linear or logarithmic axes with ticks, tick labels, axis
// titles, a legend, curves, markers and error bars, and an optional inset. Used for impulse.png
// (semi-log P(I)), clusters.png (S P(S)), the sweep's ratio plot and the paper's figures.
#pragma once
#include <limits>
#include <memory>
#include <string>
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

struct PlotSpec {
    std::string title;
    Axis x, y;
    std::vector<Series> series;
    std::vector<std::string> notes;  // lines of text under the legend (e.g. fitted values)
    Corner legend = Corner::TopRight;
    int width = 1000, height = 700;
    std::shared_ptr<PlotSpec> inset;   // drawn inside the plot area
    float inset_x0 = 0.55f, inset_y0 = 0.08f, inset_x1 = 0.95f, inset_y1 = 0.5f;  // fractions of the plot area
};

// Renders the plot into `out` (size spec.width x spec.height). Throws RenderError when the
// spec has nothing drawable (every series empty) so that an empty plot never passes silently.
void render_plot(Canvas& canvas, const PlotSpec& spec, Image& out);

// Tick positions (exposed for tests): "nice" steps 1, 2, 5 x 10^k for linear axes, whole decades
// for log axes.
std::vector<double> linear_ticks(double lo, double hi, int target = 6);
std::vector<double> log_ticks(double lo, double hi);
std::string tick_label(double v, double step, bool log);

// Colours for several series (matplotlib's tab10 order).
Rgba series_colour(int k);

}  // namespace impulse::render
