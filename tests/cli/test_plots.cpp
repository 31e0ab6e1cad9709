// The plots the binary writes, read back from their SVG: a sweep over two keys draws one fit per
// value of the second key, through that group's own points, named key=value in the legend; and
// the small-I region of P(I) is shown on a logarithmic I axis with I_min where it belongs, in a
// run's impulse.svg and in the paper's fig1.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "cli_run.h"

namespace fs = std::filesystem;

namespace {

using namespace cli_run;

fs::path scratch(const std::string& name) { return scratch_in("impulse-plots", name); }

Result impulse(const std::string& args) { return run_impulse(scratch("io"), args, "/dev/null"); }

// The SVG's elements of one class, one per line as the writer puts them, with their attributes.
struct Element {
    std::string line;
    std::string attr(const std::string& name) const {
        const std::regex re(" " + name + "=\"([^\"]*)\"");
        std::smatch m;
        return std::regex_search(line, m, re) ? m[1].str() : std::string();
    }
    double num(const std::string& name) const { return std::stod(attr(name)); }
    std::vector<std::pair<double, double>> points() const {
        std::vector<std::pair<double, double>> p;
        std::stringstream ss(attr("points"));
        for (std::string xy; ss >> xy;) {
            const auto comma = xy.find(',');
            p.emplace_back(std::stod(xy.substr(0, comma)), std::stod(xy.substr(comma + 1)));
        }
        return p;
    }
    std::string text() const {  // the character data, tags (tspans) removed
        const auto open = line.find('>');
        return std::regex_replace(line.substr(open + 1), std::regex("<[^>]*>"), "");
    }
};
std::vector<Element> elements(const std::string& svg, const std::string& tag, const std::string& cls) {
    std::vector<Element> out;
    std::stringstream in(svg);
    for (std::string line; std::getline(in, line);)
        if (line.rfind("<" + tag + " class=\"" + cls + "\"", 0) == 0) out.push_back({line});
    return out;
}

// sweep.csv as text cells by column name.
std::map<std::string, std::vector<std::string>> csv_columns(const fs::path& p) {
    std::stringstream in(slurp(p));
    std::string line;
    std::getline(in, line);
    std::vector<std::string> names;
    std::stringstream h(line);
    for (std::string n; std::getline(h, n, ',');) names.push_back(n);
    std::map<std::string, std::vector<std::string>> c;
    while (std::getline(in, line)) {
        std::stringstream r(line + ",");
        for (std::size_t k = 0; k < names.size(); ++k) {
            std::string cell;
            std::getline(r, cell, ',');
            c[names[k]].push_back(cell);
        }
    }
    return c;
}

// Distance in pixels from (x, y) to the straight line through a polyline's two ends.
double off_line(const Element& line, double x, double y) {
    const auto p = line.points();
    const double dx = p.back().first - p.front().first, dy = p.back().second - p.front().second;
    return std::fabs(dy * (x - p.front().first) - dx * (y - p.front().second)) / std::hypot(dx, dy);
}

// Where I_min lies on the inset's logarithmic I axis, from the pixel positions of its decade
// labels 10^k (the only tick labels of the figure with a superscript), against the I_min mark:
// the one grey dashed curve.
void check_i_min_mark(const std::string& svg, double i_min) {
    std::vector<std::pair<int, double>> decades;  // exponent, pixel x
    for (const Element& t : elements(svg, "text", "tick-label-x"))
        if (t.line.find("class=\"sup\"") != std::string::npos) {
            std::string e = t.text().substr(2);  // "10−2": the exponent after "10"
            if (e.rfind("−", 0) == 0) e = "-" + e.substr(std::string("−").size());
            decades.emplace_back(std::stoi(e), t.num("x"));
        }
    REQUIRE(decades.size() >= 2);
    const auto [k0, x0] = decades.front();
    const auto [k1, x1] = decades.back();
    REQUIRE(k1 > k0);
    const double want = x0 + (std::log10(i_min) - k0) / (k1 - k0) * (x1 - x0);
    std::vector<Element> marks;
    for (const Element& l : elements(svg, "polyline", "curve"))
        if (l.attr("stroke") == "#787878" && !l.attr("stroke-dasharray").empty()) marks.push_back(l);
    REQUIRE(marks.size() == 1);
    const auto p = marks[0].points();
    CHECK(p.front().first == Approx(p.back().first).margin(0.01));  // vertical
    CHECK(p.front().first == Approx(want).margin(1.0));            // labels sit on whole pixels
}

}  // namespace

