// impulse bench convergence: does the collapse remedy bias the measurements? At each opening,
// every remedy (TC model t_c, velocity cutoff, none) runs the paper's hopper over N seeds; the
// seed means of the ratio P(I_peak)/P(I_min), P(I_min), <I>, S_max and v_f with their standard
// errors (seed scatter / sqrt(N)) are compared with "none" at the same opening as z-scores, the
// ratio's bias also against half the error bar one run reports. A remedy is "ok" when at every
// opening |z| < 2 for ratio, P(I_min), S_max and v_f and |bias of the ratio| < half that error
// bar; among the ok remedies that regularise (TC or cutoff), the cheapest in collisions per unit
// simulated time is chosen.
//
// impulse bench errors: are the errors one run reports honest? N seeds of the default scene at
// openings 9 and 14.5 d: for v_f, the ratio and S_max the seed mean, the seed scatter, the mean
// reported error and chi^2/dof = sum_k (x_k - mean)^2 / err_k^2 / (N - 1), called honest when
// in [0.4, 2].
//
// Both run their (opening, remedy, seed) jobs in memory on --jobs threads, each with its own
// Engine and observers, and write DIR/bench_convergence.csv or DIR/bench_errors.csv: one row per
// run (kind "run") and one per aggregate (kind "aggregate"), with the machine they ran on.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <optional>
#include <thread>

#include "bench/bench_measure.h"
#include "bench/bench_table.h"
#include "cli/commands.h"
#include "engine.h"
#include "run/output.h"

