// impulse model [--smax S1,S2,...] [--from RUN_DIR [--pv measured|fit|fit-flux]]
//               [--v0 V --s S --vstar V] [--restitution MU] [--i-min I] [--out DIR]
// The paper's P(I) model (analysis/model.h) for a list of S_max: variants A and B (discrete comb)
// and C (flat bar). P(v) is given (parametric), or taken from a run's approach speeds (--from:
// velocity.csv, the speeds of rare disks hitting frequent ones when there are enough, else all),
// whose restitution and measured S_max are then used too. With --from, P(v) is by default the
// measured histogram itself (piecewise linear, vanishing linearly at v = 0 as flux-weighted
// collision speeds do); --pv fit uses the parametric fit instead, --pv fit-flux the fit of v
// times that form. The others are evaluated beside it for comparison, each fit with its
// chi^2/dof against the histogram. Writes model_pi.csv (P(i) on a log grid), model_ratio.csv
// (ratio vs 1/S_max), with --from model_ratio_comparison.csv (the same for the other P(v)), and
// model.json (which P(v), why).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <regex>
#include <sstream>
#include <stdexcept>

#include "cli/commands.h"
#include "analysis/model.h"
#include "run/output.h"
#include "run/results_io.h"
#include "run/scene_file.h"
#include "scene_keys.h"

