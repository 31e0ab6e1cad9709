#include "results_io.h"

#include <cmath>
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

}  // namespace impulse::cli