namespace impulse::cli {

namespace {

// Collisions in all (the discarded ones included) at openings that need more than the scene's
// default run.events: the slow flow at 7 d (v_f ≈ 0.72) moves fewer disks per collision.
const std::vector<std::pair<double, std::int64_t>> kRunLength = {{7.0, 4000000}};

std::int64_t run_length(double opening) {
    for (const auto& [d, n] : kRunLength)
        if (d == opening) return n;
    return SceneDef{}.run.events;
}

// 1e-4 rather than 0.0001 for powers of ten, %g otherwise.
std::string short_number(double v) {
    const double e = std::round(std::log10(v));
    if (v > 0 && std::fabs(v - std::pow(10.0, e)) < 1e-12 * v)
        return "1e" + std::to_string(static_cast<int>(e));
    return fmt("%g", v);
}

struct Remedy {
    Regularise kind = Regularise::TC;
    double value = 0;  // t_c or v_cutoff; 0 for none
    const char* kind_name() const {
        return kind == Regularise::TC ? "tc" : kind == Regularise::Cutoff ? "cutoff" : "none";
    }
    std::string name() const {
        return kind == Regularise::None ? std::string("none")
                                        : kind_name() + std::string(" ") + short_number(value);
    }
};

struct Job {
    double opening;
    Remedy remedy;
    std::uint64_t seed;
    std::int64_t events;  // in all, discard included
};

struct Done {
    Measured r;
    std::string error;  // empty when the run finished
};

SceneDef scene_of(const Job& j) {
    SceneDef s;
    s.hopper.opening = j.opening;
    s.run.seed = j.seed;
    s.run.events = j.events;
    s.physics.regularise = j.remedy.kind;
    if (j.remedy.kind == Regularise::TC) s.physics.tc = j.remedy.value;
    if (j.remedy.kind == Regularise::Cutoff) s.physics.v_cutoff = j.remedy.value;
    return s;
}

// Checks every opening builds (a bad --openings value exits 2 before any run starts).
std::string check_openings(const std::vector<double>& openings) {
    for (double d : openings) {
        SceneDef s;
        s.hopper.opening = d;
        if (auto e = validate(s)) return e->message();
        try {
            Engine probe(s);
        } catch (const ValidationFailure& e) {
            return e.what();
        }
    }
    return "";
}

// The jobs' results in job order, and the wall time of all of them.
struct Ran {
    std::vector<Done> done;
    double seconds = 0;
};

Ran run_all(const std::vector<Job>& jobs, int threads) {
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<Done> done(jobs.size());
    std::mutex print;
    std::size_t finished = 0;
    run_jobs(jobs.size(), threads, [&](std::size_t k) {
        const Job& j = jobs[k];
        const SceneDef s = scene_of(j);
        try {
            done[k].r = measure(s, s.run.events - s.run.discard, s.run.discard, {true, true});
        } catch (const std::exception& e) {
            done[k].error = e.what();
        }
        std::lock_guard<std::mutex> lock(print);
        std::cerr << "  [" << ++finished << "/" << jobs.size() << "] " << fmt("%g", j.opening)
                  << " d, " << j.remedy.name() << ", seed " << j.seed << ": "
                  << (done[k].error.empty() ? fmt("%.1f s", done[k].r.seconds)
                                            : "failed: " + done[k].error)
                  << std::endl;
    });
    return {std::move(done),
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()};
}

std::string csv_quote(const std::string& s) {
    std::string q = "\"";
    for (char c : s) {
        if (c == '"') q += '"';
        q += c == '\n' ? ' ' : c;
    }
    return q + "\"";
}

// A CSV field: empty for NaN (not measured), else %.6g.
std::string num(double v) { return std::isnan(v) ? std::string() : fmt("%.6g", v); }

double z_score(double mx, double sx, double mn, double sn) {
    if (mx == mn) return 0;
    return (mx - mn) / std::sqrt(sx * sx + sn * sn);
}

double mean_of(const std::vector<double>& v) { return seed_stats(v).mean; }

std::string pm(const SeedStats& s, const char* format) {
    return fmt(format, s.mean) + " ± " + fmt(format, s.se);
}

// --quick and the part's defaults, overridden by whatever was given.
struct Plan {
    std::vector<double> openings;
    int seeds;
    std::int64_t quick_events;  // 0: the per-opening length
    // Collisions in all per run at opening d.
    std::int64_t events_at(double d) const { return quick_events ? quick_events : run_length(d); }
};

Plan plan_of(const StatBenchOptions& o, std::vector<double> openings, int seeds, int quick_seeds) {
    Plan p;
    p.openings = o.openings.empty() ? openings : o.openings;
    p.seeds = o.seeds > 0 ? o.seeds : (o.quick ? quick_seeds : seeds);
    p.quick_events = o.quick ? 300000 : 0;
    return p;
}

// Exit code 2, with the message, when an opening does not build or the output folder cannot be
// made; 0 when the part can run. Both parts check this before any run starts.
int refuse_plan(const Plan& plan, const std::filesystem::path& out) {
    if (auto err = check_openings(plan.openings); !err.empty()) {
        std::cerr << "impulse: --openings: " << err << "\n";
        return 2;
    }
    if (auto err = make_output_dir(out); !err.empty()) {
        std::cerr << "impulse: " << err << "\n";
        return 2;
    }
    return 0;
}

// Writes the part's CSV and the closing line with the runs' wall time.
void write_table(const std::filesystem::path& out, const char* name, const std::string& csv,
                 std::size_t runs, double seconds) {
    write_file_atomic(out / name, csv);
    std::cout << "\n"
              << runs << " runs in " << fmt("%.1f", seconds) << " s; wrote "
              << (out / name).string() << "\n";
}

// ---- impulse bench convergence ----

// The remedies to compare, none last: --remedies as given (tc:T, cutoff:V; "none" is always
// run), else the part's defaults. Nothing, after the message, when a --remedies entry is bad.
std::optional<std::vector<Remedy>> remedies_of(const StatBenchOptions& o) {
    std::vector<Remedy> remedies;
    if (!o.remedies.empty()) {
        for (const std::string& name : o.remedies) {
            const std::size_t colon = name.find(':');
            const std::string kind = name.substr(0, colon);
            double value = 0;
            if (colon != std::string::npos) {
                char* end = nullptr;
                value = std::strtod(name.c_str() + colon + 1, &end);
                if (end == name.c_str() + colon + 1 || *end != '\0' || !(value > 0) || !std::isfinite(value)) value = -1;
            }
            if (kind == "none" && colon == std::string::npos) continue;  // always run, last
            if ((kind != "tc" && kind != "cutoff") || !(value > 0)) {
                std::cerr << "impulse: --remedies: '" << name << "' is not tc:T, cutoff:V or none\n";
                return std::nullopt;
            }
            remedies.push_back({kind == "tc" ? Regularise::TC : Regularise::Cutoff, value});
        }
        remedies.push_back({Regularise::None, 0});
    } else if (o.quick) {
        remedies = {{Regularise::TC, 1e-4},
                    {Regularise::TC, 1e-6},
                    {Regularise::Cutoff, 1e-4},
                    {Regularise::None, 0}};
    } else {
        for (double t : {1e-3, 1e-4, 1e-5, 1e-6, 1e-7}) remedies.push_back({Regularise::TC, t});
        for (double v : {1e-3, 1e-4, 1e-5, 1e-6}) remedies.push_back({Regularise::Cutoff, v});
        remedies.push_back({Regularise::None, 0});
    }
    return remedies;
}

// The seed statistics of one (opening, remedy), and how they compare with none's.
struct Agg {
    int runs = 0, failed = 0;
    SeedStats ratio, p_min, mean_i, s_max, v_f;
    double ratio_err = 0, s_max_err = 0, v_f_err = 0, rate = 0, wall = 0, reg = 0;
    double z[4] = {0, 0, 0, 0};
    double bias = 0, bias_se = 0, half = 0;
    bool ok = false;
};

// One remedy over all openings: ok at every one; its cost, collisions per unit simulated time
// summed over the openings (the collisions it takes to simulate one unit of time at each).
struct Verdict {
    bool ok = true;
    double cost = 0, worst_z = 0, worst_bias = 0, most_reg = 0;
};

// Everything bench_convergence works out, in the order it is worked out.
struct Convergence {
    Plan plan;
    std::vector<Remedy> remedies;     // none last
    std::size_t none = 0;             // its index
    std::vector<Job> jobs;            // opening-major, then remedy, then seed
    Ran ran;                          // one result per job
    std::vector<std::vector<Agg>> agg;  // [opening][remedy]
    std::vector<Verdict> verdict;     // per remedy
    std::ptrdiff_t chosen = -1;       // the remedy chosen, -1 none
    const Done& done(std::size_t opening, std::size_t remedy, int seed) const {
        return ran.done[(opening * remedies.size() + remedy) * plan.seeds + seed];
    }
};

std::vector<Job> convergence_jobs(const Plan& plan, const std::vector<Remedy>& remedies) {
    std::vector<Job> jobs;
    for (double d : plan.openings)
        for (const Remedy& r : remedies)
            for (int s = 1; s <= plan.seeds; ++s)
                jobs.push_back({d, r, static_cast<std::uint64_t>(s), plan.events_at(d)});
    return jobs;
}

void print_convergence_plan(const Convergence& c, const StatBenchOptions& o, const std::string& machine) {
    std::cout << "impulse bench convergence: the collapse remedy against none, " << c.plan.seeds
              << " seeds each"
              << (o.quick ? " (--quick: a smoke test, too short for a figure)" : "")
              << "\nmachine: " << machine << "\nruns: " << c.jobs.size() << " on "
              << (o.jobs > 0 ? o.jobs
                             : static_cast<int>(std::max(1u, std::thread::hardware_concurrency())))
              << " threads; collisions in all per run (discarded: the first " << SceneDef{}.run.discard
              << ", and until the disks have been replaced " << fmt("%g", SceneDef{}.run.discard_replacements)
              << " time(s)):";
    for (double d : c.plan.openings) std::cout << " " << fmt("%g", d) << " d: " << c.plan.events_at(d);
    std::cout << "\n\n" << std::flush;
}

// The CSV's header and its rows of kind "run", one per job.
std::string convergence_run_rows(const Convergence& c, const std::string& mq) {
    std::string csv =
        "kind,opening,remedy,value,seed,runs,failed,events,discard,"
        "ratio,ratio_se,ratio_error,p_min,p_min_se,mean_impulse,mean_impulse_se,"
        "s_max,s_max_se,s_max_error,v_f,v_f_se,v_f_error,"
        "collisions_per_unit_time,wall_seconds,regularised_fraction,"
        "z_ratio,z_p_min,z_s_max,z_v_f,ratio_bias,ratio_bias_se,ratio_half_error,"
        "ok,remedy_ok,chosen,error,machine\n";
    const std::int64_t discard = SceneDef{}.run.discard;
    for (std::size_t k = 0; k < c.jobs.size(); ++k) {
        const Job& j = c.jobs[k];
        const Measured& r = c.ran.done[k].r;
        const bool fine = c.ran.done[k].error.empty();
        const double nan = std::nan("");
        auto v = [&](double x) { return num(fine ? x : nan); };
        csv += "run," + num(j.opening) + "," + j.remedy.kind_name() + "," + num(j.remedy.value) +
               "," + std::to_string(j.seed) + ",1," + (fine ? "0" : "1") + "," +
               std::to_string(j.events) + "," + std::to_string(discard) + "," + v(r.m.ratio.value) +
               ",," + v(r.m.ratio.error) + "," + v(r.m.ratio.p_min) + ",," + v(r.m.mean_impulse) +
               ",," + v(r.m.s_max) + ",," + v(r.m.s_max_error) + "," + v(r.flow.value) + ",," +
               v(r.flow.error) + "," + v(r.collisions_per_unit_time()) + "," + v(r.seconds) + "," +
               v(r.regularised) + ",,,,,,,,,,," + csv_quote(c.ran.done[k].error) + "," + mq + "\n";
    }
    return csv;
}

// The seed statistics of the runs of one (opening, remedy); failed runs are counted, not used.
Agg aggregate(const Convergence& c, std::size_t opening, std::size_t remedy) {
    Agg a;
    std::vector<double> ratio, p_min, mean_i, s_max, v_f, ratio_err, s_max_err, v_f_err, rate, wall,
        reg;
    for (int s = 0; s < c.plan.seeds; ++s) {
        const Done& d = c.done(opening, remedy, s);
        if (!d.error.empty()) {
            ++a.failed;
            continue;
        }
        const Measured& m = d.r;
        ratio.push_back(m.m.ratio.value);
        p_min.push_back(m.m.ratio.p_min);
        mean_i.push_back(m.m.mean_impulse);
        s_max.push_back(m.m.s_max);
        v_f.push_back(m.flow.value);
        ratio_err.push_back(m.m.ratio.error);
        s_max_err.push_back(m.m.s_max_error);
        v_f_err.push_back(m.flow.error);
        rate.push_back(m.collisions_per_unit_time());
        wall.push_back(m.seconds);
        reg.push_back(m.regularised);
    }
    a.runs = static_cast<int>(ratio.size());
    a.ratio = seed_stats(ratio);
    a.p_min = seed_stats(p_min);
    a.mean_i = seed_stats(mean_i);
    a.s_max = seed_stats(s_max);
    a.v_f = seed_stats(v_f);
    a.ratio_err = mean_of(ratio_err);
    a.s_max_err = mean_of(s_max_err);
    a.v_f_err = mean_of(v_f_err);
    a.rate = mean_of(rate);
    a.wall = wall.empty() ? std::nan("") : median(wall);
    a.reg = mean_of(reg);
    return a;
}

// a against n, none's aggregate at the same opening (a is n itself for none).
void compare_with_none(Agg& a, const Agg& n, bool is_none) {
    a.z[0] = z_score(a.ratio.mean, a.ratio.se, n.ratio.mean, n.ratio.se);
    a.z[1] = z_score(a.p_min.mean, a.p_min.se, n.p_min.mean, n.p_min.se);
    a.z[2] = z_score(a.s_max.mean, a.s_max.se, n.s_max.mean, n.s_max.se);
    a.z[3] = z_score(a.v_f.mean, a.v_f.se, n.v_f.mean, n.v_f.se);
    a.bias = a.ratio.mean - n.ratio.mean;
    a.bias_se = is_none ? 0 : std::sqrt(a.ratio.se * a.ratio.se + n.ratio.se * n.ratio.se);
    a.half = 0.5 * a.ratio_err;
    // A remedy's own failed run (a stall: it did not stop a collapse) rules it out; none's
    // failures only leave it fewer runs to compare with.
    a.ok = a.failed == 0 && std::fabs(a.bias) < a.half;  // false on NaN
    for (double z : a.z) a.ok = a.ok && std::fabs(z) < 2;
}

// A NaN z or bias (a quantity not measured) stays NaN in the worst, so the table shows it.
Verdict verdict_of(const Convergence& c, std::size_t r) {
    Verdict v;
    for (std::size_t i = 0; i < c.plan.openings.size(); ++i) {
        const Agg& a = c.agg[i][r];
        v.ok = v.ok && a.ok;
        v.cost += a.rate;
        v.most_reg = std::max(v.most_reg, a.reg);
        for (double z : a.z) v.worst_z = std::isnan(z) ? z : std::max(v.worst_z, std::fabs(z));
        const double b = std::fabs(a.bias) / a.half;
        v.worst_bias = std::isnan(b) ? b : std::max(v.worst_bias, b);
    }
    return v;
}

// The cheapest remedy that is ok and acted at all. Exact ties (settings that never act give
// none's runs bit for bit) go to the first in the list, the stronger setting.
std::ptrdiff_t choose(const Convergence& c) {
    std::ptrdiff_t chosen = -1;
    for (std::size_t r = 0; r < c.remedies.size(); ++r)
        if (r != c.none && c.verdict[r].ok && c.verdict[r].most_reg > 0 &&
            (chosen < 0 || c.verdict[r].cost < c.verdict[chosen].cost))
            chosen = static_cast<std::ptrdiff_t>(r);
    return chosen;
}

void judge(Convergence& c) {
    const std::size_t no = c.plan.openings.size(), nr = c.remedies.size();
    c.agg.assign(no, std::vector<Agg>(nr));
    for (std::size_t i = 0; i < no; ++i)
        for (std::size_t r = 0; r < nr; ++r) c.agg[i][r] = aggregate(c, i, r);
    for (std::size_t i = 0; i < no; ++i)
        for (std::size_t r = 0; r < nr; ++r) compare_with_none(c.agg[i][r], c.agg[i][c.none], r == c.none);
    for (std::size_t r = 0; r < nr; ++r) c.verdict.push_back(verdict_of(c, r));
    c.chosen = choose(c);
}

void print_aggregate_table(const Convergence& c) {
    std::cout << "\nSeed means ± standard error of the mean (seed scatter / sqrt(runs)); "
                 "\"err (runs)\": the mean of the errors each run reports (blocked); z against "
                 "none at the same opening; ratio bias: ratio - ratio(none) ± its standard error "
                 "(the bias test resolves half an error bar only where that is well below it), "
                 "against half the error bar of one run.\n\n"
                 "| opening | remedy | runs | ratio | ratio err (runs) | P(I_min) | <I> | S_max "
                 "| S_max err (runs) | v_f | v_f err (runs) | collisions / unit time "
                 "| wall s (median) | regularised | z ratio | z P(I_min) | z S_max | z v_f "
                 "| ratio bias | half error bar | ok |\n"
                 "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---"
                 "|---|\n";
    for (std::size_t i = 0; i < c.plan.openings.size(); ++i)
        for (std::size_t r = 0; r < c.remedies.size(); ++r) {
            const Agg& a = c.agg[i][r];
            std::cout << "| " << fmt("%g", c.plan.openings[i]) << " | " << c.remedies[r].name() << " | "
                      << a.runs
                      << (a.failed ? " (" + std::to_string(a.failed) + " failed)" : std::string())
                      << " | " << pm(a.ratio, "%.2f") << " | " << fmt("%.2f", a.ratio_err) << " | "
                      << pm(a.p_min, "%.4f") << " | " << pm(a.mean_i, "%.4f") << " | "
                      << pm(a.s_max, "%.2f") << " | " << fmt("%.2f", a.s_max_err) << " | "
                      << pm(a.v_f, "%.3f") << " | " << fmt("%.3f", a.v_f_err) << " | "
                      << fmt("%.4g", a.rate) << " | " << fmt("%.2f", a.wall) << " | "
                      << fmt("%.2e", a.reg) << " | " << fmt("%+.2f", a.z[0]) << " | "
                      << fmt("%+.2f", a.z[1]) << " | " << fmt("%+.2f", a.z[2]) << " | "
                      << fmt("%+.2f", a.z[3]) << " | " << fmt("%+.2f", a.bias) << " ± "
                      << fmt("%.2f", a.bias_se) << " | " << fmt("%.2f", a.half) << " | "
                      << (a.ok ? "ok" : "no") << " |\n";
        }
}

// The CSV's rows of kind "aggregate", one per (opening, remedy).
std::string convergence_aggregate_rows(const Convergence& c, const std::string& mq) {
    std::string csv;
    const std::size_t nr = c.remedies.size();
    for (std::size_t i = 0; i < c.plan.openings.size(); ++i)
        for (std::size_t r = 0; r < nr; ++r) {
            const Agg& a = c.agg[i][r];
            csv += "aggregate," + num(c.plan.openings[i]) + "," + c.remedies[r].kind_name() + "," +
                   num(c.remedies[r].value) + ",," + std::to_string(a.runs) + "," +
                   std::to_string(a.failed) + "," +
                   std::to_string(c.jobs[(i * nr + r) * c.plan.seeds].events) + "," +
                   std::to_string(SceneDef{}.run.discard) + "," + num(a.ratio.mean) + "," + num(a.ratio.se) + "," +
                   num(a.ratio_err) + "," + num(a.p_min.mean) + "," + num(a.p_min.se) + "," +
                   num(a.mean_i.mean) + "," + num(a.mean_i.se) + "," + num(a.s_max.mean) + "," +
                   num(a.s_max.se) + "," + num(a.s_max_err) + "," + num(a.v_f.mean) + "," +
                   num(a.v_f.se) + "," + num(a.v_f_err) + "," + num(a.rate) + "," + num(a.wall) +
                   "," + num(a.reg) + "," + num(a.z[0]) + "," + num(a.z[1]) + "," + num(a.z[2]) +
                   "," + num(a.z[3]) + "," + num(a.bias) + "," + num(a.bias_se) + "," +
                   num(a.half) + "," + (a.ok ? "1" : "0") + "," + (c.verdict[r].ok ? "1" : "0") + "," +
                   (static_cast<std::ptrdiff_t>(r) == c.chosen ? "1" : "0") + ",\"\"," + mq + "\n";
        }
    return csv;
}

void print_remedy_table(const Convergence& c) {
    std::cout << "\nPer remedy: ok when at every opening |z| < 2 for ratio, P(I_min), S_max "
                 "and v_f and |ratio bias| < half error bar; cost: collisions per unit simulated "
                 "time summed over the openings.\n\n"
                 "| remedy | ok at every opening | largest abs z "
                 "| largest abs bias / half error bar | cost | cost / none |\n"
                 "|---|---|---|---|---|---|\n";
    const double none_cost = c.verdict[c.none].cost;
    for (std::size_t r = 0; r < c.remedies.size(); ++r) {
        const Verdict& v = c.verdict[r];
        std::cout << "| " << c.remedies[r].name() << " | " << (v.ok ? "ok" : "no") << " | "
                  << fmt("%.2f", v.worst_z) << " | " << fmt("%.2f", v.worst_bias) << " | "
                  << fmt("%.4g", v.cost) << " | " << fmt("%.3f", v.cost / none_cost) << " |\n";
    }
}

void print_choice(const Convergence& c, bool quick) {
    std::cout << "\nChoice: among the remedies that are ok and acted at all (made some collision "
                 "elastic: a setting that never acts gives none's runs bit for bit and does not "
                 "stop a genuine collapse either, as a failed run of it shows), the one with the "
                 "lowest cost in collisions per unit simulated time. ";
    const double none_cost = c.verdict[c.none].cost;
    if (c.chosen >= 0) {
        const Verdict& v = c.verdict[c.chosen];
        std::cout << "Chosen: " << c.remedies[c.chosen].name() << " (cost " << fmt("%.4g", v.cost)
                  << ", " << fmt("%.3f", v.cost / none_cost) << " of none's; largest |z| "
                  << fmt("%.2f", v.worst_z) << ", largest |bias| / half error bar "
                  << fmt("%.2f", v.worst_bias) << ").\n";
    } else {
        std::cout << "Chosen: none of them — no TC or cutoff setting that acts is ok at every opening"
                  << (c.verdict[c.none].ok ? "" : " (and none itself failed a run)") << ".\n";
    }
    if (quick)
        std::cout << "(--quick: too few seeds and collisions for this choice to mean anything.)\n";
}

// ---- impulse bench errors ----

// The CSV's header and its rows of kind "run", one per job.
std::string errors_run_rows(const std::vector<Job>& jobs, const Ran& ran, const std::string& head,
                            const std::string& mq) {
    std::string csv =
        "kind,opening,remedy,value,seed,runs,failed,events,discard,"
        "v_f,v_f_error,v_f_sd,v_f_chi2_dof,v_f_honest,"
        "ratio,ratio_error,ratio_sd,ratio_chi2_dof,ratio_honest,"
        "s_max,s_max_error,s_max_sd,s_max_chi2_dof,s_max_honest,"
        "wall_seconds,error,machine\n";
    for (std::size_t k = 0; k < jobs.size(); ++k) {
        const Measured& r = ran.done[k].r;
        const bool fine = ran.done[k].error.empty();
        auto v = [&](double x) { return num(fine ? x : std::nan("")); };
        csv += "run," + num(jobs[k].opening) + "," + head + std::to_string(jobs[k].seed) + ",1," +
               (fine ? "0" : "1") + "," + std::to_string(jobs[k].events) + "," +
               std::to_string(SceneDef{}.run.discard) + "," + v(r.flow.value) + "," + v(r.flow.error) +
               ",,,," + v(r.m.ratio.value) + "," + v(r.m.ratio.error) + ",,,," + v(r.m.s_max) +
               "," + v(r.m.s_max_error) + ",,,," + v(r.seconds) + "," + csv_quote(ran.done[k].error) +
               "," + mq + "\n";
    }
    return csv;
}

// One quantity's values and reported errors over the seeds of one opening.
struct Quantity {
    const char* name;
    std::vector<double> x, e;
    int converged = 0;  // runs whose blocked error reached its plateau
};

// The three quantities over the finished runs of `done` (one opening's seeds); failed runs are
// counted in `failed`.
std::vector<Quantity> quantities_of(const Done* done, int seeds, int& failed) {
    std::vector<Quantity> q = {{"v_f", {}, {}}, {"ratio", {}, {}}, {"S_max", {}, {}}};
    failed = 0;
    for (int s = 0; s < seeds; ++s) {
        const Done& d = done[s];
        if (!d.error.empty()) {
            ++failed;
            continue;
        }
        q[0].x.push_back(d.r.flow.value);
        q[0].e.push_back(d.r.flow.error);
        q[1].x.push_back(d.r.m.ratio.value);
        q[1].e.push_back(d.r.m.ratio.error);
        q[2].x.push_back(d.r.m.s_max);
        q[2].e.push_back(d.r.m.s_max_error);
        q[0].converged += d.r.flow.plateau;
        q[1].converged += d.r.m.ratio.error_plateau;
        q[2].converged += d.r.m.s_max_error_plateau;
    }
    return q;
}

// One opening's table rows (a row per quantity) and its aggregate CSV row.
std::string errors_aggregate(double opening, const Done* done, int seeds, std::int64_t events,
                             const std::string& head, const std::string& mq) {
    int failed = 0;
    const std::vector<Quantity> q = quantities_of(done, seeds, failed);
    const int runs = static_cast<int>(q[0].x.size());
    std::string csv = "aggregate," + num(opening) + "," + head + "," + std::to_string(runs) + "," +
                      std::to_string(failed) + "," + std::to_string(events) + "," +
                      std::to_string(SceneDef{}.run.discard);
    for (const Quantity& x : q) {
        const SeedStats s = seed_stats(x.x);
        const double err = mean_of(x.e);
        double chi2 = runs >= 2 ? 0 : std::nan("");
        for (std::size_t k = 0; runs >= 2 && k < x.x.size(); ++k)
            chi2 += (x.x[k] - s.mean) * (x.x[k] - s.mean) / (x.e[k] * x.e[k]);
        if (runs >= 2) chi2 /= runs - 1;
        const bool honest = chi2 >= 0.4 && chi2 <= 2;
        std::cout << "| " << fmt("%g", opening) << " | " << x.name << " | " << runs
                  << (failed ? " (" + std::to_string(failed) + " failed)" : std::string())
                  << " | " << fmt("%.4g", s.mean) << " | " << fmt("%.3g", s.sd) << " | "
                  << fmt("%.3g", err) << " | " << fmt("%.2f", s.sd / err) << " | "
                  << fmt("%.2f", chi2) << " | " << (honest ? "yes" : "no") << " | "
                  << x.converged << " of " << runs << " |\n";
        csv += "," + num(s.mean) + "," + num(err) + "," + num(s.sd) + "," + num(chi2) + "," +
               (honest ? "1" : "0");
    }
    std::vector<double> wall;
    for (int s = 0; s < seeds; ++s)
        if (done[s].error.empty()) wall.push_back(done[s].r.seconds);
    return csv + "," + num(wall.empty() ? std::nan("") : median(wall)) + ",\"\"," + mq + "\n";
}

}  // namespace

int bench_convergence(const StatBenchOptions& o) {
    Convergence c;
    c.plan = plan_of(o, o.quick ? std::vector<double>{9, 14.5} : std::vector<double>{7, 9, 14.5}, 4, 2);
    auto remedies = remedies_of(o);
    if (!remedies) return 2;
    c.remedies = std::move(*remedies);
    c.none = c.remedies.size() - 1;
    if (int code = refuse_plan(c.plan, o.out)) return code;
    c.jobs = convergence_jobs(c.plan, c.remedies);
    const std::string machine = machine_description();
    print_convergence_plan(c, o, machine);
    c.ran = run_all(c.jobs, o.jobs);
    judge(c);
    const std::string mq = csv_quote(machine);
    print_aggregate_table(c);
    print_remedy_table(c);
    print_choice(c, o.quick);
    write_table(o.out, "bench_convergence.csv",
                convergence_run_rows(c, mq) + convergence_aggregate_rows(c, mq), c.jobs.size(),
                c.ran.seconds);
    return 0;
}

int bench_errors(const StatBenchOptions& o) {
    const Plan plan = plan_of(o, {9, 14.5}, 16, 4);
    if (int code = refuse_plan(plan, o.out)) return code;
    const SceneDef base;
    const Remedy remedy{base.physics.regularise,
                        base.physics.regularise == Regularise::TC       ? base.physics.tc
                        : base.physics.regularise == Regularise::Cutoff ? base.physics.v_cutoff
                                                                        : 0.0};
    const std::int64_t events = o.events > 0 ? o.events : plan.quick_events ? plan.quick_events : base.run.events;
    std::vector<Job> jobs;  // opening-major, then seed
    for (double d : plan.openings)
        for (int s = 1; s <= plan.seeds; ++s)
            jobs.push_back({d, remedy, static_cast<std::uint64_t>(s), events});
    const std::string machine = machine_description();
    std::cout << "impulse bench errors: reported errors against the scatter of " << plan.seeds
              << " seeds" << (o.quick ? " (--quick: a smoke test, too short for a figure)" : "")
              << "\nmachine: " << machine << "\nruns: " << jobs.size() << " of " << events
              << " collisions in all (discarded: the first " << base.run.discard << ", and until the disks have been replaced "
              << fmt("%g", base.run.discard_replacements) << " time(s)), remedy "
              << remedy.name() << "\n\n"
              << std::flush;
    const Ran ran = run_all(jobs, o.jobs);
    const std::string mq = csv_quote(machine);
    const std::string head = std::string(remedy.kind_name()) + "," + num(remedy.value) + ",";
    std::string csv = errors_run_rows(jobs, ran, head, mq);
    std::cout << "\nchi^2/dof = sum_k (x_k - mean)^2 / err_k^2 / (N - 1) over the N runs, err_k "
                 "the error run k reports (blocked): about 1 when the reported errors are the "
                 "real ones, below 1 when they overstate it, above when they understate it; honest "
                 "when in [0.4, 2].\n\n"
                 "| opening | quantity | runs | mean | seed scatter (sd) | mean reported error "
                 "| sd / error | chi^2/dof | honest | runs whose error levelled off |\n"
                 "|---|---|---|---|---|---|---|---|---|---|\n";
    for (std::size_t i = 0; i < plan.openings.size(); ++i)
        csv += errors_aggregate(plan.openings[i], &ran.done[i * plan.seeds], plan.seeds, events, head, mq);
    write_table(o.out, "bench_errors.csv", csv, jobs.size(), ran.seconds);
    return 0;
}

}  // namespace impulse::cli
