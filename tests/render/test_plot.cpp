// Plot typography and the SVG backend: label markup, 10^k labels on log axes, subscripts drawn
// smaller and lower (measured on the rendered pixels against the pieces drawn alone), legend
// swatches drawn as their curves, and the SVG checked by Python's XML parser against the layout.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "canvas.h"
#include "fixtures.h"
#include "gl_context.h"
#include "plot.h"
#include "run/figures.h"

using namespace impulse;
using namespace impulse::render;

namespace {

Canvas& canvas() { return test::shared_canvas(); }

// Darkness summed over the frame and the rows holding ink: black text on white.
struct Ink {
    double sum = 0;
    int top = -1, bottom = -1;  // first and last rows with ink
};
Ink ink(const Image& img) {
    Ink k;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            const double d = (255.0 - img.rgba[(static_cast<std::size_t>(y) * img.width + x) * 4]) / 255.0;
            k.sum += d;
            if (d > 0.25) {
                if (k.top < 0) k.top = y;
                k.bottom = y;
            }
        }
    return k;
}

constexpr float kSize = 40;
constexpr Rgba kBlack{0, 0, 0, 255};

Image draw_spans(const std::vector<TextSpan>& spans) {
    canvas().begin(300, 120, {255, 255, 255, 255}, Antialias::Smooth);
    canvas().text(spans, {20, 30}, kSize, kBlack);
    return canvas().end();
}
Image draw_label(const std::string& label) {
    std::vector<TextSpan> s;
    for (const auto& r : text_runs(label)) s.push_back({r.text, run_size(r, kSize), run_rise(r, kSize)});
    return draw_spans(s);
}
Image draw_plain(const std::string& text, float size = kSize) { return draw_spans({{text, size, 0}}); }

template <class T>
std::vector<const T*> items(const PlotDrawing& d, Role role) {
    std::vector<const T*> out;
    for (const auto& i : d.items)
        if (auto* p = std::get_if<T>(&i); p && p->role == role) out.push_back(p);
    return out;
}

using test::synthetic_results;

using ImpulseCurveList = std::vector<cli::ImpulseCurve>;

const std::vector<cli::RatioPoint> kRatio = {{0.83, 0.02, 26.0, 2.5}, {1.19, 0.02, 27.8, 2.6}, {1.56, 0.03, 28.7, 2.8},
                                             {1.95, 0.03, 33.1, 3.0}, {2.40, 0.04, 34.1, 3.5}};

}  // namespace

TEST_CASE("label markup: subscripts end at a space, ')' or a closing brace, lone marks stay") {
    using R = std::vector<TextRun>;
    auto same = [](const R& a, const R& b) {
        if (a.size() != b.size()) return false;
        for (std::size_t k = 0; k < a.size(); ++k)
            if (a[k].text != b[k].text || a[k].shift != b[k].shift) return false;
        return true;
    };
    CHECK(same(text_runs("P(I_peak)/P(I_min)"), R{{"P(I", 0}, {"peak", -1}, {")/P(I", 0}, {"min", -1}, {")", 0}}));
    CHECK(same(text_runs("S_max = 12"), R{{"S", 0}, {"max", -1}, {" = 12", 0}}));
    CHECK(same(text_runs("v_f / √(gd)"), R{{"v", 0}, {"f", -1}, {" / √(gd)", 0}}));
    CHECK(same(text_runs("x_{a b}c"), R{{"x", 0}, {"a b", -1}, {"c", 0}}));
    CHECK(same(text_runs("10^{−3}"), R{{"10", 0}, {"−3", 1}}));
    CHECK(same(text_runs("a_ b_"), R{{"a_ b_", 0}}));  // nothing to lower: printed as written
    CHECK(same(text_runs("plain"), R{{"plain", 0}}));
    // Escaped marks print as themselves: a scene key in a legend.
    CHECK(same(text_runs(literal_label("hopper.sieve_reflect=0.4")), R{{"hopper.sieve_reflect=0.4", 0}}));
    CHECK(same(text_runs(literal_label("a^b") + "_c"), R{{"a^b", 0}, {"c", -1}}));
}

