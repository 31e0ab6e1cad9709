#include "run/sweep.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <mutex>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "run/figures.h"
#include "run/interrupt.h"
#include "run/output.h"
#include "run/results_io.h"
#include "run/run_state.h"
#include "run/simulate.h"
#include "scene_keys.h"

namespace impulse::cli {

namespace fs = std::filesystem;

std::vector<Point> points_of(const std::vector<Vary>& vary) {
    std::vector<Point> pts{{"", {}}};
    for (const auto& v : vary) {
        std::vector<Point> next;
        for (const auto& p : pts)
            for (const auto& value : v.values) {
                Point q = p;
                q.name += (q.name.empty() ? "" : ",") + v.key + "=" + value;
                q.sets.push_back(v.key + "=" + value);
                next.push_back(q);
            }
        pts = next;
    }
    return pts;
}

bool completed(const fs::path& dir) {
    try {
        return summary_field(slurp(dir / "summary.json"), "completed") == "true";
    } catch (const std::runtime_error& e) {  // damaged: say which one
        throw std::runtime_error((dir / "summary.json").string() + ": " + e.what());
    }
}

const std::vector<std::string> kSweepColumns = {
    "flow_velocity", "flow_velocity_error", "discharge_rate", "mean_impulse", "ratio_peak_min",
    "ratio_error",   "s_max",               "s_max_error",    "frequent_fraction",
    "cluster_aspect", "regularised_fraction", "stationary", "events", "events_per_second"};  // wall-clock last

namespace {

// sweep_seeds.csv: when run.seed is one of the varied keys, the points that differ only in the
// seed are independent replicas. Each group of them gives a mean and a standard error from the
// scatter between seeds (sd / sqrt(n)), which holds even where one run's own blocked error is too
// small (slow flows have episodes longer than a run can average over; docs/statistics.md), and
// chi2/dof of the runs about their mean with their own errors: about 1 when those are honest.
void write_seed_replicas(const fs::path& dir, const std::vector<Vary>& vary, const std::vector<std::vector<std::string>>& rows) {
    std::size_t seed_col = vary.size();
    for (std::size_t k = 0; k < vary.size(); ++k)
        if (vary[k].key == "run.seed") seed_col = k;
    if (seed_col == vary.size()) return;
    // Quantities with the column of their per-run error (none: no chi2).
    const std::vector<std::pair<std::string, std::string>> q = {{"flow_velocity", "flow_velocity_error"},
                                                                {"mean_impulse", ""},
                                                                {"ratio_peak_min", "ratio_error"},
                                                                {"s_max", "s_max_error"},
                                                                {"frequent_fraction", ""}};
    auto column = [&](const std::string& name) {
        for (std::size_t k = 0; k < kSweepColumns.size(); ++k)
            if (kSweepColumns[k] == name) return vary.size() + k;
        return std::size_t(0);
    };
    std::string csv;
    for (std::size_t k = 0; k < vary.size(); ++k)
        if (k != seed_col) csv += vary[k].key + ",";
    csv += "seeds,stationary";
    for (const auto& [name, err] : q) csv += "," + name + "," + name + "_error" + (err.empty() ? "" : "," + name + "_chi2_dof");
    csv += "\n";
    std::vector<bool> done(rows.size(), false);
    for (std::size_t a = 0; a < rows.size(); ++a) {
        if (done[a]) continue;
        std::vector<std::size_t> group;
        for (std::size_t b = a; b < rows.size(); ++b) {
            bool same = true;
            for (std::size_t k = 0; k < vary.size() && same; ++k) same = k == seed_col || rows[a][k] == rows[b][k];
            if (same) {
                group.push_back(b);
                done[b] = true;
            }
        }
        for (std::size_t k = 0; k < vary.size(); ++k)
            if (k != seed_col) csv += rows[a][k] + ",";
        csv += std::to_string(group.size());
        int stationary = 0;  // runs of the group that passed their own stationarity check
        for (std::size_t g : group) stationary += rows[g][column("stationary")] == "1";
        csv += "," + std::to_string(stationary);
        for (const auto& [name, err] : q) {
            std::vector<double> x, e;
            for (std::size_t g : group) {
                // An empty cell is a null in the summary (not measured): left out, not read as 0.
                const std::string& cell = rows[g][column(name)];
                if (cell.empty()) continue;
                x.push_back(std::strtod(cell.c_str(), nullptr));
                if (!err.empty()) {
                    const std::string& ecell = rows[g][column(err)];
                    e.push_back(ecell.empty() ? std::nan("") : std::strtod(ecell.c_str(), nullptr));
                }
            }
            const double n = static_cast<double>(x.size());
            double mean = 0, ss = 0, chi2 = 0;
            for (double v : x) mean += v / n;
            for (std::size_t k = 0; k < x.size(); ++k) {
                ss += (x[k] - mean) * (x[k] - mean);
                if (!err.empty()) chi2 += e[k] > 0 ? (x[k] - mean) * (x[k] - mean) / (e[k] * e[k]) : std::nan("");
            }
            const bool two = x.size() >= 2;
            csv += "," + format_double(mean) + "," + (two ? format_double(std::sqrt(ss / (n - 1) / n)) : "");
            if (!err.empty()) csv += "," + (two && std::isfinite(chi2) ? format_double(chi2 / (n - 1)) : "");
        }
        csv += "\n";
    }
    write_file_atomic(dir / "sweep_seeds.csv", csv);
}

// The points of the sweep's plot, the ratio against flow velocity, where a point measured both:
// one group per value of the varied keys after the first ("key=value, key=value", in the order
// the points first have it), so that the first key runs along each group's line; a sweep over
// one key is one group. `rows` are sweep.csv's rows as text, in its order.
std::vector<RatioGroup> ratio_groups(const fs::path& dir, const std::vector<Vary>& vary,
                                     const std::vector<std::vector<std::string>>& rows) {
    std::vector<RatioGroup> groups;
    const Columns c = read_csv(dir / "sweep.csv");
    if (!c.count("flow_velocity") || !c.count("ratio_peak_min")) return groups;
    for (std::size_t k = 0; k < c.at("flow_velocity").size() && k < rows.size(); ++k) {
        if (!std::isfinite(c.at("flow_velocity")[k]) || !std::isfinite(c.at("ratio_peak_min")[k])) continue;
        std::string label;
        for (std::size_t v = 1; v < vary.size(); ++v)
            label += (v > 1 ? ", " : "") + render::literal_label(vary[v].key + "=" + rows[k][v]);
        auto g = std::find_if(groups.begin(), groups.end(), [&](const RatioGroup& x) { return x.label == label; });
        if (g == groups.end()) g = groups.insert(groups.end(), {label, {}});
        g->points.push_back({c.at("flow_velocity")[k], c.at("flow_velocity_error")[k], c.at("ratio_peak_min")[k],
                             c.at("ratio_error")[k]});
    }
    return groups;
}

}  // namespace

// sweep.csv from the plan and whatever points have finished (and sweep_seeds.csv when the seed is
// varied). Returns the number missing.
int merge(const fs::path& dir, bool quiet) {
    const std::string plan = slurp(dir / "sweep.json");
    if (plan.empty()) {
        std::cerr << "impulse: " << (dir / "sweep.json").string() << ": no sweep plan here\n";
        return -1;
    }
    std::vector<Vary> vary;
    try {
        const auto doc = nlohmann::ordered_json::parse(plan);
        for (const auto& v : doc.at("vary")) vary.push_back({v.at("key").get<std::string>(),
                                                            v.at("values").get<std::vector<std::string>>()});
    } catch (const nlohmann::ordered_json::exception& e) {
        std::string what = e.what();  // "[json.exception.parse_error.101] parse error at ..."
        if (const auto b = what.find("] "); b != std::string::npos) what.erase(0, b + 2);
        std::cerr << "impulse: " << (dir / "sweep.json").string() << ": not a sweep plan: " << what << "\n";
        return -1;
    }
    if (const std::string bad = check_grid(vary); !bad.empty()) {
        std::cerr << "impulse: " << (dir / "sweep.json").string() << ": not a sweep plan: " << bad << "\n";
        return -1;
    }
    std::string csv;
    for (const auto& v : vary) csv += v.key + ",";
    for (std::size_t k = 0; k < kSweepColumns.size(); ++k) csv += kSweepColumns[k] + (k + 1 < kSweepColumns.size() ? "," : "\n");
    int missing = 0;
    std::vector<std::vector<std::string>> rows;  // the finished points' fields, as in sweep.csv
    for (const auto& p : points_of(vary)) {
        const fs::path d = dir / p.name;
        if (!completed(d)) {
            ++missing;
            continue;
        }
        const std::string s = slurp(d / "summary.json");
        std::vector<std::string> row;
        for (const auto& set : p.sets) row.push_back(set.substr(set.find('=') + 1));
        for (const auto& c : kSweepColumns) {
            std::string v = summary_field(s, c);
            if (c == "stationary") v = v == "true" ? "1" : v == "false" ? "0" : "";  // a number column, like the rest
            row.push_back(std::move(v));
        }
        for (std::size_t k = 0; k < row.size(); ++k) csv += row[k] + (k + 1 < row.size() ? "," : "\n");
        rows.push_back(std::move(row));
    }
    write_file_atomic(dir / "sweep.csv", csv);
    write_seed_replicas(dir, vary, rows);
    const std::vector<RatioGroup> groups = ratio_groups(dir, vary, rows);
    if (!groups.empty()) {
        try {
            write_plots({{ratio_groups_plot(groups, "P(I_peak)/P(I_min) against flow velocity"), dir / "ratio.png"}});
        } catch (const std::exception& e) {
            std::cerr << "impulse: ratio.png not written: " << e.what() << "\n";
        }
    }
    if (!quiet)
        std::cout << "impulse: wrote " << (dir / "sweep.csv").string()
                  << (missing ? " (" + std::to_string(missing) + (missing == 1 ? " point" : " points") + " not finished yet)" : "")
                  << "\n";
    return missing;
}

std::string check_grid(const std::vector<Vary>& vary) {
    double points = 1;
    for (std::size_t k = 0; k < vary.size(); ++k) {
        const Vary& v = vary[k];
        for (std::size_t j = 0; j < k; ++j)
            if (vary[j].key == v.key) return v.key + " is varied twice (give all its values in one --vary)";
        if (v.values.empty()) return v.key + ": no values";
        for (std::size_t a = 0; a < v.values.size(); ++a) {
            if (v.values[a].empty()) return v.key + ": an empty value in its list";
            for (std::size_t b = 0; b < a; ++b)
                if (v.values[a] == v.values[b]) return v.key + ": the value " + v.values[a] + " is given twice";
        }
        points *= static_cast<double>(v.values.size());
        if (points > kMaxSweepPoints) {
            std::ostringstream os;
            os << "the grid has more than " << kMaxSweepPoints << " points (the product of the --vary lists' lengths)";
            return os.str();
        }
    }
    return "";
}

std::string write_sweep_plan(const fs::path& out, const std::string& scene_file, const std::vector<std::string>& sets,
                             const std::vector<Vary>& vary) {
    nlohmann::ordered_json plan;
    plan["scene"] = scene_file.empty() ? "(embedded default)" : scene_file;
    // The scene file's digest (FNV-1a of its bytes): the same file named by another path is the
    // same sweep, and a file edited in place is not.
    if (!scene_file.empty()) {
        const std::string text = slurp(scene_file);
        char digest[17];
        std::snprintf(digest, sizeof digest, "%016llx",
                      static_cast<unsigned long long>(digest_more(kDigestStart, text.data(), text.size())));
        plan["scene_digest"] = digest;
    }
    plan["set"] = sets;
    plan["vary"] = nlohmann::ordered_json::array();
    for (const auto& v : vary) plan["vary"].push_back({{"key", v.key}, {"values", v.values}});
    plan["points"] = points_of(vary).size();
    const std::string text = json_pretty(plan) + "\n";
    const fs::path file = out / "sweep.json";
    std::error_code ec;
    if (!fs::exists(file, ec) && fs::exists(out / "summary.json", ec))
        return out.string() + " holds a run (its summary.json), not a sweep: use another --out";
    // The same scene, overrides and varied keys make a point's folder name say all of its
    // scene, so another list of values only adds or leaves out points; anything else would
    // mix runs of other settings into this sweep.
    if (const std::string old = slurp(file); !old.empty() && old != text) {
        bool same = false;
        try {
            const auto o = nlohmann::ordered_json::parse(old);
            const bool same_scene = o.contains("scene_digest") || plan.contains("scene_digest")
                                        ? o.value("scene_digest", "") == plan.value("scene_digest", "")
                                        : o.at("scene") == plan["scene"];
            same = same_scene && o.at("set") == plan["set"] && o.at("vary").size() == vary.size();
            for (std::size_t k = 0; same && k < vary.size(); ++k) same = o.at("vary").at(k).at("key") == vary[k].key;
        } catch (const nlohmann::ordered_json::exception&) {
            same = false;
        }
        if (!same)
            return file.string() + " is the plan of another sweep (another scene, --set or varied keys): its "
                                   "finished points would be taken as this one's; use another --out, or delete it";
    }
    write_file_atomic(file, text);
    return "";
}

int run_points(const std::vector<SceneDef>& scenes, const std::vector<fs::path>& dirs,
               const std::vector<std::string>& labels, const std::vector<std::size_t>& todo, int jobs, bool quiet) {
    install_interrupt_handlers();
    std::atomic<std::size_t> next{0};
    std::atomic<int> failed{0};
    std::mutex print;
    auto worker = [&] {
        for (std::size_t n; (n = next++) < todo.size() && !interrupt_signal();) {
            const std::size_t k = todo[n];
            SimulateOptions opt;
            opt.out = dirs[k];
            const int rc = simulate(scenes[k], opt);
            std::lock_guard<std::mutex> lock(print);
            if (rc != 0) ++failed;
            if (!quiet) std::cout << "  " << labels[k] << (rc == 0 ? ": done" : ": failed") << std::endl;
        }
    };
    const int j = jobs > 0 ? jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    std::vector<std::thread> pool;
    for (int k = 0; k < std::min<int>(j, static_cast<int>(todo.size())); ++k) pool.emplace_back(worker);
    for (auto& t : pool) t.join();
    return failed;
}

}  // namespace impulse::cli
