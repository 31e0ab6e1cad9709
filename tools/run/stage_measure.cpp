#include "run/stages.h"

#include <cmath>
#include <cstdio>
#include <iostream>

#include "analysis/speed_fit.h"
#include "run/figures.h"

namespace impulse::cli {

// CSV of one or more histograms sharing bins: a header row, then one row per bin.
std::string histogram_csv(const std::string& x_name, const std::vector<std::string>& names,
                          const std::vector<const Histogram*>& h) {
    std::string out = x_name;
    for (const auto& n : names) out += ",count_" + n + ",p_" + n + ",err_" + n;
    out += "\n";
    const std::size_t bins = h.front()->centre.size();
    for (std::size_t k = 0; k < bins; ++k) {
        out += format_double(h.front()->centre[k]);
        for (const Histogram* x : h) {
            const bool have = k < x->count.size();
            out += "," + (have ? format_double(x->count[k]) : std::string("0")) + "," +
                   (have ? format_double(x->density[k]) : std::string("0")) + "," +
                   (have ? format_double(x->error[k]) : std::string("0"));
        }
        out += "\n";
    }
    return out;
}

// impulse.csv, impulse_wall.csv, velocity.csv, clusters.csv and the summary keys.
// A file that cannot be written (a full disk) does not stop the others: the first failure goes
// into `error`.
void write_measurements(const MeasureResults& m, const SceneDef& scene,
                        const std::filesystem::path& out, Json& s, std::string& error) {
    auto write_file = [&](const std::filesystem::path& path, const std::string& content) {
        try {
            write_file_atomic(path, content);
        } catch (const std::exception& e) {
            if (error.empty()) error = e.what();
        }
    };
    if (scene.analysis.impulses) {
        if (!m.p_all.centre.empty())
            write_file(out / "impulse.csv",
                              histogram_csv("i", {"all", "frequent", "rare", "mixed"},
                                            {&m.p_all, &m.p_frequent, &m.p_rare, &m.p_mixed}));
        if (!m.p_wall.centre.empty())
            write_file(out / "impulse_wall.csv", histogram_csv("i", {"wall"}, {&m.p_wall}));
        if (!m.p_every.centre.empty())
            write_file(out / "impulse_every.csv", histogram_csv("i", {"every"}, {&m.p_every}));
        if (!m.speed_all.centre.empty())
            write_file(out / "velocity.csv",
                              histogram_csv("v", {"all", "rare_on_frequent"},
                                            {&m.speed_all, &m.speed_rare_on_frequent}));
        s.add("mean_impulse", m.mean_impulse)
            .add("mean_impulse_error", m.mean_impulse_error)
            .add("impulse_collisions", m.disk_collisions)
            .add("zero_impulses", m.zero_impulses)
            .add("ratio_peak_min", m.ratio.value)
            .add("ratio_error", m.ratio.error)
            .add("ratio_error_converged", m.ratio.error_plateau)
            .add("ratio_error_block", m.ratio.error_block)
            .add("i_peak", m.ratio.i_peak)
            .add("small_impulse_slope", m.small_slope)
            .add("small_impulse_slope_error", m.small_slope_error)
            .add("ratio_peak_min_frequent", m.ratio_frequent.value)
            .add("ratio_peak_min_rare", m.ratio_rare.value)
            .add("mean_wall_impulse", m.mean_wall_impulse)
            .add("mean_approach_speed", m.mean_speed);
        Json below;
        const char* names[4] = {"1e-3", "1e-6", "1e-9", "1e-12"};
        for (int k = 0; k < 4; ++k) below.add(names[k], m.fraction_below[k]);
        s.add("impulse_fraction_below", below);
        Json fit;
        fit.add("v0", m.fit_v0).add("s", m.fit_s).add("v_star", m.fit_v_star)
            .add("data", m.fit_on_rare_on_frequent ? "rare_on_frequent" : "all");
        s.add("speed_fit", fit);
        if (m.disk_collisions == 0)  // nothing measured (a run that ended in its discard): null, not 0
            s.set_null({"mean_impulse", "mean_impulse_error", "ratio_peak_min", "ratio_error", "i_peak", "small_impulse_slope",
                        "small_impulse_slope_error", "ratio_peak_min_frequent", "ratio_peak_min_rare", "mean_wall_impulse",
                        "mean_approach_speed", "impulse_fraction_below", "speed_fit"});
        // Not measured either: an error too few samples gave none (0), a ratio without P(I_min), a
        // slope without an impulse in its range.
        if (!(m.mean_impulse_error > 0)) s.set_null({"mean_impulse_error"});
        if (!(m.ratio.p_min > 0)) s.set_null({"ratio_peak_min", "ratio_error"});
        if (!(m.ratio.error > 0)) s.set_null({"ratio_error"});
        if (!(m.small_slope_error > 0)) s.set_null({"small_impulse_slope", "small_impulse_slope_error"});
        if (!(m.ratio_frequent.p_min > 0)) s.set_null({"ratio_peak_min_frequent"});
        if (!(m.ratio_rare.p_min > 0)) s.set_null({"ratio_peak_min_rare"});
    }
    s.add("tau_bar", m.tau_bar).add("frequent_fraction", m.frequent_fraction);
    if (!(m.tau_bar > 0)) s.set_null({"tau_bar", "frequent_fraction"});  // no window measured
    if (scene.analysis.clusters) {
        std::string csv = "s,count,p\n";
        double n = 0;
        for (std::size_t k = 1; k < m.cluster_count.size(); ++k) n += static_cast<double>(m.cluster_count[k]);
        for (std::size_t k = 1; k < m.cluster_count.size(); ++k)
            csv += std::to_string(k) + "," + std::to_string(m.cluster_count[k]) + "," +
                   format_double(n > 0 ? static_cast<double>(m.cluster_count[k]) / n : 0.0) + "\n";
        write_file(out / "clusters.csv", csv);
        s.add("mean_cluster_size", m.mean_cluster)
            .add("s_max", m.s_max)
            .add("s_max_error", m.s_max_error)
            .add("s_max_error_converged", m.s_max_error_plateau)
            .add("cluster_aspect", m.cluster_aspect)
            .add("aspect_clusters", m.aspect_clusters);
        if (n == 0) s.set_null({"mean_cluster_size", "s_max", "s_max_error", "cluster_aspect"});  // no cluster seen
        if (!(m.s_max_error > 0)) s.set_null({"s_max_error"});  // too few samples for an error
    }
}

// The run's own stationarity check: first against second half of the measured run for v_f, <I>,
// the ratio and S_max, each half with its own blocked error. |z| above kStationarityZ for any of
// them marks the run as not stationary: a transient, or a slow episode, was measured. With exact
// errors about 1 run in 100 would be flagged; measured over 32 seeds of 2e6 collisions it is 2
// at 14.5 d and 5 at 9 d (docs/statistics.md, "Every run tests its own stationarity").
constexpr double kStationarityZ = 3.0;
constexpr std::int64_t kStationarityWindows = 100;

Json stationarity_json(const FlowObserver* flow, const MeasureResults* m, std::string& unsteady) {
    Json j;
    auto item = [&](const char* name, const HalfComparison& h) {
        if (h.first.error <= 0 || h.second.error <= 0) return;  // too short to compare
        Json x;
        x.add("first_half", h.first.value)
            .add("first_half_error", h.first.error)
            .add("second_half", h.second.value)
            .add("second_half_error", h.second.error)
            .add("z", h.z);
        j.add(name, x);
        if (std::fabs(h.z) > kStationarityZ) {
            char b[160];
            std::snprintf(b, sizeof b, "%s%s %.4g -> %.4g, z = %+.1f", unsteady.empty() ? "" : "; ", name,
                          h.first.value, h.second.value, h.z);
            unsteady += b;
        }
    };
    j.add("threshold_z", kStationarityZ);
    if (flow) item("flow_velocity", flow->flow_velocity_halves());
    if (m) {
        item("mean_impulse", m->mean_impulse_halves);
        item("ratio_peak_min", m->ratio_halves);
        item("s_max", m->s_max_halves);
    }
    return j;
}

std::string plot_title(const SceneDef& scene) {
    char buf[160];
    if (scene.scene.kind == SceneKind::Hopper)
        std::snprintf(buf, sizeof buf, "hopper opening %.4g d, μ = %.3g, p = %.3g", scene.hopper.opening,
                      scene.physics.restitution, scene.hopper.sieve_reflect);
    else
        std::snprintf(buf, sizeof buf, "box N = %lld, η = %.3g, μ = %.3g",
                      static_cast<long long>(scene.particles.count), scene.particles.packing_fraction,
                      scene.physics.restitution);
    return buf;
}

void FlowStage::finish(const RunContext& ctx, RunEnd&, Json& s) {
    const BlockedEstimate v = flow_.flow_velocity();
    s.add("flow_velocity", v.value)
        .add_measured("flow_velocity_error", v.error, v.error > 0)  // 0: too few windows for one
        .add("flow_velocity_error_converged", v.plateau)
        .add("flow_velocity_error_block", v.block_length * ctx.scene.analysis.window)
        .add("discharge_rate", flow_.discharge_rate());
    // The run ended in its discard, or measured no time at all (run.events = 0): not measured.
    if (ctx.progress.discarded < 0 || !(flow_.measured_time() > 0))
        s.set_null({"flow_velocity", "flow_velocity_error", "discharge_rate"});
}

void VirialStage::finish(const RunContext& ctx, RunEnd&, Json& s) {
    const BlockedEstimate z = virial_.compressibility();
    s.add("compressibility", z.value)
        .add_measured("compressibility_error", z.error, z.error > 0)
        .add("collision_rate", virial_.collision_rate())
        .add("virial_mean_impulse", virial_.mean_impulse());
    if (ctx.progress.discarded < 0)  // the run ended in its discard: nothing measured
        s.set_null({"compressibility", "compressibility_error", "collision_rate", "virial_mean_impulse"});
}

void MeasureStage::finish(const RunContext& ctx, RunEnd& end, Json& s) {
    results_ = measure_.results();
    analysis::fit_speed_model(*results_);
    write_measurements(*results_, ctx.scene, ctx.out, s, end.error);
}

// Tested where a steady state is the point (a hopper flow, an elastic box; not a cooling box)
// and the measured run has at least kStationarityWindows windows.
void StationarityStage::finish(const RunContext& ctx, RunEnd& end, Json& s) {
    const SceneDef& scene = ctx.scene;
    const std::int64_t collisions = ctx.engine.counts().collisions();
    const std::int64_t discarded = ctx.progress.discarded;
    const std::int64_t measured_windows = (collisions - (discarded < 0 ? collisions : discarded)) / scene.analysis.window;
    const bool steady_scene = scene.scene.kind == SceneKind::Hopper || !dissipative(scene);
    if (!steady_scene || measured_windows < kStationarityWindows) return;
    std::string unsteady;
    s.add("stationarity", stationarity_json(flow_ ? &flow_->observer() : nullptr,
                                            measure_ ? measure_->results() : nullptr, unsteady));
    s.add("stationary", unsteady.empty());
    if (!unsteady.empty() && end.error.empty() && end.signal == 0)
        std::cerr << "impulse: warning: the measured run is not stationary (first against second half: "
                  << unsteady << "); discard more (run.discard_replacements) or run longer\n";
}

void PlotStage::finish(const RunContext& ctx, RunEnd& end, Json&) {
    const SceneDef& scene = ctx.scene;
    const MeasureResults& m = *measure_.results();
    std::vector<std::pair<render::PlotSpec, std::filesystem::path>> plots;
    try {
        if (scene.analysis.impulses && !m.p_all.centre.empty() && m.disk_collisions > 0)
            plots.emplace_back(impulse_plot(m, scene.analysis.i_min, "P(I), " + plot_title(scene)),
                               ctx.out / "impulse.png");
        if (scene.analysis.clusters && m.s_max > 0)
            plots.emplace_back(cluster_plot(m, "clusters of frequent colliders, " + plot_title(scene)),
                               ctx.out / "clusters.png");
        write_plots(plots);
    } catch (const std::exception& e) {
        end.fail(std::string("plots: ") + e.what());
    }
}

}  // namespace impulse::cli