TEST_CASE("log axes label every decade 10^k, linear axes plain numbers") {
    PlotSpec p;
    p.x.title = "x";
    p.y.title = "y";
    p.y.log = true;
    Series s;
    s.x = {0, 1, 2, 3};
    s.y = {0.002, 0.03, 4, 600};  // 10^-3 .. 10^3: the old labels mixed 0.01 with 10⁻³
    p.series.push_back(s);
    const PlotDrawing d = layout_plot(canvas(), p);
    const auto ys = items<DrawText>(d, Role::TickLabelY);
    REQUIRE(ys.size() == 7);
    for (std::size_t k = 0; k < ys.size(); ++k) {
        const int e = static_cast<int>(k) - 3;  // from the bottom: 10^-3 first
        INFO(ys[k]->source);
        REQUIRE(ys[k]->runs.size() == 2);
        CHECK(ys[k]->runs[0].text == "10");
        CHECK(ys[k]->runs[0].shift == 0);
        CHECK(ys[k]->runs[1].shift == 1);
        CHECK(ys[k]->runs[1].text == (e < 0 ? "−" : "") + std::to_string(std::abs(e)));
    }
    for (const auto* t : items<DrawText>(d, Role::TickLabelX)) {
        REQUIRE(t->runs.size() == 1);
        CHECK(t->runs[0].text.find_first_not_of("0123456789.-") == std::string::npos);
    }
}

TEST_CASE("a subscript is drawn smaller and lower, with no underscore glyph") {
    // Independent pieces: "I" and "max" drawn alone at the sizes the subscript uses.
    const Ink sub = ink(draw_label("I_max"));
    const Ink i = ink(draw_plain("I")), max_small = ink(draw_plain("max", 0.7f * kSize));
    const Ink literal = ink(draw_plain("I_max")), plain = ink(draw_plain("Imax"));
    // All the ink is the I's and the small "max"'s: no underscore, no full-size letters.
    CHECK(sub.sum == Approx(i.sum + max_small.sum).epsilon(0.03));
    CHECK(literal.sum > 1.2 * sub.sum);
    // "max" sits below the baseline (the I's bottom) by the subscript's drop, 0.2 em.
    CHECK(plain.bottom == i.bottom);
    CHECK(sub.bottom - i.bottom == Approx(0.2 * kSize).margin(1.5));
    // The brace form draws the same pixels.
    const Image a = draw_label("I_max"), b = draw_label("I_{max}");
    CHECK(a.rgba == b.rgba);
}

TEST_CASE("a superscript exponent is raised above the digits it follows") {
    const Ink ten = ink(draw_plain("10")), power = ink(draw_label("10^{3}"));
    CHECK(power.bottom == ten.bottom);      // the 3 ends above the baseline
    CHECK(ten.top - power.top >= 3);           // and rises above the 10
    CHECK(power.sum < ten.sum + ink(draw_plain("3")).sum);  // smaller than a full-size 3
}

TEST_CASE("legend swatches are drawn as their curves: dashes with gaps, markers, both") {
    PlotSpec p;
    p.x.title = "x";
    p.y.title = "y";
    const std::vector<double> xs{0, 1, 2, 3};
    Series solid, dashed, markers, both;
    solid.label = "solid";
    dashed.label = "dashed";
    dashed.dashed = true;
    dashed.colour = series_colour(1);
    markers.label = "markers";
    markers.line = false;
    markers.markers = true;
    both.label = "both";
    both.markers = true;
    for (Series* s : {&solid, &dashed, &markers, &both}) {
        s->x = xs;
        s->y = {0.1, 0.2, 0.3, 0.4};
        p.series.push_back(*s);
    }
    p.legend = Corner::BottomRight;
    const PlotDrawing d = layout_plot(canvas(), p);
    const auto lines = items<DrawLine>(d, Role::Swatch);
    const auto disks = items<DrawDisk>(d, Role::Swatch);
    REQUIRE(lines.size() == 3);  // solid, dashed, both
    REQUIRE(disks.size() == 2);  // markers, both
    CHECK(lines[0]->dash == 0);
    CHECK(lines[1]->dash > 0);
    CHECK(lines[2]->dash == 0);
    CHECK(disks[0]->centre.y > lines[1]->points[0].y);  // the marker-only row comes after the dashed one

    // On the pixels: along the dashed swatch's centre line the colour stops and starts again;
    // along the solid one it never stops.
    Image img;
    draw_plot(canvas(), d, img);
    auto runs_along = [&](const DrawLine& l) {
        const int y = static_cast<int>(std::lround(l.points[0].y));
        int runs = 0, gap = 0;
        bool in = false;
        for (int x = static_cast<int>(l.points[0].x) + 1; x < static_cast<int>(l.points[1].x) - 1; ++x) {
            const std::uint8_t g = img.rgba[(static_cast<std::size_t>(y) * img.width + x) * 4 + 1];
            const bool on = g < 200;  // white legend box vs the curve's colour
            if (on && !in) ++runs;
            if (!on) ++gap;
            in = on;
        }
        return std::make_pair(runs, gap);
    };
    const auto [solid_runs, solid_gap] = runs_along(*lines[0]);
    CHECK(solid_runs == 1);
    CHECK(solid_gap == 0);
    const auto [dash_runs, dash_gap] = runs_along(*lines[1]);
    CHECK(dash_runs >= 2);
    CHECK(dash_gap >= 5);
}

