// impulse model [--smax S1,S2,...] [--from RUN_DIR] [--v0 V --s S --vstar V] [--restitution MU]
//               [--i-min I] [--out DIR]
// The paper's P(I) model (engine/model.h) for a list of S_max: variants A and B (discrete comb)
// and C (flat bar). P(v) is given, or fitted to a run's approach speeds (--from: velocity.csv,
// the speeds of rare disks hitting frequent ones when there are enough, else all), whose
// restitution and measured S_max are then used too. Writes model_pi.csv (P(i) on a log grid),
// model_ratio.csv (ratio vs 1/S_max) and model.json (the P(v) used), and prints the ratios.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <regex>
#include <sstream>

#include "commands.h"
#include "model.h"
#include "output.h"
#include "scene_file.h"
#include "scene_keys.h"

namespace impulse::cli {

namespace {

namespace fs = std::filesystem;

struct FromRun {
    SpeedDistribution pv;
    double restitution = 0.9;
    double s_max = 0;
    std::string source;
};

// Reads RUN_DIR/velocity.csv, scene.resolved.toml and summary.json. Returns an error message.
std::string read_run(const fs::path& dir, FromRun& r) {
    std::ifstream in(dir / "velocity.csv");
    if (!in) return (dir / "velocity.csv").string() + ": cannot read (a run with analysis.impulses)";
    std::string header;
    std::getline(in, header);
    if (header.rfind("v,count_all,", 0) != 0)
        return (dir / "velocity.csv").string() + ": not an impulse velocity.csv";
    std::vector<double> v, all, mixed;
    for (std::string line; std::getline(in, line);) {
        std::vector<double> f;
        std::stringstream ss(line);
        for (std::string cell; std::getline(ss, cell, ',');) f.push_back(std::stod(cell));
        if (f.size() < 7) return (dir / "velocity.csv").string() + ": short row";
        v.push_back(f[0]);
        all.push_back(f[1]);
        mixed.push_back(f[4]);
    }
    double n_mixed = 0;
    for (double c : mixed) n_mixed += c;
    r.source = n_mixed >= 1000 ? "rare_on_frequent" : "all";
    r.pv = fit_speed_distribution(v, n_mixed >= 1000 ? mixed : all);
    SceneSource src;
    src.file = (dir / "scene.resolved.toml").string();
    SceneResult scene = load_scene(src);
    if (!scene.error.empty()) return scene.error;
    r.restitution = scene.scene.physics.restitution;
    std::ifstream sj(dir / "summary.json");
    std::stringstream buf;
    buf << sj.rdbuf();
    std::smatch m;
    const std::string text = buf.str();
    if (std::regex_search(text, m, std::regex("\"s_max\": ([0-9.eE+-]+)"))) r.s_max = std::stod(m[1]);
    return {};
}

std::string opt(const std::optional<double>& x) { return x ? format_double(*x) : ""; }

int model_command(std::vector<double> smax, const std::string& from, SpeedDistribution pv,
                  double restitution, double i_min, const fs::path& out) {
    std::string source = "given";
    if (!from.empty()) {
        FromRun r;
        if (auto err = read_run(from, r); !err.empty()) {
            std::cerr << "impulse: " << err << "\n";
            return 2;
        }
        pv = r.pv;
        restitution = r.restitution;
        source = "fit to " + (fs::path(from) / "velocity.csv").string() + " (" + r.source + ")";
        if (r.s_max > 0) smax.push_back(r.s_max);
    }
    if (!(pv.s > 0) || !(pv.v_star > pv.v0) || !(pv.v0 >= 0)) {
        std::cerr << "impulse: P(v) needs s > 0 and vstar > v0 >= 0\n";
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
    write_file_atomic(out / "model_pi.csv", pi);

    std::string ratio = "s_max,inv_s_max,ratio_A,ratio_B,ratio_C,ratio_B_bin,mean_impulse_B\n";
    std::cout << "impulse model: P(I_peak)/P(I_min), I_min = " << i_min << " <I>; P(v): v0 = "
              << pv.v0 << ", s = " << pv.s << ", v* = " << pv.v_star << " (" << source
              << "), mu = " << restitution << "\n\n| S_max | 1/S_max | A | B | C | B (bin) |\n"
              << "|---|---|---|---|---|---|\n";
    for (std::size_t k = 0; k < smax.size(); ++k) {
        const auto a = models[k][0].ratio(i_min), b = models[k][1].ratio(i_min),
                   c = models[k][2].ratio(i_min), bb = models[k][1].ratio(i_min, true);
        ratio += format_double(smax[k]) + "," + format_double(1 / smax[k]) + "," + opt(a) + "," +
                 opt(b) + "," + opt(c) + "," + opt(bb) + "," +
                 format_double(models[k][1].mean_impulse()) + "\n";
        char line[256];
        auto show = [](const std::optional<double>& x) {
            char b2[32];
            if (x) std::snprintf(b2, sizeof b2, "%.2f", *x);
            else std::snprintf(b2, sizeof b2, "monotone");
            return std::string(b2);
        };
        std::snprintf(line, sizeof line, "| %g | %.4g | %s | %s | %s | %s |\n", smax[k], 1 / smax[k],
                      show(a).c_str(), show(b).c_str(), show(c).c_str(), show(bb).c_str());
        std::cout << line;
    }
    write_file_atomic(out / "model_ratio.csv", ratio);
    Json j;
    j.add("v0", pv.v0).add("s", pv.s).add("v_star", pv.v_star).add("lambda", pv.lambda())
        .add("restitution", restitution).add("i_min", i_min).add("p_v_source", source);
    write_file_atomic(out / "model.json", j.str() + "\n");
    std::cout << "\nwrote " << (out / "model_ratio.csv").string() << ", model_pi.csv, model.json\n";
    return 0;
}

}  // namespace

void add_model_command(CLI::App& app, int& exit_code) {
    struct Args {
        std::vector<double> smax{1, 2, 5, 10, 20, 50, 100};
        std::string from;
        SpeedDistribution pv;
        double restitution = 0.9, i_min = 0.0075;
        std::string out = "model";
    };
    auto a = std::make_shared<Args>();
    CLI::App* m = app.add_subcommand("model", "The paper's P(I) model for a range of S_max");
    m->add_option("--smax", a->smax, "cluster-size scales S_max (default 1,2,5,10,20,50,100)")
        ->delimiter(',');
    m->add_option("--from", a->from,
                  "fit P(v) to a run's velocity.csv and use its restitution and S_max");
    m->add_option("--v0", a->pv.v0, "P(v): centre of the Gaussian core, sqrt(g d) (default 1)");
    m->add_option("--s", a->pv.s, "P(v): width of the core, sqrt(g d) (default 0.4)");
    m->add_option("--vstar", a->pv.v_star, "P(v): where the exponential tail starts (default 1.6)");
    m->add_option("--restitution", a->restitution, "mu; q = (1 + mu)/2 (default 0.9)");
    m->add_option("--i-min", a->i_min, "I_min in units of <I> (default 0.0075)");
    m->add_option("--out", a->out, "output folder (default model)");
    m->callback([a, &exit_code] {
        exit_code = model_command(a->smax, a->from, a->pv, a->restitution, a->i_min, a->out);
    });
}

}  // namespace impulse::cli
