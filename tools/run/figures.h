// The plots impulse writes, built from results into PlotSpecs for render/plot: P(I) of a run
// (impulse.png), S P(S) with the fitted S_max (clusters.png), and the sweep's ratio against
// flow velocity. `paper` composes its figures from the same builders.
#pragma once
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "observe/measurements.h"
#include "plot.h"

namespace impulse::cli {

// P(I) against I/<I>, semi-log: all, frequent and rare collisions (parts normalised by the count
// of all, so all = frequent + rare + mixed), with I_min marked.
render::PlotSpec impulse_plot(const MeasureResults& m, double i_min, const std::string& title);
// The small-I region on a logarithmic I axis, from I_min / 3 to <I>, with I_min as a dashed
// line: the part at I <= <I> of each series (colour, dash and width kept, no labels), for an inset
// of a P(I) figure. Null when no series has a point there or i_min is not positive.
std::shared_ptr<render::PlotSpec> small_impulse_view(const std::vector<render::Series>& series, double i_min);
// S P(S) against S, semi-log, with exp(-S/S_max) through the data (P(S) ~ exp(-S/S_max)/S).
render::PlotSpec cluster_plot(const MeasureResults& m, const std::string& title);

// The ratio P(I_peak)/P(I_min) against flow velocity with error bars, and a weighted straight
// line through the points extended down to ratio 1 (the paper: "extrapolating to small flow
// velocities indicates that this ratio becomes one at a non-zero flow rate").
struct RatioPoint {
    double v_f = 0, v_error = 0, ratio = 0, ratio_error = 0;
};
struct RatioFit {
    double slope = 0, intercept = 0;  // ratio = intercept + slope v_f
    double v_at_one = 0;              // where the line reaches ratio 1 (NaN when it never does)
    double v_at_one_error = 0;        // from the fit's covariance
    bool ok = false;                  // at least two points with errors
};
RatioFit fit_ratio(const std::vector<RatioPoint>& points);
render::PlotSpec ratio_plot(const std::vector<RatioPoint>& points, const std::string& title);
// The same for groups of points (a sweep over several keys: one group per value of the keys after
// the first), each group's points and fit in its own colour, its label (plot markup) in the
// legend. One group is ratio_plot.
struct RatioGroup {
    std::string label;
    std::vector<RatioPoint> points;
};
render::PlotSpec ratio_groups_plot(const std::vector<RatioGroup>& groups, const std::string& title);

// Several P(I) curves (e.g. one per flow velocity) on one semi-log plot.
struct ImpulseCurve {
    std::string label;
    std::vector<double> i, p;  // bin centres in units of <I>, density
};
render::PlotSpec impulse_family_plot(const std::vector<ImpulseCurve>& curves, const std::string& title);
// One curve as a series (label and points; colour and width left at their defaults). Empty bins
// break the curve (NaN) rather than being bridged by a line.
render::Series impulse_series(const ImpulseCurve& curve);

// S P(S) of several runs, each with its fitted exp(-S/S_max).
struct ClusterCurve {
    std::string label;
    std::vector<std::int64_t> count;  // index S (0 unused)
    double s_max = 0, s_max_error = 0;
};
render::PlotSpec cluster_family_plot(const std::vector<ClusterCurve>& curves, const std::string& title);
// The bins S P(S) is shown in: single sizes up to 10, then bins widening with S (2 to 20, 5 to 50,
// 10 beyond): large clusters are rare, and single-count sizes would scatter the tail. Bins
// without clusters are left out.
struct ClusterBin {
    double centre = 0;  // the mean S of the bin's clusters
    double sp = 0;      // S P(S) there
    double count = 0;   // clusters in the bin
};
std::vector<ClusterBin> cluster_bins(const std::vector<std::int64_t>& count);

// Renders specs into PNG files in a fresh GL context on the calling thread, and each as SVG beside
// its PNG (NAME.svg next to NAME.png). Throws RenderError.
void write_plots(const std::vector<std::pair<render::PlotSpec, std::filesystem::path>>& plots);

}  // namespace impulse::cli