TEST_CASE("a ratio plot of groups: each group's points and fit in its colour, the fit through collinear points, one group as ratio_plot") {
    // Two groups on straight lines, ratio = 2 + 10 v_f and 5 + 8 v_f, so each weighted fit passes
    // through its own points whatever their errors.
    std::vector<cli::RatioGroup> groups(2);
    groups[0].label = "a=1";
    groups[1].label = "a=2";
    for (double v : {0.5, 1.0, 1.5, 2.0}) groups[0].points.push_back({v, 0.02, 2 + 10 * v, 0.5 + v});
    for (double v : {0.7, 1.3, 2.2}) groups[1].points.push_back({v, 0.02, 5 + 8 * v, 1.0});
    const PlotDrawing d = layout_plot(canvas(), cli::ratio_groups_plot(groups, "groups"));
    const auto fits = items<DrawLine>(d, Role::Curve);
    REQUIRE(fits.size() == 2);
    const auto markers = items<DrawDisk>(d, Role::Marker);
    CHECK(markers.size() == 7);
    auto same_colour = [](Rgba a, Rgba b) { return a.r == b.r && a.g == b.g && a.b == b.b && a.a == b.a; };
    CHECK(!same_colour(fits[0]->colour, fits[1]->colour));
    for (std::size_t g = 0; g < 2; ++g) {
        INFO("group " << g);
        const DrawLine& f = *fits[g];
        CHECK(f.dash > 0);
        int own = 0;
        for (const DrawDisk* m : markers) {
            if (!same_colour(m->fill, f.colour)) continue;
            ++own;
            const P2 a = f.points.front(), b = f.points.back();
            const float off = std::fabs((b.y - a.y) * (m->centre.x - a.x) - (b.x - a.x) * (m->centre.y - a.y)) /
                              std::hypot(b.x - a.x, b.y - a.y);
            CHECK(off < 0.05f);
        }
        CHECK(own == static_cast<int>(groups[g].points.size()));
    }
    std::vector<std::string> legend;
    for (const DrawText* t : items<DrawText>(d, Role::LegendText)) legend.push_back(t->source);
    REQUIRE(legend.size() == 4);  // each group's points, then its fit
    CHECK(legend[0] == "a=1");
    CHECK(legend[1].find("weighted linear fit") == 0);
    CHECK(legend[2] == "a=2");
    // One group (a sweep over one key) keeps the single plot's look: blue "simulation" points
    // and a red fit (the golden plot_ratio holds its pixels).
    const PlotDrawing one = layout_plot(canvas(), cli::ratio_groups_plot({{"a=1", kRatio}}, "one"));
    CHECK(items<DrawText>(one, Role::LegendText).front()->source == "simulation");
    CHECK(same_colour(items<DrawDisk>(one, Role::Marker).front()->fill, series_colour(0)));
    CHECK(same_colour(items<DrawLine>(one, Role::Curve).front()->colour, series_colour(1)));
}

