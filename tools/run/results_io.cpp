#include "run/results_io.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "scene_keys.h"

namespace impulse::cli {

std::string slurp(const std::filesystem::path& p) {
    std::ifstream in(p);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

std::string read_bounded_file(const std::filesystem::path& f, std::uintmax_t max_bytes, const std::string& what,
                              const std::string& limit, std::string& bytes) {
    std::error_code ec;
    const auto st = std::filesystem::status(f, ec);
    if (ec && ec != std::errc::no_such_file_or_directory) return f.string() + ": " + ec.message();  // a link loop
    if (ec || !std::filesystem::exists(st)) return f.string() + ": no such file";
    if (!std::filesystem::is_regular_file(st)) return f.string() + ": not a regular file";
    const std::uintmax_t size = std::filesystem::file_size(f, ec);
    if (!ec && size > max_bytes)
        return f.string() + ": " + std::to_string(size) + " bytes; " + what + " is at most " + limit + " (this is not one)";
    std::ifstream in(f, std::ios::binary);
    if (ec || !in) return f.string() + ": cannot read it";
    bytes.assign(static_cast<std::size_t>(size), '\0');
    in.read(bytes.data(), static_cast<std::streamsize>(size));
    if (static_cast<std::uintmax_t>(in.gcount()) != size) return f.string() + ": cannot read it";
    return "";
}

namespace {

using nlohmann::ordered_json;

double number(const std::string& t) {
    if (t.empty()) return std::nan("");
    char* end = nullptr;
    const double v = std::strtod(t.c_str(), &end);
    return end == t.c_str() ? std::nan("") : v;
}

// The parsed summary. The readers ask for one field at a time, a dozen per summary: the last
// text parsed is kept (per thread: sweeps and studies read from several).
const ordered_json& parsed(const std::string& text) {
    thread_local std::string last_text;
    thread_local ordered_json last = ordered_json::object();
    if (text == last_text) return last;
    ordered_json doc = ordered_json::object();
    if (!text.empty()) {
        try {
            doc = ordered_json::parse(text);
        } catch (const ordered_json::exception& e) {
            std::string what = e.what();  // "[json.exception.parse_error.101] parse error at ..."
            if (const auto b = what.find("] "); b != std::string::npos) what.erase(0, b + 2);
            throw std::runtime_error("summary.json is damaged: " + what);
        }
        if (!doc.is_object()) throw std::runtime_error("summary.json is damaged: not a JSON object");
    }
    last = std::move(doc);
    last_text = text;
    return last;
}

const ordered_json* field(const ordered_json& o, const std::string& key) {
    if (!o.is_object()) return nullptr;
    const auto it = o.find(key);
    return it == o.end() ? nullptr : &*it;
}

std::string scalar_text(const ordered_json* v) {
    if (!v) return "";
    if (v->is_string()) return v->get<std::string>();
    if (v->is_boolean()) return v->get<bool>() ? "true" : "false";
    // As the summary's writer wrote it, so that sweep.csv holds the same digits.
    if (v->is_number_unsigned()) return std::to_string(v->get<std::uint64_t>());
    if (v->is_number_integer()) return std::to_string(v->get<std::int64_t>());
    if (v->is_number_float()) return format_double(v->get<double>());
    return "";  // null (not measured), an object or an array
}

double number_of(const ordered_json* v) {
    if (!v || !v->is_number()) return std::nan("");
    return v->get<double>();
}

}  // namespace

std::string summary_field(const std::string& json, const std::string& key) {
    return scalar_text(field(parsed(json), key));
}

double summary_number(const std::string& json, const std::string& key) {
    return number_of(field(parsed(json), key));
}

double summary_nested(const std::string& json, const std::string& object, const std::string& key) {
    const ordered_json* o = field(parsed(json), object);
    return o ? number_of(field(*o, key)) : std::nan("");
}

std::string summary_nested_text(const std::string& json, const std::string& object, const std::string& key) {
    const ordered_json* o = field(parsed(json), object);
    return o ? scalar_text(field(*o, key)) : "";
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