TEST_CASE("a sweep over two keys draws one fit per value of the second key, through that group's points, named in the legend", "[cli]") {
    const fs::path out = scratch("two-keys");
    REQUIRE(impulse("sweep --vary hopper.opening=9,12 --vary hopper.sieve_reflect=0.4,0.8 --events 1e5 --jobs 2 -q --out " +
                    out.string())
                .code == 0);
    const auto csv = csv_columns(out / "sweep.csv");
    // The groups as sweep.csv has them: the rows with a flow velocity and a ratio, by sieve_reflect.
    std::map<std::string, int> group_size;
    for (std::size_t k = 0; k < csv.at("hopper.sieve_reflect").size(); ++k)
        if (!csv.at("flow_velocity")[k].empty() && !csv.at("ratio_peak_min")[k].empty())
            ++group_size[csv.at("hopper.sieve_reflect")[k]];
    REQUIRE(group_size.size() == 2);

    const std::string svg = slurp(out / "ratio.svg");
    std::vector<Element> fits;
    for (const Element& l : elements(svg, "polyline", "curve"))
        if (!l.attr("stroke-dasharray").empty()) fits.push_back(l);
    REQUIRE(fits.size() == group_size.size());
    CHECK(fits[0].attr("stroke") != fits[1].attr("stroke"));
    const auto markers = elements(svg, "circle", "marker");
    std::size_t points = 0;
    for (const auto& [value, n] : group_size) points += static_cast<std::size_t>(n);
    CHECK(markers.size() == points);
    // Each fit has its group's points in its colour, and (two points per group) passes through them.
    std::map<std::string, int> per_colour;
    for (const Element& m : markers) {
        ++per_colour[m.attr("fill")];
        for (const Element& f : fits)
            if (f.attr("stroke") == m.attr("fill")) CHECK(off_line(f, m.num("cx"), m.num("cy")) < 1.0);
    }
    for (const Element& f : fits) CHECK(per_colour[f.attr("stroke")] == 2);
    // The legend names each group key=value, the key's underscore printed (no subscript).
    std::set<std::string> legend;
    for (const Element& t : elements(svg, "text", "legend-text")) {
        legend.insert(t.text());
        if (t.text().rfind("hopper.", 0) == 0) CHECK(t.line.find("<tspan") == std::string::npos);
    }
    for (const auto& [value, n] : group_size) CHECK(legend.count("hopper.sieve_reflect=" + value) == 1);
}

TEST_CASE("P(I)'s small-I region on a logarithmic I axis, I_min marked where it lies: impulse.svg and fig1", "[cli]") {
    const fs::path run = scratch("run");
    REQUIRE(impulse("run --events 2e5 --set output.movie=false -q --out " + run.string()).code == 0);
    {
        INFO("impulse.svg");
        check_i_min_mark(slurp(run / "impulse.svg"), 0.0075);
    }
    const fs::path paper = scratch("paper");
    REQUIRE(impulse("paper --quick --quiet --out " + paper.string()).code == 0);
    const std::string fig1 = slurp(paper / "fig1_impulse.svg");
    INFO("fig1_impulse.svg");
    check_i_min_mark(fig1, 0.0075);
    // Beside it, the ratio inset still: its points.
    CHECK(!elements(fig1, "circle", "marker").empty());
}
