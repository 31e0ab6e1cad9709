#include "run/results_io.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <sstream>

namespace impulse::cli {

std::string slurp(const std::filesystem::path& p) {
    std::ifstream in(p);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

std::string summary_field(const std::string& json, const std::string& key) {
    std::smatch m;
    if (std::regex_search(json, m, std::regex("\n  \"" + key + "\": ([^,\n]*)"))) return m[1];
    return "";
}

namespace {
double number(const std::string& t) {
    if (t.empty()) return std::nan("");
    char* end = nullptr;
    const double v = std::strtod(t.c_str(), &end);
    return end == t.c_str() ? std::nan("") : v;
}
}  // namespace

double summary_number(const std::string& json, const std::string& key) { return number(summary_field(json, key)); }

double summary_nested(const std::string& json, const std::string& object, const std::string& key) {
    std::smatch m;
    if (!std::regex_search(json, m, std::regex("\"" + object + "\": \\{([^}]*)\\}"))) return std::nan("");
    const std::string inner = m[1];
    if (!std::regex_search(inner, m, std::regex("\"" + key + "\": ([^,\n}]*)"))) return std::nan("");
    return number(m[1]);
}

Columns read_csv(const std::filesystem::path& p) {
    Columns c;
    std::ifstream in(p);
    std::string line;
    if (!std::getline(in, line)) return c;
    std::vector<std::string> names;
    {
        std::stringstream ss(line);
        for (std::string n; std::getline(ss, n, ',');) names.push_back(n);
    }
    for (const auto& n : names) c[n];
    while (std::getline(in, line)) {
        std::stringstream ss(line);
        std::size_t k = 0;
        for (std::string cell; std::getline(ss, cell, ',') && k < names.size(); ++k) c[names[k]].push_back(number(cell));
    }
    return c;
}

std::string ApproachSpeeds::describe() const {
    char b[64];
    std::snprintf(b, sizeof b, "%.0f", collisions);
    return std::string("measured ") + (rare_on_frequent ? "rare-on-frequent" : "all") +
           " approach speeds (flux-weighted, " + std::to_string(v.size()) + " bins), " + b + " collisions";
}

std::string ApproachSpeeds::why() const {
    char b[128];
    if (rare_on_frequent)
        std::snprintf(b, sizeof b, "at least %.0f rare-on-frequent collisions", kMinRareOnFrequent);
    else
        std::snprintf(b, sizeof b, "only %.0f rare-on-frequent collisions (fewer than %.0f), so all of them",
                      rare_on_frequent_collisions, kMinRareOnFrequent);
    return b;
}

std::string read_approach_speeds(const std::filesystem::path& dir, ApproachSpeeds& s) {
    const std::filesystem::path f = dir / "velocity.csv";
    {
        std::ifstream in(f);
        std::string header;
        if (!in || !std::getline(in, header)) return f.string() + ": cannot read (a run with analysis.impulses)";
        if (header.rfind("v,count_all,", 0) != 0) return f.string() + ": not an impulse velocity.csv";
    }
    const Columns c = read_csv(f);
    if (!c.count("count_rare_on_frequent")) return f.string() + ": no count_rare_on_frequent column";
    const auto& v = c.at("v");
    const auto& all = c.at("count_all");
    const auto& mixed = c.at("count_rare_on_frequent");
    if (v.size() < 2 || all.size() != v.size() || mixed.size() != v.size())
        return f.string() + ": short rows or fewer than two bins";
    for (std::size_t k = 0; k < v.size(); ++k)
        if (!std::isfinite(v[k]) || !(all[k] >= 0) || !(mixed[k] >= 0))
            return f.string() + ": row " + std::to_string(k + 2) + " is not numeric";
    double n_all = 0, n_mixed = 0;
    for (std::size_t k = 0; k < v.size(); ++k) {
        n_all += all[k];
        n_mixed += mixed[k];
    }
    s.v = v;
    s.rare_on_frequent = n_mixed >= kMinRareOnFrequent;
    s.count = s.rare_on_frequent ? mixed : all;
    s.collisions = s.rare_on_frequent ? n_mixed : n_all;
    s.rare_on_frequent_collisions = n_mixed;
    if (!(s.collisions > 0)) return f.string() + ": no collisions";
    return "";
}

std::vector<std::int64_t> cluster_counts(const std::filesystem::path& dir) {
    const Columns c = read_csv(dir / "clusters.csv");
    std::vector<std::int64_t> count;
    if (!c.count("s")) return count;
    const auto& s = c.at("s");
    const auto& n = c.at("count");
    std::int64_t top = 0;
    for (double v : s) top = std::max(top, static_cast<std::int64_t>(v));
    count.assign(static_cast<std::size_t>(top + 1), 0);
    for (std::size_t k = 0; k < s.size(); ++k) count[static_cast<std::size_t>(s[k])] = static_cast<std::int64_t>(n[k]);
    return count;
}

}  // namespace impulse::cli