TEST_CASE("the SVG is well-formed and holds what the layout drew (Python's XML parser)") {
    auto inset_figure = [] {
        PlotSpec f = cli::impulse_family_plot({{"v_f = 1.2", {0.5, 1, 2, 3}, {0.5, 0.3, 0.05, 0.01}},
                                               {"v_f = 2.4", {0.5, 1, 2, 3}, {0.4, 0.35, 0.08, 0.02}}},
                                              "family & inset <with> \"quotes\"");
        f.insets.push_back({std::make_shared<PlotSpec>(cli::ratio_plot(kRatio, ""))});
        return f;
    };
    auto loglog_figure = [] {  // like the small-impulse study's figure (a): both axes logarithmic
        ImpulseCurveList curves;
        for (int c = 0; c < 2; ++c) {
            cli::ImpulseCurve k{"v_f = " + std::to_string(c + 1), {}, {}};
            for (double x = 1e-4; x < 10; x *= 1.5) {
                k.i.push_back(x);
                k.p.push_back((0.2 + 0.1 * c) * std::exp(-x) * (1 + 0.3 * std::pow(x, 0.5)));
            }
            curves.push_back(k);
        }
        PlotSpec f = cli::impulse_family_plot(curves, "log-log");
        f.x.log = true;
        f.x.lo = 1e-4;
        f.x.hi = 10;
        return f;
    };
    struct Case {
        const char* name;
        PlotSpec spec;
        const char *log_x, *log_y;  // "null": the inset's axes differ from the figure's, not checked
    };
    const std::vector<Case> cases = {
        // Its inset has a logarithmic I axis: the x labels are of two kinds, not checked.
        {"impulse", cli::impulse_plot(synthetic_results(), 0.0075, "P(I), synthetic"), "null", "true"},
        {"clusters", cli::cluster_plot(synthetic_results(), "clusters, synthetic"), "false", "true"},
        {"ratio", cli::ratio_plot(kRatio, "ratio, fixed points"), "false", "false"},
        {"inset", inset_figure(), "null", "null"},
        {"loglog", loglog_figure(), "true", "true"},
    };
    const std::filesystem::path dir = std::filesystem::path(IMPULSE_BINARY_DIR) / "svg-check";
    std::filesystem::create_directories(dir);
    for (const auto& c : cases) {
        INFO(c.name);
        const PlotDrawing d = layout_plot(canvas(), c.spec);
        std::size_t texts = 0, dashed_swatches = 0;
        for (const auto& i : d.items) {
            texts += std::holds_alternative<DrawText>(i);
            if (auto* l = std::get_if<DrawLine>(&i); l && l->role == Role::Swatch && l->dash > 0) ++dashed_swatches;
        }
        CHECK(!items<DrawLine>(d, Role::Curve).empty());
        const std::string svg = plot_svg(d);
        const auto base = dir / c.name;
        Image img;  // the PNG beside it, to compare by eye (rsvg-convert NAME.svg -o NAME.svg.png)
        draw_plot(canvas(), d, img);
        write_png(base.string() + ".png", img);
        std::ofstream(base.string() + ".svg") << svg;
        std::ofstream(base.string() + ".json")
            << "{\"curve\": " << items<DrawLine>(d, Role::Curve).size()
            << ", \"marker\": " << items<DrawDisk>(d, Role::Marker).size() << ", \"text\": " << texts
            << ", \"dashed_swatch\": " << dashed_swatches
            << ", \"error_bar\": " << items<DrawLine>(d, Role::ErrorBar).size() << ", \"font_family\": \""
            << d.font_family << "\", \"log_x\": " << c.log_x << ", \"log_y\": " << c.log_y << "}\n";
        const std::string cmd = std::string(IMPULSE_PYTHON) + " " + IMPULSE_SOURCE_DIR + "/tests/render/check_svg.py " +
                                base.string() + ".svg " + base.string() + ".json";
        CHECK(std::system(cmd.c_str()) == 0);
    }
    // The checker itself rejects what it should: a broken document and a wrong count.
    const auto bad = dir / "broken";
    std::ofstream(bad.string() + ".svg") << "<svg xmlns=\"http://www.w3.org/2000/svg\"><text>a & b</text></svg>\n";
    std::filesystem::copy_file(dir / "ratio.json", bad.string() + ".json",
                               std::filesystem::copy_options::overwrite_existing);
    const std::string cmd = std::string(IMPULSE_PYTHON) + " " + IMPULSE_SOURCE_DIR + "/tests/render/check_svg.py " +
                            bad.string() + ".svg " + bad.string() + ".json > /dev/null 2>&1";
    CHECK(std::system(cmd.c_str()) != 0);
}

TEST_CASE("write_plots writes NAME.svg beside NAME.png") {
    const std::filesystem::path dir = std::filesystem::path(IMPULSE_BINARY_DIR) / "svg-check" / "written";
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    cli::write_plots({{cli::ratio_plot(kRatio, "ratio"), dir / "ratio.png"}});
    CHECK(std::filesystem::exists(dir / "ratio.png"));
    REQUIRE(std::filesystem::exists(dir / "ratio.svg"));
    CHECK(!std::filesystem::exists(dir / "ratio.svg.tmp"));
    std::ifstream in(dir / "ratio.svg");
    std::stringstream text;
    text << in.rdbuf();
    CHECK(text.str().rfind("<?xml", 0) == 0);
    CHECK(text.str().find("</svg>") != std::string::npos);
}