namespace impulse::cli {

namespace {

namespace fs = std::filesystem;

struct FromRun {
    ApproachSpeeds speeds;
    SpeedDistribution fit, fit_flux;  // the parametric form fitted, and v times it
    FitQuality fit_quality, fit_flux_quality;
    std::optional<TabulatedSpeed> measured;
    double restitution = 0.9;
    double s_max = 0;
};

// Reads RUN_DIR/velocity.csv, scene.resolved.toml and summary.json. Returns an error message.
std::string read_run(const fs::path& dir, FromRun& r) {
    if (auto err = read_approach_speeds(dir, r.speeds); !err.empty()) return err;
    try {
        r.measured = TabulatedSpeed::from_histogram(r.speeds.v, r.speeds.count);
    } catch (const std::invalid_argument& e) {
        return (dir / "velocity.csv").string() + ": " + e.what();
    }
    r.fit = fit_speed_distribution(r.speeds.v, r.speeds.count);
    r.fit_quality = chi2_against_histogram(r.fit, r.speeds.v, r.speeds.count, 3);
    r.fit_flux = fit_speed_distribution(r.speeds.v, r.speeds.count, true);
    r.fit_flux_quality = chi2_against_histogram(r.fit_flux, r.speeds.v, r.speeds.count, 3);
    SceneSource src;
    src.file = (dir / "scene.resolved.toml").string();
    SceneResult scene = load_scene(src);
    if (!scene.error.empty()) return scene.error;
    r.restitution = scene.scene.physics.restitution;
    try {
        const double s_max = summary_number(slurp(dir / "summary.json"), "s_max");
        if (std::isfinite(s_max)) r.s_max = s_max;  // null: not measured
    } catch (const std::runtime_error& e) {
        return (dir / "summary.json").string() + ": " + e.what();
    }
    return {};
}

std::string opt(const std::optional<double>& x) { return x ? format_double(*x) : ""; }

// The ratios of variants A, B, C (and B with P(I_min) bin-averaged) for each S_max: a markdown
// table (printed) and model_ratio.csv's rows.
struct RatioTable {
    std::string markdown, csv;
    std::vector<std::optional<double>> a, b;
};

RatioTable ratio_table(const SpeedDensity& pv, double restitution, const std::vector<double>& smax,
                       double i_min) {
    RatioTable t;
    t.csv = "s_max,inv_s_max,ratio_A,ratio_B,ratio_C,ratio_B_bin,mean_impulse_B\n";
    t.markdown = "| S_max | 1/S_max | A | B | C | B (bin) |\n|---|---|---|---|---|---|\n";
    auto show = [](const std::optional<double>& x) { return x ? fmt("%.2f", *x) : std::string("monotone"); };
    for (double s : smax) {
        const ImpulseModel ma(pv, restitution, s, ModelVariant::A), mb(pv, restitution, s, ModelVariant::B),
            mc(pv, restitution, s, ModelVariant::C);
        const auto a = ma.ratio(i_min), b = mb.ratio(i_min), c = mc.ratio(i_min), bb = mb.ratio(i_min, true);
        t.a.push_back(a);
        t.b.push_back(b);
        t.csv += format_double(s) + "," + format_double(1 / s) + "," + opt(a) + "," + opt(b) + "," + opt(c) + "," +
                 opt(bb) + "," + format_double(mb.mean_impulse()) + "\n";
        char line[256];
        std::snprintf(line, sizeof line, "| %g | %.4g | %s | %s | %s | %s |\n", s, 1 / s, show(a).c_str(),
                      show(b).c_str(), show(c).c_str(), show(bb).c_str());
        t.markdown += line;
    }
    return t;
}

// The parametric form in words.
std::string describe_parametric(const SpeedDistribution& p) {
    const std::string par = "v0 = " + fmt("%.4g", p.v0) + ", s = " + fmt("%.4g", p.s) + ", v* = " + fmt("%.4g", p.v_star);
    if (p.flux) return "v times a Gaussian core + exponential tail (0 at v = 0), " + par;
    return "Gaussian core + exponential tail, " + par + ", P(0)/P(v0) = " +
           fmt("%.2f", std::exp(-0.5 * p.v0 * p.v0 / (p.s * p.s)));
}

// A P(v) the model can use, named as --pv names it.
struct Candidate {
    std::string kind;
    SpeedDensity pv;
    std::string words;
};

// The inputs checked and, with --from, the run read (its restitution and measured S_max replace
// the given ones; --pv defaults to the measured histogram); the output folder made. Returns the
// exit code, 0 when the model can be evaluated.
int prepare_model(std::vector<double>& smax, const std::string& from, std::string& pv_mode,
                  const SpeedDistribution& given, double& restitution, const fs::path& out, FromRun& r) {
    if (from.empty() && !pv_mode.empty()) {
        std::cerr << "impulse: --pv " << pv_mode << " needs --from RUN_DIR (a run's approach speeds)\n";
        return 2;
    }
    if (!from.empty()) {
        if (auto err = read_run(from, r); !err.empty()) {
            std::cerr << "impulse: " << err << "\n";
            return 2;
        }
        if (pv_mode.empty()) pv_mode = "measured";
        restitution = r.restitution;
        if (r.s_max > 0) {
            if (!(r.s_max <= 1e4)) {
                std::cerr << "impulse: " << from << ": its s_max, " << r.s_max << ", is not in (0, 1e4]\n";
                return 2;
            }
            smax.push_back(r.s_max);
        }
    } else if (!(given.s > 0) || !(given.v_star > given.v0) || !(given.v0 >= 0) || !std::isfinite(given.v_star) ||
               !std::isfinite(given.s)) {
        std::cerr << "impulse: P(v) needs s > 0 and vstar > v0 >= 0, all finite\n";
        return 2;
    }
    // q = (1 + mu)/2 must lie in [1/2, 1): at mu = 1 the bar [q^S v, q v] has no width.
    if (!(restitution >= 0 && restitution < 1)) {
        std::cerr << "impulse: " << (from.empty() ? std::string("--restitution") : from + ": its restitution") << ": "
                  << restitution << " is not in [0, 1) (the model needs inelastic collisions)\n";
        return 2;
    }
    for (double s : smax)
        if (!(s > 0) || s > 1e4) {
            std::cerr << "impulse: --smax: " << s << " is not in (0, 1e4]\n";
            return 2;
        }
    if (auto err = make_output_dir(out); !err.empty()) {
        std::cerr << "impulse: " << err << "\n";
        return 2;
    }
    return 0;
}

std::string chi2_words(const FitQuality& q) {
    return fmt("%.3g", q.per_dof()) + " (" + std::to_string(q.dof) + " dof)";
}

// The P(v) candidates, the one used first: the given form, or with --from the measured
// histogram and the two fits, the one --pv names moved to the front.
std::vector<Candidate> candidates_of(const std::string& csv_path, const FromRun& r, const SpeedDistribution& given,
                                     bool from_run, const std::string& pv_mode) {
    std::vector<Candidate> candidates;
    if (!from_run) {
        candidates.push_back({"given", given, "given: " + describe_parametric(given)});
        return candidates;
    }
    const std::string data = csv_path + " (" + r.speeds.data() + ")";
    candidates.push_back({"measured", *r.measured, r.speeds.describe() + " (" + r.speeds.why() + ")"});
    candidates.push_back({"fit", r.fit,
                          "the parametric fit to " + data + ": " + describe_parametric(r.fit) +
                              "; chi^2/dof against the histogram = " + chi2_words(r.fit_quality)});
    candidates.push_back({"fit-flux", r.fit_flux,
                          "the flux-weighted parametric fit to " + data + ": " + describe_parametric(r.fit_flux) +
                              "; chi^2/dof against the histogram = " + chi2_words(r.fit_flux_quality)});
    std::stable_partition(candidates.begin(), candidates.end(),
                          [&](const Candidate& c) { return c.kind == pv_mode; });
    return candidates;
}

// Why the P(v) used was chosen (with --from).
std::string reason_of(const FromRun& r, const std::string& pv_mode) {
    if (pv_mode != "measured") return "--pv " + pv_mode;
    return "default with --from: collision speeds are flux-weighted (a pair's collision rate grows with "
           "its approach speed), so the measured density vanishes linearly at v = 0, which the "
           "parametric form cannot (its fit has P(0)/P(v0) = " +
           fmt("%.2f", std::exp(-0.5 * r.fit.v0 * r.fit.v0 / (r.fit.s * r.fit.s))) +
           ") and its fit misses the histogram, chi^2/dof = " + chi2_words(r.fit_quality) +
           "; v times that form vanishes at 0 but misses it too, chi^2/dof = " + chi2_words(r.fit_flux_quality);
}

// model_pi.csv: P(i) of variants A, B, C for each S_max on a log grid from 1e-3 to 8.
std::string model_pi_csv(const SpeedDensity& pv, double restitution, const std::vector<double>& smax) {
    const ModelVariant variants[] = {ModelVariant::A, ModelVariant::B, ModelVariant::C};
    const char* names[] = {"A", "B", "C"};
    std::string pi = "i";
    for (double s : smax)
        for (const char* n : names) pi += std::string(",p_") + n + "_smax" + format_double(s);
    pi += "\n";
    std::vector<std::vector<ImpulseModel>> models;
    for (double s : smax) {
        models.emplace_back();
        for (auto v : variants) models.back().emplace_back(pv, restitution, s, v);
    }
    for (int k = 0; k <= 300; ++k) {
        const double i = 1e-3 * std::pow(8e3, k / 300.0);  // 1e-3 .. 8
        pi += format_double(i);
        for (const auto& ms : models)
            for (const auto& m : ms) pi += "," + format_double(m.density(i));
        pi += "\n";
    }
    return pi;
}

// model.json's fields of the P(v) used and, with --from, of the run's histogram and fits.
Json model_json(const Candidate& used, const std::string& reason, double restitution, double i_min,
                const SpeedDistribution& par, const FromRun* run, const std::string& csv_path) {
    Json j;
    j.add("p_v", used.words).add("p_v_kind", used.kind);
    if (!reason.empty()) j.add("p_v_reason", reason);
    j.add("mean_speed", speed_mean(used.pv)).add("restitution", restitution).add("i_min", i_min);
    j.add("v0", par.v0).add("s", par.s).add("v_star", par.v_star).add("lambda", par.lambda());
    if (!run) return j;
    const FromRun& r = *run;
    Json flux;
    flux.add("v0", r.fit_flux.v0).add("s", r.fit_flux.s).add("v_star", r.fit_flux.v_star)
        .add("lambda", r.fit_flux.lambda()).add("chi2", r.fit_flux_quality.chi2)
        .add("dof", r.fit_flux_quality.dof).add("chi2_per_dof", r.fit_flux_quality.per_dof());
    j.add("p_v_source", csv_path + " (" + r.speeds.data() + ")")
        .add("collisions", static_cast<std::int64_t>(r.speeds.collisions))
        .add("rare_on_frequent_collisions", static_cast<std::int64_t>(r.speeds.rare_on_frequent_collisions))
        .add("fit_chi2", r.fit_quality.chi2)
        .add("fit_dof", r.fit_quality.dof)
        .add("fit_chi2_per_dof", r.fit_quality.per_dof())
        .add("fit_flux", flux);
    return j;
}

// The other P(v), one block of rows each in model_ratio_comparison.csv, and their tables
// printed. Returns each one in words.
std::vector<std::string> write_comparison(const std::vector<Candidate>& candidates, double restitution,
                                          const std::vector<double>& smax, double i_min, const fs::path& out) {
    std::string csv;
    std::vector<std::string> words;
    for (std::size_t c = 1; c < candidates.size(); ++c) {
        const RatioTable t = ratio_table(candidates[c].pv, restitution, smax, i_min);
        std::stringstream rows(t.csv);
        std::string line;
        std::getline(rows, line);
        if (csv.empty()) csv = "p_v," + line + "\n";
        while (std::getline(rows, line)) csv += candidates[c].kind + "," + line + "\n";
        words.push_back(candidates[c].kind + ": " + candidates[c].words);
        std::cout << "\nfor comparison, P(v) " << candidates[c].words
                  << ", <v> = " << fmt("%.4g", speed_mean(candidates[c].pv)) << " (--pv " << candidates[c].kind
                  << "):\n\n"
                  << t.markdown;
    }
    write_file_atomic(out / "model_ratio_comparison.csv", csv);
    return words;
}

int model_command(std::vector<double> smax, const std::string& from, std::string pv_mode, SpeedDistribution given,
                  double restitution, double i_min, const fs::path& out) {
    FromRun r;
    if (int code = prepare_model(smax, from, pv_mode, given, restitution, out, r)) return code;
    const std::string csv_path = (fs::path(from) / "velocity.csv").string();
    const std::vector<Candidate> candidates = candidates_of(csv_path, r, given, !from.empty(), pv_mode);
    const std::string reason = from.empty() ? std::string() : reason_of(r, pv_mode);
    const SpeedDensity& pv = candidates.front().pv;
    write_file_atomic(out / "model_pi.csv", model_pi_csv(pv, restitution, smax));
    const RatioTable main = ratio_table(pv, restitution, smax, i_min);
    write_file_atomic(out / "model_ratio.csv", main.csv);
    if (from.empty()) {
        const auto& g = std::get<SpeedDistribution>(pv);
        std::cout << "impulse model: P(I_peak)/P(I_min), I_min = " << i_min << " <I>; P(v): v0 = " << g.v0
                  << ", s = " << g.s << ", v* = " << g.v_star << " (given), mu = " << restitution << "\n\n"
                  << main.markdown;
    } else {
        std::cout << "impulse model: P(I_peak)/P(I_min), I_min = " << i_min << " <I>, mu = " << restitution
                  << ", from " << from << "\nP(v): " << candidates.front().words << ", <v> = "
                  << fmt("%.4g", speed_mean(pv)) << "\nwhy: " << reason << "\n\n"
                  << main.markdown;
    }
    Json j = model_json(candidates.front(), reason, restitution, i_min, from.empty() ? given : r.fit,
                        from.empty() ? nullptr : &r, csv_path);
    if (!from.empty())
        j.add("comparison_p_v", write_comparison(candidates, restitution, smax, i_min, out))
            .add("comparison_file", "model_ratio_comparison.csv");
    write_file_atomic(out / "model.json", j.str() + "\n");
    std::cout << "\nwrote " << (out / "model_ratio.csv").string() << ", model_pi.csv, "
              << (from.empty() ? "" : "model_ratio_comparison.csv, ") << "model.json\n";
    return 0;
}

}  // namespace

void add_model_command(CLI::App& app, int& exit_code) {
    struct Args {
        std::vector<double> smax{1, 2, 5, 10, 20, 50, 100};
        std::string from, pv;
        SpeedDistribution given;
        double restitution = 0.9, i_min = 0.0075;
        std::string out = "model";
    };
    auto a = std::make_shared<Args>();
    CLI::App* m = app.add_subcommand("model", "The paper's P(I) model for a range of S_max");
    m->add_option("--smax", a->smax, "cluster-size scales S_max (default 1,2,5,10,20,50,100)")
        ->delimiter(',');
    m->add_option("--from", a->from,
                  "take P(v) from a run's velocity.csv and use its restitution and S_max");
    m->add_option("--pv", a->pv,
                  "with --from: the measured histogram (measured, the default), the parametric fit to it (fit), "
                  "or the fit of v times that form (fit-flux, vanishing at v = 0)")
        ->check(CLI::IsMember({"measured", "fit", "fit-flux"}));
    m->add_option("--v0", a->given.v0, "P(v): centre of the Gaussian core, sqrt(g d) (default 1)");
    m->add_option("--s", a->given.s, "P(v): width of the core, sqrt(g d) (default 0.4)");
    m->add_option("--vstar", a->given.v_star, "P(v): where the exponential tail starts (default 1.6)");
    m->add_option("--restitution", a->restitution, "mu; q = (1 + mu)/2 (default 0.9)");
    m->add_option("--i-min", a->i_min, "I_min in units of <I> (default 0.0075)");
    m->add_option("--out", a->out, "output folder (default model)");
    m->callback([a, m, &exit_code] {
        // A run gives its own P(v) and mu: options that would be ignored are refused.
        if (!a->from.empty())
            for (const char* o : {"--v0", "--s", "--vstar", "--restitution"})
                if (m->count(o)) {
                    std::cerr << "impulse: " << o << " is not used with --from (the run gives P(v) and mu)\n";
                    exit_code = 2;
                    return;
                }
        if (!(a->i_min > 0 && a->i_min < 1)) {
            std::cerr << "impulse: --i-min: " << a->i_min << " is not in (0, 1) (units of <I>)\n";
            exit_code = 2;
            return;
        }
        exit_code = model_command(a->smax, a->from, a->pv, a->given, a->restitution, a->i_min, a->out);
    });
}

}  // namespace impulse::cli
