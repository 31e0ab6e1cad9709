// The `impulse` command line, exercised through the real binary: exit codes, one-line errors,
// overrides, and reproducibility from scene.resolved.toml.
#include <fnmatch.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>

#include "cli_run.h"

namespace fs = std::filesystem;

namespace {

using namespace cli_run;

fs::path scratch(const std::string& name) { return scratch_in("impulse-cli", name); }

Result impulse(const std::string& args, const std::string& input = "/dev/null") {
    return run_impulse(scratch("io"), args, input);
}

int lines(const std::string& s) {
    int n = 0;
    for (char c : s) n += c == '\n';
    return n;
}

// A numeric CSV with a header row, by column (empty fields read as NaN).
using Columns = std::map<std::string, std::vector<double>>;
Columns read_csv(const fs::path& path) {
    std::ifstream in(path);
    std::string line;
    std::getline(in, line);
    std::vector<std::string> names;
    std::stringstream h(line);
    for (std::string f; std::getline(h, f, ',');) names.push_back(f);
    Columns c;
    while (std::getline(in, line)) {
        std::stringstream r(line + ",");
        std::string f;
        for (std::size_t k = 0; k < names.size() && std::getline(r, f, ','); ++k)
            c[names[k]].push_back(f.empty() ? std::nan("") : std::strtod(f.c_str(), nullptr));
    }
    return c;
}

// The value of a top-level number in summary.json (enough for the keys we check).
double json_number(const std::string& json, const std::string& key) {
    std::smatch m;
    const std::regex re("\"" + key + "\": (-?[0-9.eE+-]+)");
    REQUIRE(std::regex_search(json, m, re));
    return std::stod(m[1]);
}

// An RGBA PNG written by hand (stored deflate blocks, CRC-32 and Adler-32 computed here), so the
// images `impulse diff` compares do not come from the libpng code under test.
void write_rgba_png(const fs::path& path, int w, int h, const std::vector<std::uint8_t>& rgba) {
    auto crc = [](const std::string& bytes) {
        std::uint32_t c = 0xffffffffu;
        for (unsigned char b : bytes) {
            c ^= b;
            for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
        }
        return c ^ 0xffffffffu;
    };
    auto be32 = [](std::uint32_t v) {
        return std::string{char(v >> 24), char(v >> 16), char(v >> 8), char(v)};
    };
    auto chunk = [&](const std::string& type, const std::string& data) {
        return be32(static_cast<std::uint32_t>(data.size())) + type + data + be32(crc(type + data));
    };
    std::string raw;  // filter byte 0, then the row
    for (int y = 0; y < h; ++y) {
        raw += '\0';
        raw.append(reinterpret_cast<const char*>(&rgba[static_cast<std::size_t>(y) * w * 4]), static_cast<std::size_t>(w) * 4);
    }
    std::string z = "\x78\x01";
    for (std::size_t off = 0; off < raw.size() || off == 0; off += 65535) {
        const std::size_t n = std::min<std::size_t>(65535, raw.size() - off);
        z += char(off + n >= raw.size() ? 1 : 0);
        z += {char(n & 0xff), char(n >> 8), char(~n & 0xff), char((~n >> 8) & 0xff)};
        z.append(raw, off, n);
        if (off + n >= raw.size()) break;
    }
    std::uint32_t a = 1, b = 0;
    for (unsigned char c : raw) {
        a = (a + c) % 65521;
        b = (b + a) % 65521;
    }
    z += be32((b << 16) | a);
    const std::string ihdr = be32(static_cast<std::uint32_t>(w)) + be32(static_cast<std::uint32_t>(h)) + std::string("\x08\x06\x00\x00\x00", 5);
    std::ofstream(path, std::ios::binary) << "\x89PNG\r\n\x1a\n" + chunk("IHDR", ihdr) + chunk("IDAT", z) + chunk("IEND", "");
}

// README's "CSV columns and units" table: the column names (backticked, `*` a wildcard) listed
// for the file whose cell starts with `file` (rows with an empty file cell continue the one above).
std::vector<std::string> documented_columns(const std::string& file) {
    std::stringstream in(slurp(fs::path(IMPULSE_SOURCE_DIR) / "README.md"));
    std::vector<std::string> names;
    bool table = false, mine = false;
    for (std::string line; std::getline(in, line);) {
        if (line == "| file | column | unit |") table = true;
        else if (table && line.rfind("|", 0) != 0) break;
        if (!table || line.rfind("|---", 0) == 0) continue;
        std::vector<std::string> cells;
        std::stringstream row(line.substr(1));
        for (std::string c; std::getline(row, c, '|');) cells.push_back(c);
        if (cells.size() < 3) continue;
        const std::string f = cells[0].substr(cells[0].find_first_not_of(' ') == std::string::npos ? 0 : cells[0].find_first_not_of(' '));
        if (!f.empty() && f != " ") mine = f.rfind(file, 0) == 0;
        if (!mine) continue;
        const std::regex tick("`([^`]+)`");
        for (std::sregex_iterator it(cells[1].begin(), cells[1].end(), tick), end; it != end; ++it) names.push_back((*it)[1]);
    }
    return names;
}

// Every column in the header of `csv` (but those in `except`) is documented for `file`.
void check_units(const fs::path& csv, const std::string& file, const std::vector<std::string>& except = {}) {
    INFO(csv.string());
    REQUIRE(fs::exists(csv));
    const std::vector<std::string> names = documented_columns(file);
    REQUIRE_FALSE(names.empty());
    std::ifstream in(csv);
    std::string header;
    REQUIRE(std::getline(in, header));
    CHECK(header.find('#') == std::string::npos);  // plain: a header row, no comment lines
    std::stringstream h(header);
    for (std::string col; std::getline(h, col, ',');) {
        if (std::find(except.begin(), except.end(), col) != except.end()) continue;
        INFO("column " << col);
        CHECK(std::any_of(names.begin(), names.end(), [&](const std::string& n) { return fnmatch(n.c_str(), col.c_str(), 0) == 0; }));
    }
}

// Short runs measure before the disks are replaced (run.discard_replacements = 0).
const std::string kShort = "--events 20000 --set run.discard=5000 --set run.discard_replacements=0 --set run.discard_replacements=0 -q";

}  // namespace

TEST_CASE("bad input: one line naming the key or path, exit 2, no output folder", "[cli]") {
    const fs::path out = scratch("bad");
    const fs::path scene = scratch("scene.toml");
    struct Case {
        std::string args, needle;
    };
    std::ofstream(scene.string() + ".malformed") << "[hopper]\nwidth = 20\nopening = \"six\"\n";
    std::ofstream(scene.string() + ".unknown") << "[hopper]\nwidht = 20\n";
    std::ofstream(scene.string() + ".range") << "[physics]\n\nrestitution = 1.5\n";
    std::ofstream(scene.string() + ".geometry") << "[hopper]\nopening = 30\n";
    const std::vector<Case> cases = {
        {"run /no/such/scene.toml", "/no/such/scene.toml"},
        {"run " + scene.string() + ".malformed", "scene.toml.malformed:3: hopper.opening: expected a number, got the string 'six'"},
        {"run " + scene.string() + ".unknown", "hopper.widht: unknown key"},
        {"run " + scene.string() + ".range", "scene.toml.range:3: physics.restitution"},
        {"run " + scene.string() + ".geometry", "hopper.opening: is wider than the hopper"},
        {"run --set physics.tc=-1", "physics.tc"},
        {"run --set hopper.sieve_reflect", "expected KEY=VALUE"},
        {"run --set particles.count=100000", "particles.count"},
        // --set values: a TOML value of the key's type, else the bare text read by the key.
        {"run --set hopper.opening=six", "--set hopper.opening=six: expected a number, got 'six'"},
        {"run --set run.seed=9223372036854775808", "run.seed=9223372036854775808: integer out of range"},  // not a TOML integer
        {"run --set output.movie=maybe", "--set output.movie=maybe: expected true or false"},
        {"run --set hopper.opening=inf", "--set hopper.opening=inf: number out of range"},
        // ... while the bare-text forms of before toml++ still read: the error is the width's.
        {"run --set output.movie=1 --set 'hopper.opening=\"8\"' --set hopper.width=1e9", "--set hopper.width=1e9: must be at most"},
        {"run --events -5", "run.events"},
        {"run --nonsense", "--nonsense"},
        // Options that refuse each other, and addresses: refused before the folder is created.
        {"run --resume out --events 5", "--resume takes the scene from the checkpoint"},
        {"run --set output.trajectory=pdb", "output.trajectory=pdb: expected \"none\", \"xyz\" or \"vtp\""},
        // Snapshots happen at window ends: 250 used to give one frame per 1000 collisions, silently.
        {"run --set output.movie=true --set output.snapshot_every=250",
         "output.snapshot_every=250: must be a multiple of analysis.window (1000 collisions)"},
        {"run --trajectory vtp --set analysis.window=300", "output.snapshot_every: must be a multiple of analysis.window (300"},
        {"run --set analysis.window=1e12", "analysis.window=1e12: must be at most 1e7 collisions"},
        {"live --serve 999.1.1.1:99999", "'999.1.1.1' is not an IP address"},
        {"live --serve 127.0.0.1:abc", "the port must be a number in [1, 65535]"},
        {"live --serve 127.0.0.1:99999", "the port must be a number in [1, 65535]"},
        {"live --set hopper.width=5000", "at most 1e7 cells"},
        // Geometry bounded before anything is allocated (1e9 hung, 1e12 grew past 1.3 GB).
        {"run --set hopper.width=1e9", "hopper.width=1e9: must be at most 1e4 disk diameters"},
        {"run --set hopper.height=1e12", "hopper.height=1e12: must be at most 1e5 disk diameters"},
        {"run --set hopper.width=5000", "the cell grid would have 2.18e+07 cells (about 0.7 GB); at most 1e7 cells"},
        {"run --set hopper.funnel_angle=89.9999", "hopper.funnel_angle=89.9999: the cell grid would have"},
        {"run --set scene.kind=box --set particles.packing_fraction=1e-9", "particles.packing_fraction=1e-9: the cell grid"},
        // Magnitudes far from the units d = m = g = 1 (1e300 made every energy infinite and
        // failed late, at the plots; a box under gravity failed at the energy watchdog).
        {"run --set particles.mass=1e300", "particles.mass=1e300: must lie in [1e-6, 1e6]"},
        {"run --set particles.diameter=1e-300", "particles.diameter=1e-300: must lie in [1e-3, 1e3]"},
        {"run --set physics.gravity=1e300", "physics.gravity=1e300: must be at most 1e6"},
        {"run --set scene.kind=box --set physics.gravity=0 --set particles.temperature=1e300",
         "particles.temperature=1e300: must lie in (0, 1e6]"},
        {"run --set scene.kind=box", "physics.gravity: must be 0 (at most 1e-6) in a periodic box"},
    };
    for (const auto& c : cases) {
        INFO(c.args);
        const auto t0 = std::chrono::steady_clock::now();
        const Result r = impulse(c.args + " --out " + out.string());
        CHECK(std::chrono::steady_clock::now() - t0 < std::chrono::seconds(5));  // refused, not attempted
        CHECK(r.code == 2);
        CHECK(lines(r.err) == 1);
        CHECK(r.err.find(c.needle) != std::string::npos);
        CHECK(r.err.rfind("impulse: ", 0) == 0);
        CHECK_FALSE(fs::exists(out));
    }
}

TEST_CASE("an output folder that cannot be created is bad input", "[cli]") {
    const fs::path file = scratch("a-file");
    std::ofstream(file) << "x";
    const Result r = impulse("run " + kShort + " --out " + (file / "sub").string());
    CHECK(r.code == 2);
    CHECK(lines(r.err) == 1);
    CHECK(r.err.find("a-file") != std::string::npos);
}

TEST_CASE("run writes summary.json with the contract keys and a valid resolved scene", "[cli]") {
    const fs::path out = scratch("run");
    const Result r = impulse("run " + kShort + " --out " + out.string());
    REQUIRE(r.code == 0);
    const std::string s = slurp(out / "summary.json");
    for (const char* key : {"events", "discarded_events", "sim_time", "wall_seconds",
                            "events_per_second", "seed", "effects", "counts", "flow_velocity",
                            "max_overlap", "kinetic_energy", "temperature", "regularised_fraction",
                            "interrupted"}) {
        INFO(key);
        CHECK(s.find(std::string("\"") + key + "\":") != std::string::npos);
    }
    CHECK(json_number(s, "events") == 20000);
    CHECK(json_number(s, "discarded_events") == 5000);
    CHECK(json_number(s, "max_overlap") < 1e-9);
    CHECK(s.find("\"gravity\"") != std::string::npos);
    // No temporary files left behind.
    for (const auto& f : fs::directory_iterator(out)) CHECK(f.path().extension() != ".tmp");

    // The resolved scene reproduces the run (wall-clock fields aside).
    const fs::path again = scratch("again");
    REQUIRE(impulse("run " + (out / "scene.resolved.toml").string() + " -q --out " +
                    again.string()).code == 0);
    const std::string t = slurp(again / "summary.json");
    CHECK(reproducible(s) == reproducible(t));
}

TEST_CASE("set overrides the scene file (--set, --seed), and the resolved scene says so", "[cli]") {
    const fs::path scene = scratch("set.toml");
    std::ofstream(scene) << "[hopper]\nopening = 5\n[run]\nseed = 3\n";
    const fs::path out = scratch("set");
    REQUIRE(impulse("run " + scene.string() + " " + kShort + " --set hopper.opening=7 --out " +
                    out.string()).code == 0);
    const std::string resolved = slurp(out / "scene.resolved.toml");
    CHECK(resolved.find("opening = 7.0") != std::string::npos);
    CHECK(resolved.find("seed = 3") != std::string::npos);
    // --seed is --set run.seed: it overrides the file too.
    const fs::path out2 = scratch("set2");
    REQUIRE(impulse("run " + scene.string() + " " + kShort + " --seed 9 --out " + out2.string())
                .code == 0);
    CHECK(slurp(out2 / "scene.resolved.toml").find("seed = 9") != std::string::npos);
}

TEST_CASE("scene files are TOML 1.0: every form a scene uses is read to its value, --set values are TOML values", "[cli]") {
    // One key per TOML form, each set to a value that differs from its default, and two of the
    // forms the CLI11 reader got wrong: an inline table (refused) and a multi-line string (read
    // with its inner quotes); the third, an unquoted word it accepted, is in bad-scenes/.
    const fs::path scene = scratch("forms.toml");
    std::ofstream(scene) << "# a comment line\n"
                            "hopper = { opening = 8, sieve_reflect = 0.25 }  # inline table; integer for a float\n"
                            "physics.restitution = 0.75                      # dotted key\n"
                            "[output]\n"
                            "colour_by = \"\"\"class\"\"\"   # multi-line basic string\n"
                            "antialias = \"\"\"\n"
                            "none\"\"\"                # first newline trimmed\n"
                            "video_preset = 'superfast'  # literal string\n"
                            "trajectory = '''none'''     # multi-line literal string\n"
                            "movie = false               # booleans\n"
                            "plots = false\n"
                            "video_crf = 0b11001         # binary integer: 25\n"
                            "frame_every = 2e0           # an integral float where an integer belongs\n"
                            "[analysis]\n"
                            "bin_count = 1_200           # underscores\n"
                            "i_max = 1.5e1               # exponent\n"
                            "frequent_rule = \"count\"    # basic string\n"
                            "[run]\n"
                            "seed = 0xFF                 # hex integer: 255\n"
                            "initial_speed = 0o7         # octal integer for a float: 7\n";
    const fs::path out = scratch("forms");
    const Result r = impulse("run " + scene.string() + " " + kShort + " --out " + out.string());
    INFO(r.err);
    REQUIRE(r.code == 0);
    const std::string resolved = slurp(out / "scene.resolved.toml");
    for (const char* line : {"opening = 8.0 ", "sieve_reflect = 0.25 ", "restitution = 0.75 ", "colour_by = \"class\"",
                             "antialias = \"none\"", "video_preset = \"superfast\"", "trajectory = \"none\"",
                             "movie = false", "plots = false", "video_crf = 25 ", "frame_every = 2 ", "bin_count = 1200 ",
                             "i_max = 15.0 ", "frequent_rule = \"count\"", "seed = 255 ", "initial_speed = 7.0 "}) {
        INFO(line);
        CHECK(resolved.find(std::string("\n") + line) != std::string::npos);
    }
    // --set: a TOML value (hex, underscores, a quoted or literal string, an exponent) or, when
    // the text is not one, the bare word as before (colour_by=speed, without quotes).
    const fs::path out2 = scratch("forms-set");
    REQUIRE(impulse("run " + scene.string() + " " + kShort + " --set hopper.opening=0x9 --set output.colour_by=speed "
                    "--set 'output.antialias=\"msaa4\"' \"--set=analysis.bins='log'\" --set analysis.bin_count=1_000 "
                    "--set physics.restitution=9e-1 --out " + out2.string()).code == 0);
    const std::string set = slurp(out2 / "scene.resolved.toml");
    for (const char* line : {"opening = 9.0 ", "colour_by = \"speed\"", "antialias = \"msaa4\"", "bins = \"log\"",
                             "bin_count = 1000 ", "restitution = 0.9 "}) {
        INFO(line);
        CHECK(set.find(std::string("\n") + line) != std::string::npos);
    }
    // Read back, the resolved scene is itself.
    const fs::path out3 = scratch("forms-back");
    REQUIRE(impulse("run " + (out2 / "scene.resolved.toml").string() + " " + kShort + " --out " + out3.string()).code == 0);
    CHECK(uncommented(slurp(out3 / "scene.resolved.toml")) == uncommented(set));
}

TEST_CASE("shipped scenes load, run and give what their physics says", "[cli]") {
    const fs::path dir = fs::path(IMPULSE_SOURCE_DIR) / "media" / "scenes";
    std::map<std::string, std::string> summaries;
    for (const auto& f : fs::directory_iterator(dir)) {
        if (f.path().extension() != ".toml") continue;
        INFO(f.path());
        const fs::path out = scratch("shipped");
        const Result r = impulse("run " + f.path().string() + " " + kShort + " --set output.movie=false --out " +
                                 out.string());
        CHECK(r.code == 0);
        CHECK(r.err.empty());
        // The first line of every shipped scene says what it shows.
        CHECK(slurp(f.path()).rfind("# ", 0) == 0);
        const std::string s = slurp(out / "summary.json");
        CHECK(s.find("\"completed\": true") != std::string::npos);
        CHECK(json_number(s, "events") == 20000);
        CHECK(json_number(s, "max_overlap") < 1e-9);
        summaries[f.path().stem().string()] = s;
    }
    REQUIRE(summaries.size() == 6);
    // Elastic box: energy conserved exactly (T stays 1), the virial Z and the collision rate of a
    // hard-disk gas at packing fraction 0.2 (Z = 1.5704 from the virial series, omega = 1.287 per
    // disk at T = 1; 15000 measured collisions give them to better than 1%).
    const std::string& box = summaries["elastic-box"];
    CHECK(json_number(box, "temperature") == Approx(1.0).epsilon(1e-9));
    CHECK(json_number(box, "compressibility") == Approx(1.5704).epsilon(0.02));
    CHECK(json_number(box, "collision_rate") == Approx(1.287).epsilon(0.03));
    // slow-flow is the default scene (9 d): the same run, state_hash included.
    CHECK(reproducible(summaries["slow-flow"]) == reproducible(summaries["paper"]));
    // Beverloo's law in two dimensions, Q ~ (D - k d)^(3/2) with k between 0 and 2.5: the 14.5 d
    // opening discharges (14.5 - k)^1.5 / (9 - k)^1.5 = 2.04 to 2.51 times faster than 9 d.
    const double q_ratio =
        json_number(summaries["fast-flow"], "discharge_rate") / json_number(summaries["slow-flow"], "discharge_rate");
    CHECK(q_ratio > 2.0);
    CHECK(q_ratio < 2.6);
    // mu = 0.5 with TC: a sizeable share of collisions made elastic; at mu = 0.9 almost none.
    CHECK(json_number(summaries["collapse-demo"], "regularised_fraction") > 0.05);
    CHECK(json_number(summaries["collapse-demo"], "regularised_fraction") < 0.6);
    CHECK(json_number(summaries["paper"], "regularised_fraction") < 0.01);
    // Cooling box at its own length (C = 20 collisions per disk, mu = 0.9): Haff's law
    // T = exp(-(1 - mu^2) C / 2) = 0.1496.
    const fs::path cool = scratch("cooling");
    REQUIRE(impulse("run " + (dir / "cooling-box.toml").string() + " -q --out " + cool.string()).code == 0);
    CHECK(json_number(slurp(cool / "summary.json"), "temperature") == Approx(std::exp(-(1 - 0.81) * 20 / 2)).epsilon(0.05));
}

TEST_CASE("the paper scene file is the embedded default", "[cli]") {
    const fs::path a = scratch("default"), b = scratch("paper");
    REQUIRE(impulse("run " + kShort + " --out " + a.string()).code == 0);
    REQUIRE(impulse("run " + (fs::path(IMPULSE_SOURCE_DIR) / "media/scenes/paper.toml").string() +
                    " " + kShort + " --out " + b.string()).code == 0);
    CHECK(uncommented(slurp(a / "scene.resolved.toml")) == uncommented(slurp(b / "scene.resolved.toml")));
}

TEST_CASE("an unregularised collapse is a runtime failure with a valid partial summary", "[cli]") {
    const fs::path out = scratch("stall");
    // Elastic walls, perfectly inelastic-ish disks, no remedy: the hopper jams into collapse.
    const Result r = impulse("run --set physics.regularise=none --set physics.restitution=0.05 "
                             "--events 3000000 --set run.discard=0 --set run.discard_replacements=0 -q --out " + out.string());
    CHECK(r.code == 1);
    CHECK(lines(r.err) == 1);
    CHECK(r.err.find("collapse") != std::string::npos);
    const std::string s = slurp(out / "summary.json");
    CHECK(s.find("\"completed\": false") != std::string::npos);
    CHECK(s.find("\"error\":") != std::string::npos);
}

TEST_CASE("README lists every scene key", "[cli]") {
    const std::string readme = slurp(fs::path(IMPULSE_SOURCE_DIR) / "README.md");
    const Result help = impulse("run --help");
    REQUIRE(help.code == 0);
    std::regex key_re("\n  ([a-z]+\\.[a-z_]+) ");
    int n = 0;
    for (std::sregex_iterator it(help.out.begin(), help.out.end(), key_re), end; it != end; ++it) {
        INFO((*it)[1]);
        CHECK(readme.find((*it)[1].str()) != std::string::npos);
        ++n;
    }
    CHECK(n > 30);
}

// <S> of P(S) = q^S / (S Z), q = exp(-1/S_max), summed term by term (the series itself, not the
// closed form the engine uses), and the S_max whose <S> is `mean` by bisection.
double series_mean_cluster(double s_max) {
    const double q = std::exp(-1.0 / s_max);
    double z = 0, sum_s = 0, term = 1;  // term = q^S
    for (int s = 1; s < 100000000 && term > 1e-18; ++s) {
        term *= q;
        z += term / s;
        sum_s += term;  // S P(S) Z = q^S
    }
    return sum_s / z;
}
double series_smax(double mean) {
    double lo = 0.01, hi = 1e5;
    for (int k = 0; k < 100; ++k) (series_mean_cluster(std::sqrt(lo * hi)) < mean ? lo : hi) = std::sqrt(lo * hi);
    return std::sqrt(lo * hi);
}

TEST_CASE("run writes the measurement files, and model fits them", "[cli]") {
    const fs::path out = scratch("measure");
    // 8000 bins of 0.005 <I> up to 40 <I>: P(I) holds every impulse (some approach speeds exceed
    // 8 <v>), the ratio's I_min bin [0.005, 0.01] <I> is one bin and each of its 0.02-wide peak
    // bins four. The cutoff remedy makes only collisions slower than 1e-4 elastic, so every
    // other disk-disk impulse is m (1 + mu)/2 = 0.95 times its approach speed.
    REQUIRE(impulse("run --events 200000 --set run.discard=50000 --set run.discard_replacements=0 "
                    "--set analysis.bin_count=8000 --set analysis.i_max=40 --set physics.regularise=cutoff "
                    "--set physics.v_cutoff=1e-4 --set physics.restitution=0.9 --set particles.mass=1 -q --out " +
                    out.string()).code == 0);
    for (const char* f : {"impulse.csv", "impulse_wall.csv", "velocity.csv", "clusters.csv"}) {
        INFO(f);
        CHECK(fs::exists(out / f));
    }
    const std::string csv = slurp(out / "impulse.csv");
    CHECK(csv.rfind("i,count_all,p_all,err_all,count_frequent,p_frequent,", 0) == 0);
    CHECK(lines(csv) == 8001);  // header + 8000 bins
    const std::string s = slurp(out / "summary.json");
    const double mean_i = json_number(s, "mean_impulse"), mean_v = json_number(s, "mean_approach_speed");
    const double n = json_number(s, "impulse_collisions") - json_number(s, "zero_impulses");
    REQUIRE(n > 10000);

    // <I> = 0.95 <v>, but for the regularised collisions (v < 1e-4), which each add at most
    // m (1 - mu)/2 1e-4.
    CHECK(json_number(s, "regularised_fraction") < 0.01);
    CHECK(std::fabs(mean_i - 0.95 * mean_v) <= 0.05 * 1e-4 + 1e-9 * mean_i);
    // P(I) is in units of <I>: the mean of its bin centres, weighted by their counts, is 1.
    const Columns imp = read_csv(out / "impulse.csv");
    const auto& c = imp.at("count_all");
    const auto& i = imp.at("i");
    REQUIRE(c.size() == 8000);
    double sum_i = 0, n_i = 0, sum_i8 = 0, n_i8 = 0;
    for (std::size_t k = 0; k < c.size(); ++k) {
        sum_i += c[k] * i[k];
        n_i += c[k];
        if (k < 1600) sum_i8 += c[k] * i[k], n_i8 += c[k];  // below 8 <I>
    }
    CHECK(n_i == Approx(n).margin(2));
    CHECK(sum_i / n == Approx(1).margin(0.002));
    // velocity.csv bins the approach speeds up to 8 <v>, in which P(v) is P(I) below 8 <I>:
    // the same collisions, and the same sum of speeds, with the summary's <v> as the unit.
    const Columns vel = read_csv(out / "velocity.csv");
    double sum_v = 0, n_v = 0;
    for (std::size_t k = 0; k < vel.at("v").size(); ++k) {
        sum_v += vel.at("count_all")[k] * vel.at("v")[k];
        n_v += vel.at("count_all")[k];
    }
    CHECK(n_v == Approx(n_i8).margin(2));
    CHECK(sum_v == Approx(sum_i8 * mean_v).epsilon(1e-4));

    // P(I_peak)/P(I_min) as the README and docs/physics.md define it: P(I_min) over [0.005, 0.01]
    // <I>, P(I_peak) the fullest bin of width 0.02 <I> above I_min.
    const double in_min = c[1];
    double peak = 0;
    int peak_bin = -1;
    for (int k = 0; k < 400; ++k) {
        const double x = c[4 * k] + c[4 * k + 1] + c[4 * k + 2] + c[4 * k + 3];
        if (x > peak) {
            peak = x;
            peak_bin = k;
        }
    }
    REQUIRE(in_min > 0);
    CHECK(json_number(s, "ratio_peak_min") == Approx((peak / 0.02) / (in_min / 0.005)).epsilon(1e-6));
    CHECK(json_number(s, "i_peak") == Approx((peak_bin + 0.5) * 0.02).epsilon(1e-9));

    // S_max: the maximum-likelihood value, the one whose <S> is clusters.csv's mean.
    const Columns cl = read_csv(out / "clusters.csv");
    double ns = 0, ss = 0;
    for (std::size_t k = 0; k < cl.at("s").size(); ++k) {
        ns += cl.at("count")[k];
        ss += cl.at("count")[k] * cl.at("s")[k];
    }
    REQUIRE(ns > 100);
    CHECK(json_number(s, "mean_cluster_size") == Approx(ss / ns).epsilon(1e-12));
    // The series first checked against docs/physics.md §5 (Z(20) = 3.020628, <S>(20) = 6.457),
    // so that a wrong sum here cannot pass for a right S_max.
    REQUIRE(-std::log(1 - std::exp(-1.0 / 20)) == Approx(3.020628).margin(5e-7));
    REQUIRE(series_mean_cluster(20) == Approx(6.457).margin(5e-4));
    REQUIRE(series_smax(series_mean_cluster(20)) == Approx(20).epsilon(1e-9));
    CHECK(json_number(s, "s_max") == Approx(series_smax(ss / ns)).epsilon(1e-6));

    const fs::path mod = scratch("model");
    const Result m = impulse("model --from " + out.string() + " --smax 5,20 --out " + mod.string());
    CHECK(m.code == 0);
    CHECK(m.out.find("fit to") != std::string::npos);
    const std::string ratio = slurp(mod / "model_ratio.csv");
    CHECK(ratio.rfind("s_max,inv_s_max,ratio_A,ratio_B,ratio_C", 0) == 0);
    CHECK(lines(ratio) == 4);  // header, 5, 20 and the run's own S_max
    CHECK(fs::exists(mod / "model_pi.csv"));
}

TEST_CASE("model --from uses the run's measured P(v) by default, says so, and shows the fit beside it", "[cli]") {
    const fs::path out = scratch("measure-pv");
    REQUIRE(impulse("run --set hopper.opening=9 --events 300000 --set run.discard_replacements=0 --set output.movie=false --set output.plots=false -q "
                    "--out " + out.string()).code == 0);
    const fs::path mod = scratch("model-pv");
    const Result m = impulse("model --from " + out.string() + " --smax 5 --out " + mod.string());
    REQUIRE(m.code == 0);
    INFO(m.out);
    CHECK(std::regex_search(m.out, std::regex("P\\(v\\): measured (rare-on-frequent|all) approach speeds "
                                              "\\(flux-weighted, 200 bins\\), [0-9]+ collisions")));
    CHECK(m.out.find("for comparison, P(v) the parametric fit to") != std::string::npos);
    CHECK(m.out.find("chi^2/dof against the histogram = ") != std::string::npos);
    const std::string j = slurp(mod / "model.json");
    CHECK(j.find("\"p_v\": \"measured ") != std::string::npos);
    CHECK(j.find("\"p_v_kind\": \"measured\"") != std::string::npos);
    CHECK(json_number(j, "fit_chi2_per_dof") > 0);
    CHECK(json_number(j, "collisions") >= 1000);
    // The comparison is written like model_ratio.csv, a block of rows for each other P(v).
    const std::string cmp = slurp(mod / "model_ratio_comparison.csv");
    CHECK(cmp.rfind("p_v,s_max,inv_s_max,ratio_A,ratio_B,ratio_C", 0) == 0);
    CHECK(cmp.find("\nfit,5.0,") != std::string::npos);
    CHECK(cmp.find("\nfit-flux,5.0,") != std::string::npos);
    CHECK(lines(cmp) == 5);
    CHECK(m.out.find("for comparison, P(v) the flux-weighted parametric fit to") != std::string::npos);
    CHECK(lines(slurp(mod / "model_ratio.csv")) == 3);  // header, 5 and the run's own S_max

    const Result f = impulse("model --from " + out.string() + " --pv fit --smax 5 --out " + mod.string());
    REQUIRE(f.code == 0);
    CHECK(f.out.find("P(v): the parametric fit to") != std::string::npos);
    CHECK(f.out.find("for comparison, P(v) measured ") != std::string::npos);
    CHECK(slurp(mod / "model.json").find("\"p_v_kind\": \"fit\"") != std::string::npos);
    const Result x = impulse("model --from " + out.string() + " --pv fit-flux --smax 5 --out " + mod.string());
    REQUIRE(x.code == 0);
    CHECK(x.out.find("P(v): the flux-weighted parametric fit to") != std::string::npos);
    // --pv needs a run; an unknown --pv is bad input.
    const Result r = impulse("model --pv measured --out " + mod.string());
    CHECK(r.code == 2);
    CHECK(lines(r.err) == 1);
    CHECK(impulse("model --from " + out.string() + " --pv histogram --out " + mod.string()).code == 2);
    // With --from the run gives P(v) and mu: options that would be ignored are refused.
    for (const char* o : {"--v0 2", "--s 0.3", "--vstar 2", "--restitution 0.5"}) {
        const Result ignored = impulse("model --from " + out.string() + " " + o + " --out " + mod.string());
        INFO(o << ": " << ignored.err);
        CHECK(ignored.code == 2);
        CHECK(lines(ignored.err) == 1);
    }
}

TEST_CASE("model: the illustrative table, and bad input", "[cli]") {
    const fs::path mod = scratch("model-table");
    const Result m = impulse("model --smax 10 --out " + mod.string());
    REQUIRE(m.code == 0);
    CHECK(m.out.find("| 10 | 0.1 | 14.48 | 19.62 |") != std::string::npos);  // docs/physics.md §5
    CHECK(impulse("model --smax -3 --out " + mod.string()).code == 2);
    CHECK(impulse("model --vstar 0.5 --out " + mod.string()).code == 2);
    for (const char* bad : {"--restitution 1", "--restitution -0.1", "--restitution nan", "--i-min 0",
                            "--i-min 1", "--i-min nan", "--vstar inf", "--s inf"}) {
        const Result b = impulse(std::string("model ") + bad + " --out " + mod.string());
        INFO(bad << ": " << b.err);
        CHECK(b.code == 2);
        CHECK(lines(b.err) == 1);
    }
    const Result r = impulse("model --from /no/such/run --out " + mod.string());
    CHECK(r.code == 2);
    CHECK(lines(r.err) == 1);
}

// A shell loop that waits (up to 60 s) until the run writing into `out` has encoded its first
// movie frames (movie.mp4.tmp past its 48-byte header), i.e. is into its collisions, then 0.3 s.
static std::string wait_for_frames(const fs::path& out) {
    return "for i in $(seq 1200); do [ \"$(stat -c %s " + (out / "movie.mp4.tmp").string() +
           " 2>/dev/null || echo 0)\" -gt 1000 ] && break; sleep 0.05; done; sleep 0.3";
}

TEST_CASE("SIGINT and SIGTERM: outputs complete and marked interrupted, exit 130 / 143", "[cli]") {
    for (auto [sig, code] : {std::pair{"INT", 130}, std::pair{"TERM", 143}}) {
        INFO(sig);
        const fs::path out = scratch(std::string("signal-") + sig);
        const fs::path base = scratch("signal-io");
        fs::create_directories(base);
        // The signal comes once the run is into its measured collisions: when the movie has
        // its first encoded frames (movie.mp4.tmp past its 48-byte header), however long set-up
        // took on a busy machine (a fixed wait failed under load). A signal during set-up is
        // covered by the next test. SIGINT is set to its default for the run (env
        // --default-signal): a shell's background job, or whatever ran this test in the
        // background, starts with it ignored, and impulse keeps an ignored SIGINT ignored.
        const std::string cmd = std::string("set -m; env --default-signal=INT ") + IMPULSE_BIN +
                                " run --events 1000000000 --set run.discard=1000 --set run.discard_replacements=0 -q --out " +
                                out.string() + " 2> " + (base / "err").string() + " & p=$!; " + wait_for_frames(out) + "; kill -" + sig + " $p; wait $p";
        const int status = std::system(("bash -c '" + cmd + "'").c_str());
        CHECK(WEXITSTATUS(status) == code);
        const std::string s = slurp(out / "summary.json");
        CHECK(s.find("\"interrupted\": true") != std::string::npos);
        CHECK(s.find("\"completed\": false") != std::string::npos);
        CHECK(json_number(s, "events") > 1000);
        CHECK(fs::exists(out / "impulse.csv"));
        for (const auto& f : fs::directory_iterator(out)) CHECK(f.path().extension() != ".tmp");
        CHECK(lines(slurp(base / "err")) == 1);
    }
}

TEST_CASE("signals at every moment of start-up: nothing half-written, and once main runs a summary marked interrupted",
          "[cli]") {
    // How long the binary takes to reach main and return (loading its shared libraries): a
    // signal before that meets the default action, since no code of ours runs yet.
    // The slowest of three (the machine may be busy with other tests).
    double to_main = 0;
    for (int k = 0; k < 3; ++k) {
        const auto t0 = std::chrono::steady_clock::now();
        REQUIRE(impulse("--version").code == 0);
        to_main = std::max(to_main, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    for (auto [sig, code] : {std::pair{"INT", 130}, std::pair{"TERM", 143}})
        for (int k = 1; k <= 10; ++k) {
            const double delay = 0.05 * k;
            INFO(sig << " after " << delay << " s (main reached after about " << to_main << " s)");
            const fs::path out = scratch(std::string("early-") + sig + std::to_string(k));
            const std::string cmd = std::string("timeout --preserve-status -s ") + sig + " " + std::to_string(delay) +
                                    " " + IMPULSE_BIN + " run --events 1000000000 --set run.discard=1000 " +
                                    "--set run.discard_replacements=0 -q --out " + out.string() + " 2>/dev/null";
            const int status = std::system(cmd.c_str());
            CHECK(WEXITSTATUS(status) == code);
            if (fs::exists(out)) {
                for (const auto& f : fs::directory_iterator(out)) CHECK(f.path().extension() != ".tmp");
                const std::string s = slurp(out / "summary.json");
                CHECK(s.find("\"interrupted\": true") != std::string::npos);
            } else {
                // Only before our code ran can nothing be written; with a wide margin, since a
                // busy machine (or a sanitizer build) may take longer to get there than to --version.
                CHECK(delay < 8 * to_main + 0.25);
            }
        }
    // A signal ignored on entry stays ignored (nohup, a background job): INT does nothing, TERM ends it.
    const fs::path out = scratch("ignored-int");
    const fs::path script = scratch("ignored-int-script") += ".sh";
    std::ofstream(script) << "trap '' INT\n"
                          << IMPULSE_BIN << " run --events 1000000000 --set run.discard=1000 "
                          << "--set run.discard_replacements=0 -q --out " << out.string() << " 2>/dev/null &\n"
                          << "pid=$!\n" << wait_for_frames(out) << "\nkill -INT $pid\nsleep 0.5\n"
                          << "kill -0 $pid && kill -TERM $pid\nwait $pid\n";
    const int status = std::system(("timeout 60 bash " + script.string()).c_str());
    CHECK(WEXITSTATUS(status) == 143);
    CHECK(json_number(slurp(out / "summary.json"), "signal") == 15);
}

TEST_CASE("hostile scene paths and values: refused in one short line before anything runs, no folder left", "[cli]") {
    const fs::path dir = scratch("hostile");
    fs::create_directories(dir);
    const fs::path fifo = dir / "fifo.toml", nul = dir / "nul.toml", big = dir / "big.toml";
    REQUIRE(std::system(("mkfifo " + fifo.string()).c_str()) == 0);
    std::ofstream(nul, std::ios::binary) << std::string("[particles]\ncount = 5\0 00\n", 26);
    std::ofstream(big) << "# " << std::string(2 << 20, 'x') << "\n";
    // A value of 900 000 characters (under the 1 MiB cap; a command-line argument cannot be that long).
    const fs::path huge = dir / "huge.toml";
    std::ofstream(huge) << "[hopper]\nopening = \"" << std::string(900000, '7') << "\"\n";
    fs::create_symlink(dir / "loop-b.toml", dir / "loop-a.toml");
    fs::create_symlink(dir / "loop-a.toml", dir / "loop-b.toml");
    struct Case {
        std::string args, says;
    };
    const std::vector<Case> cases = {
        {"run " + dir.string(), "is a directory"},
        {"run " + fifo.string(), "not a regular file"},  // open() would block on a FIFO
        {"run /dev/zero", "not a regular file"},         // endless
        {"run " + big.string(), "at most 1 MiB"},
        {"run " + nul.string(), "NUL byte"},
        {"run --events 99999999999999999999", "out of range"},
        {"run --seed -5", "non-negative"},
        {"run " + huge.string(), "(900000 characters)"},
        {"run " + (dir / "loop-a.toml").string(), "Too many levels of symbolic links"},  // not "no such file"
    };
    for (const Case& c : cases) {
        const fs::path out = scratch("hostile-out");
        INFO(c.args.substr(0, 80));
        const Result r = impulse(c.args + " -q --out " + out.string());
        CHECK(r.code == 2);
        CHECK(lines(r.err) == 1);
        CHECK(r.err.size() < 400);
        CHECK(r.err.find(c.says) != std::string::npos);
        CHECK_FALSE(fs::exists(out));
    }
    // A UTF-8 byte-order mark is what some editors write first: accepted.
    const fs::path bom = dir / "bom.toml", out = scratch("hostile-bom");
    std::ofstream(bom) << "\xEF\xBB\xBF[hopper]\nopening = 10\n";
    REQUIRE(impulse("run " + bom.string() + " " + kShort + " --out " + out.string()).code == 0);
    CHECK(slurp(out / "scene.resolved.toml").find("opening = 10.0") != std::string::npos);
}

TEST_CASE("a sweep over seeds writes sweep_seeds.csv: the mean and the standard error between seeds", "[cli]") {
    const fs::path out = scratch("sweep-seeds");
    // 120000 collisions: 110 measured windows, enough for each run's stationarity check (100).
    REQUIRE(impulse("sweep --vary hopper.opening=9,12 --vary run.seed=1,2,3 --set run.events=120000 "
                    "--set run.discard=10000 --set run.discard_replacements=0 --set output.movie=false "
                    "--set output.plots=false -q --jobs 2 --out " + out.string()).code == 0);
    const Columns runs = read_csv(out / "sweep.csv");
    const Columns seeds = read_csv(out / "sweep_seeds.csv");
    REQUIRE(seeds.at("hopper.opening").size() == 2);
    CHECK(seeds.count("run.seed") == 0);
    for (std::size_t g = 0; g < 2; ++g) {
        CHECK(seeds.at("seeds")[g] == 3);
        // How many of the group passed their own stationarity check, from sweep.csv's 1 / 0.
        double passed = 0;
        for (std::size_t k = 0; k < runs.at("hopper.opening").size(); ++k)
            if (runs.at("hopper.opening")[k] == seeds.at("hopper.opening")[g]) {
                CHECK((runs.at("stationary")[k] == 0 || runs.at("stationary")[k] == 1));
                passed += runs.at("stationary")[k];
            }
        CHECK(seeds.at("stationary")[g] == passed);
        // The same numbers from sweep.csv's rows, computed here.
        for (const std::string q : {"flow_velocity", "ratio_peak_min", "s_max", "mean_impulse"}) {
            std::vector<double> x, e;
            for (std::size_t k = 0; k < runs.at("hopper.opening").size(); ++k)
                if (runs.at("hopper.opening")[k] == seeds.at("hopper.opening")[g]) {
                    x.push_back(runs.at(q)[k]);
                    if (q != "mean_impulse") e.push_back(runs.at(q == "ratio_peak_min" ? "ratio_error" : q + "_error")[k]);
                }
            REQUIRE(x.size() == 3);
            const double mean = (x[0] + x[1] + x[2]) / 3;
            double ss = 0, chi2 = 0;
            for (std::size_t k = 0; k < 3; ++k) {
                ss += (x[k] - mean) * (x[k] - mean);
                if (!e.empty()) chi2 += (x[k] - mean) * (x[k] - mean) / (e[k] * e[k]);
            }
            INFO(q);
            CHECK(seeds.at(q)[g] == Approx(mean).epsilon(1e-12));
            CHECK(seeds.at(q + "_error")[g] == Approx(std::sqrt(ss / 2 / 3)).epsilon(1e-9));
            if (!e.empty()) CHECK(seeds.at(q + "_chi2_dof")[g] == Approx(chi2 / 2).epsilon(1e-9));
        }
    }
}

TEST_CASE("sweep runs each point once, and shards plus merge give the same sweep.csv", "[cli]") {
    const std::string common = "--vary hopper.opening=5,7 --vary hopper.sieve_reflect=0.2,0.6 "
                               "--set run.events=20000 --set run.discard=5000 --set run.discard_replacements=0 -q";
    const fs::path whole = scratch("sweep-whole"), parts = scratch("sweep-parts");
    REQUIRE(impulse("sweep " + common + " --jobs 2 --out " + whole.string()).code == 0);
    const std::string csv = slurp(whole / "sweep.csv");
    CHECK(lines(csv) == 5);  // header + 4 points
    CHECK(csv.rfind("hopper.opening,hopper.sieve_reflect,flow_velocity,", 0) == 0);
    // Finished points are not run again: their summaries stay byte for byte (wall_seconds too).
    const std::string before = slurp(whole / "hopper.opening=5,hopper.sieve_reflect=0.2" / "summary.json");
    const Result again = impulse("sweep " + common + " --out " + whole.string());
    CHECK(again.code == 0);
    CHECK(slurp(whole / "hopper.opening=5,hopper.sieve_reflect=0.2" / "summary.json") == before);

    // Two shards, then merge: the same table but for the wall-clock column.
    REQUIRE(impulse("sweep " + common + " --shard 0/2 --out " + parts.string()).code == 0);
    CHECK_FALSE(fs::exists(parts / "sweep.csv"));
    REQUIRE(impulse("sweep " + common + " --shard 1/2 --out " + parts.string()).code == 0);
    REQUIRE(impulse("merge " + parts.string()).code == 0);
    auto strip = [](const std::string& t) {  // drop the last column, events_per_second
        return std::regex_replace(t, std::regex(",[^,\n]*\n"), "\n");
    };
    CHECK(strip(slurp(parts / "sweep.csv")) == strip(csv));

    const fs::path bad = scratch("bad-sweep");
    CHECK(impulse("sweep --vary hopper.opening=5,40 --out " + bad.string()).code == 2);
    CHECK(impulse("sweep --vary nope.key=1 --out " + bad.string()).code == 2);
    CHECK(impulse("sweep --vary hopper.opening=5 --shard 2/2 --out " + bad.string()).code == 2);
    // A grid that cannot be meant: each refused with one line before anything is written.
    const std::string hundred = [] {
        std::string v;
        for (int k = 1; k <= 100; ++k) v += (k > 1 ? "," : "") + std::to_string(0.3 + k * 0.001);
        return v;
    }();
    for (const std::string& args :
         {std::string("--vary hopper.opening=5,6 --vary hopper.opening=7"), std::string("--vary hopper.opening=8,8"),
          std::string("--vary hopper.opening=8,"), std::string("--vary hopper.opening=8,,9"),
          std::string("--vary hopper.opening=8 --shard 0/99999999999999999999"),
          "--vary hopper.sieve_reflect=" + hundred + " --vary physics.restitution=" + hundred +
              " --vary physics.wall_tangential=" + hundred}) {
        const Result r = impulse("sweep " + args + " --out " + bad.string());
        INFO(args << ": " << r.err);
        CHECK(r.code == 2);
        CHECK(lines(r.err) == 1);
    }
    CHECK_FALSE(fs::exists(bad));

    // The folder of a sweep with other settings is refused: its finished points would be taken as
    // this sweep's. Another list of values for the same keys reuses the points it shares.
    const Result other = impulse("sweep " + common + " --set physics.restitution=0.5 --out " + whole.string());
    CHECK(other.code == 2);
    CHECK(other.err.find("plan of another sweep") != std::string::npos);
    CHECK(slurp(whole / "hopper.opening=5,hopper.sieve_reflect=0.2" / "summary.json") == before);
    const std::string fewer = "--vary hopper.opening=5 --vary hopper.sieve_reflect=0.2,0.6 --set run.events=20000 "
                              "--set run.discard=5000 --set run.discard_replacements=0 -q";
    CHECK(impulse("sweep " + fewer + " --out " + whole.string()).code == 0);
    CHECK(lines(slurp(whole / "sweep.csv")) == 3);
    CHECK(slurp(whole / "hopper.opening=5,hopper.sieve_reflect=0.2" / "summary.json") == before);
    // Nor into the folder of a run: the sweep's files would mix with the run's. One line, even
    // where the scene would earn a note (a shortened discard).
    const fs::path point = whole / "hopper.opening=5,hopper.sieve_reflect=0.2";
    const Result into_run = impulse("sweep --vary hopper.opening=5 --events 20000 --out " + point.string());
    CHECK(into_run.code == 2);
    CHECK(lines(into_run.err) == 1);
    CHECK(into_run.err.find("holds a run") != std::string::npos);
    CHECK_FALSE(fs::exists(point / "sweep.json"));

    // A scene file is known by its bytes: the same file by another path is the same sweep, the
    // file edited in place is not.
    const fs::path files = scratch("sweep-scene-files"), by_file = scratch("sweep-by-file");
    fs::create_directories(files);
    std::ofstream(files / "s.toml") << "[hopper]\nwidth = 20\n";
    const std::string grid = " --vary hopper.opening=5 --set run.events=20000 --set run.discard=5000 "
                             "--set run.discard_replacements=0 -q --out " + by_file.string();
    REQUIRE(impulse("sweep " + (files / "s.toml").string() + grid).code == 0);
    CHECK(impulse("sweep " + (files / "." / "s.toml").string() + grid).code == 0);
    std::ofstream(files / "s.toml") << "[hopper]\nwidth = 22\n";
    const Result edited = impulse("sweep " + (files / "s.toml").string() + grid);
    CHECK(edited.code == 2);
    CHECK(edited.err.find("plan of another sweep") != std::string::npos);
}

TEST_CASE("trajectory xyz: one extended-XYZ frame per snapshot", "[cli]") {
    const fs::path out = scratch("xyz");
    REQUIRE(impulse("run --events 60000 --set run.discard=10000 --set run.discard_replacements=0 --trajectory xyz "
                    "--set output.snapshot_every=2000 -q --out " + out.string()).code == 0);
    const std::string t = slurp(out / "trajectory.xyz");
    std::istringstream in(t);
    int frames = 0, frequent = 0, impulsive = 0;
    double last_time = -1;
    for (std::string line; std::getline(in, line);) {
        REQUIRE(line == "500");
        std::string head;
        std::getline(in, head);
        // ASE 3.22 reads these names: species -> symbols, pos -> positions, momenta (its
        // velocities are momenta / masses); velo is OVITO's, the rest are extra arrays.
        CHECK(head.find("Properties=species:S:1:pos:R:3:velo:R:3:momenta:R:3:masses:R:1:radius:R:1:class:I:1:"
                        "last_impulse:R:1 ") != std::string::npos);
        CHECK(head.find("Event=" + std::to_string(10000 + 2000 * (frames + 1))) != std::string::npos);
        CHECK(head.find("pbc=\"F F F\"") != std::string::npos);  // the hopper is not periodic
        const auto tp = head.find("Time=");
        REQUIRE(tp != std::string::npos);
        const double time = std::stod(head.substr(tp + 5));
        CHECK(time > last_time);
        last_time = time;
        for (int k = 0; k < 500; ++k) {
            std::getline(in, line);
            std::istringstream f(line);
            std::string sp, rest;
            double x, y, z, vx, vy, vz, px, py, pz, m, r, li;
            int c;
            REQUIRE(static_cast<bool>(f >> sp >> x >> y >> z >> vx >> vy >> vz >> px >> py >> pz >> m >> r >> c >> li));
            CHECK_FALSE(static_cast<bool>(f >> rest));  // no column the header does not name
            CHECK(sp == "X");
            CHECK((z == 0 && vz == 0 && pz == 0));
            CHECK((px == vx && py == vy && m == 1));  // mass 1: momenta are the velocities
            CHECK(r == 0.5);
            CHECK(li >= 0);
            frequent += c == 1;
            impulsive += li > 0;
        }
        ++frames;
    }
    CHECK(frames == 25);  // (60000 - 10000) / 2000
    CHECK(frequent > 0);
    CHECK(impulsive > 0);
    const std::string s = slurp(out / "summary.json");
    // The last snapshot is the run's end (Time has 12 significant digits).
    CHECK(std::abs(last_time - json_number(s, "sim_time")) <= 1e-11 * last_time);
    CHECK(json_number(s, "snapshots") == 25);
}

namespace {
// The number after `key="` in `text` from `pos` on.
double xml_attr(const std::string& text, const std::string& key, std::size_t pos = 0) {
    const auto p = text.find(key + "=\"", pos);
    REQUIRE(p != std::string::npos);
    return std::stod(text.substr(p + key.size() + 2));
}
// The whitespace-separated numbers of the DataArray named `name`.
std::vector<double> xml_array(const std::string& text, const std::string& name) {
    const auto p = text.find("Name=\"" + name + "\"");
    REQUIRE(p != std::string::npos);
    const auto b = text.find('>', p) + 1, e = text.find("</DataArray>", b);
    std::istringstream in(text.substr(b, e - b));
    std::vector<double> v;
    for (double x; in >> x;) v.push_back(x);
    return v;
}
}  // namespace

TEST_CASE("trajectory vtp: a PolyData file per snapshot, the .pvd lists them with their times", "[cli]") {
    const std::string run = "run --events 60000 --set run.discard=10000 --set run.discard_replacements=0 "
                            "--set output.snapshot_every=2000 -q --out ";
    const fs::path out = scratch("vtp"), xyz = scratch("vtp-xyz");
    REQUIRE(impulse(run + out.string() + " --trajectory vtp").code == 0);
    REQUIRE(impulse(run + xyz.string() + " --trajectory xyz").code == 0);  // the same run, as xyz
    CHECK_FALSE(fs::exists(out / "trajectory.tmp"));
    CHECK_FALSE(fs::exists(out / "trajectory.pvd.tmp"));
    const std::string pvd = slurp(out / "trajectory.pvd");
    const std::string x = slurp(xyz / "trajectory.xyz");
    std::size_t at = 0, xat = 0;
    int frames = 0;
    for (; (at = pvd.find("<DataSet ", at)) != std::string::npos; ++at, ++frames) {
        char name[64];
        std::snprintf(name, sizeof name, "trajectory/frame_%06d.vtp", frames);
        CHECK(pvd.find(std::string("file=\"") + name + "\"", at) == pvd.find("file=\"", at));
        const double t = xml_attr(pvd, "timestep", at);
        // The xyz frame of the same snapshot: its Time and its disks.
        xat = x.find("Time=", xat);
        REQUIRE(xat != std::string::npos);
        CHECK(t == std::stod(x.substr(xat + 5)));
        const std::string f = slurp(out / name);
        CHECK(xml_attr(f, "NumberOfPoints") == 500);
        CHECK(xml_attr(f, "NumberOfVerts") == 500);
        CHECK(xml_array(f, "TimeValue") == std::vector<double>{t});
        CHECK(xml_array(f, "Event") == std::vector<double>{10000.0 + 2000 * (frames + 1)});
        const auto points = xml_array(f, "Points"), velocity = xml_array(f, "velocity");
        const auto radius = xml_array(f, "radius"), cls = xml_array(f, "class"), li = xml_array(f, "last_impulse");
        REQUIRE(points.size() == 1500);
        REQUIRE(velocity.size() == 1500);
        REQUIRE(radius.size() == 500);
        REQUIRE(cls.size() == 500);
        REQUIRE(li.size() == 500);
        std::istringstream body(x.substr(x.find('\n', xat) + 1));
        for (int k = 0; k < 500; ++k) {
            std::string sp;
            double px, py, pz, vx, vy, vz, mx, my, mz, m, r, l;
            int c;
            REQUIRE(static_cast<bool>(body >> sp >> px >> py >> pz >> vx >> vy >> vz >> mx >> my >> mz >> m >> r >> c >> l));
            CHECK((points[3 * k] == px && points[3 * k + 1] == py && points[3 * k + 2] == 0));
            CHECK((velocity[3 * k] == vx && velocity[3 * k + 1] == vy && velocity[3 * k + 2] == 0));
            CHECK((radius[k] == r && cls[k] == c && li[k] == l));
        }
        ++xat;
    }
    CHECK(frames == 25);
    CHECK(fs::exists(out / "trajectory" / "frame_000024.vtp"));
    CHECK_FALSE(fs::exists(out / "trajectory" / "frame_000025.vtp"));
    const std::string s = slurp(out / "summary.json");
    CHECK(json_number(s, "snapshots") == 25);
    CHECK(s.find("\"trajectory\": \"trajectory.pvd\"") != std::string::npos);
}

TEST_CASE("trajectory vtp: a series that cannot be put in place leaves nothing half-written", "[cli]") {
    const fs::path out = scratch("vtp-fail");
    fs::create_directories(out / "trajectory.pvd" / "in-the-way");  // the index cannot replace a folder
    const Result r = impulse("run --events 20000 --set run.discard=5000 --set run.discard_replacements=0 --set output.movie=false "
                             "--trajectory vtp -q --out " + out.string());
    CHECK(r.code == 1);
    CHECK_FALSE(fs::exists(out / "trajectory"));
    CHECK_FALSE(fs::exists(out / "trajectory.tmp"));
    CHECK_FALSE(fs::exists(out / "trajectory.pvd.tmp"));
    const std::string s = slurp(out / "summary.json");
    CHECK(s.find("\"completed\": false") != std::string::npos);
    CHECK(s.find("trajectory.pvd: cannot rename into place") != std::string::npos);  // the run's error
}

TEST_CASE("malformed scene corpus: each is exit 2 with one printable line naming the file", "[cli]") {
    // tests/corpus/bad-scenes: hand-written and binary scene files, one kind of mistake each.
    const fs::path corpus = fs::path(IMPULSE_SOURCE_DIR) / "tests" / "corpus" / "bad-scenes";
    int n = 0;
    for (const auto& f : fs::directory_iterator(corpus)) {
        INFO(f.path().filename());
        const fs::path out = scratch("corpus-out");
        const Result r = impulse("run " + f.path().string() + " -q --out " + out.string());
        CHECK(r.code == 2);
        CHECK(lines(r.err) == 1);
        CHECK(r.err.rfind("impulse: ", 0) == 0);
        CHECK(r.err.find(f.path().filename().string()) != std::string::npos);
        CHECK(std::all_of(r.err.begin(), r.err.end(), [](char c) {
            return c == '\n' || (static_cast<unsigned char>(c) >= 0x20 && static_cast<unsigned char>(c) < 0x7f);
        }));
        CHECK_FALSE(fs::exists(out));
        // A first line "# expect: TEXT" says what the error must contain (hand-counted
        // line:column for invalid TOML, the key and reason for a bad value).
        const std::string text = slurp(f.path());
        if (text.rfind("# expect: ", 0) == 0) {
            const std::string expect = text.substr(10, text.find('\n') - 10);
            INFO(r.err);
            CHECK(r.err.find(f.path().filename().string() + ":" + expect) != std::string::npos);
        }
        ++n;
    }
    CHECK(n >= 43);
}

namespace {
// Runs a shell command and returns its stdout (for ffprobe).
std::string capture(const std::string& cmd) {
    std::string out;
    if (FILE* p = popen(cmd.c_str(), "r")) {
        char buf[4096];
        while (std::size_t n = std::fread(buf, 1, sizeof buf, p)) out.append(buf, n);
        pclose(p);
    }
    return out;
}
bool is_png(const fs::path& p) {
    const std::string s = slurp(p);
    return s.size() > 8 && s.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0;
}
}  // namespace

TEST_CASE("run renders movie.mp4 (ffprobe reads one frame per snapshot), frames and plots, the same each time", "[cli]") {
    const std::string args = "--events 30000 --set run.discard=5000 --set run.discard_replacements=0 --set output.frames=true "
                             "--set output.frame_every=5 --set output.height=256 -q --out ";
    const fs::path out = scratch("render"), again = scratch("render-again");
    REQUIRE(impulse("run " + args + out.string()).code == 0);
    const std::string s = slurp(out / "summary.json");
    CHECK(json_number(s, "frames") == 25);  // a snapshot every 1000 measured collisions
    CHECK(json_number(s, "png_frames") == 5);
    CHECK(json_number(s, "frame_height") == 256);
    // ffprobe, an independent reader: codec, pixel format, size and the frame count.
    const std::string probe = capture("ffprobe -v error -count_frames -select_streams v:0 -show_entries "
                                      "stream=codec_name,pix_fmt,height,nb_read_frames -of csv=p=0 " +
                                      (out / "movie.mp4").string());
    INFO(probe);
    CHECK(probe.find("h264") != std::string::npos);
    CHECK(probe.find("yuv420p") != std::string::npos);
    CHECK(probe.find(",256,") != std::string::npos);
    CHECK(probe.find(",25") != std::string::npos);
    for (const char* f : {"impulse.png", "clusters.png", "frames/frame_000000.png", "frames/frame_000020.png"}) {
        INFO(f);
        CHECK(is_png(out / f));
    }
    for (const auto& f : fs::recursive_directory_iterator(out)) CHECK(f.path().extension() != ".tmp");
    // Same binary, scene and seed: the same frames, byte for byte.
    REQUIRE(impulse("run " + args + again.string()).code == 0);
    CHECK(slurp(out / "frames/frame_000020.png") == slurp(again / "frames/frame_000020.png"));
    CHECK(slurp(out / "impulse.png") == slurp(again / "impulse.png"));
}

TEST_CASE("run: disks waiting for room on the injection line are counted, and many of them are warned about", "[cli]") {
    const std::string args = "--events 60000 --set run.discard=10000 --set run.discard_replacements=0 "
                             "--set output.movie=false --set output.plots=false -q";
    const fs::path exit_v = scratch("inject-exit"), rest = scratch("inject-rest");
    // With the exit velocity the line is rarely full: nothing worth a warning.
    const Result a = impulse("run " + args + " --out " + exit_v.string());
    REQUIRE(a.code == 0);
    CHECK(json_number(slurp(exit_v / "summary.json"), "waiting_for_injection") < 25);
    CHECK(a.err.find("waiting for room") == std::string::npos);
    // At rest a disk stays on the line for over a time unit: the line fills and disks wait.
    const Result b = impulse("run " + args + " --set 'hopper.inject_velocity=\"rest\"' --out " + rest.string());
    REQUIRE(b.code == 0);
    CHECK(json_number(slurp(rest / "summary.json"), "waiting_for_injection") > 25);
    CHECK(b.err.find("disks were waiting for room on the injection line") != std::string::npos);
}

TEST_CASE("run: an --out that cannot be a folder is one line, before any note about the scene", "[cli]") {
    const fs::path dir = scratch("bad-out");
    fs::create_directories(dir);
    const fs::path file = dir / "a-file";
    std::ofstream(file) << "a file";
    for (const std::string& out : {file.string(), std::string("''")}) {
        // 20000 collisions would print a note on the shortened discard first.
        const Result r = impulse("run --events 20000 --out " + out);
        INFO(out << ": " << r.err);
        CHECK(r.code == 2);
        CHECK(lines(r.err) == 1);
    }
}

TEST_CASE("diff: exit 0 for equal images, 1 beyond the thresholds, 2 for a missing file", "[cli]") {
    const fs::path out = scratch("diff-run");
    REQUIRE(impulse("run --events 20000 --set run.discard=5000 --set run.discard_replacements=0 --set output.movie=false -q --out " + out.string()).code == 0);
    const std::string a = (out / "impulse.png").string(), b = (out / "clusters.png").string();
    Result r = impulse("diff " + a + " " + a);
    CHECK(r.code == 0);
    CHECK(r.out.find("max 0 mean 0.0000 differing 0") != std::string::npos);
    r = impulse("diff " + a + " " + b + " --tolerance 255");
    CHECK(r.code == 0);  // same size (1000x700): no channel differs by more than 255
    r = impulse("diff " + a + " " + b + " --out " + (out / "d.png").string());
    CHECK(r.code == 1);
    CHECK(is_png(out / "d.png"));
    r = impulse("diff " + a + " " + (out / "missing.png").string());
    CHECK(r.code == 2);
    CHECK(lines(r.err) == 1);
    // The diff image never replaces an input or a file that is not a regular one.
    const std::string before = slurp(a);
    const fs::path fifo = out / "fifo";
    REQUIRE(std::system(("mkfifo " + fifo.string()).c_str()) == 0);
    for (const std::string& args : {" --out " + a, " --out " + (out / "." / "impulse.png").string(),
                                    " --out " + fifo.string(), std::string(" --max-fraction nan")}) {
        r = impulse("diff " + a + " " + b + args);
        INFO(args << ": " << r.err);
        CHECK(r.code == 2);
        CHECK(lines(r.err) == 1);
    }
    CHECK(slurp(a) == before);
    CHECK(fs::is_fifo(fifo));
}

// The line of report.md that gives the verdict on the paper's statement `words`.
std::string statement_line(const std::string& report, const std::string& words) {
    const auto at = report.find("- *" + words + "* ");
    if (at == std::string::npos) return "";
    return report.substr(at, report.find('\n', at) - at);
}

// The first number after `label` in `text` (NaN when the label is not there).
double number_after(const std::string& text, const std::string& label) {
    const auto at = text.find(label);
    return at == std::string::npos ? std::nan("") : std::strtod(text.c_str() + at + label.size(), nullptr);
}

// Each verdict of report.md's "Against the paper's statements", decided again here from the
// files the report was made from (sweep.csv, each point's impulse.csv and summary.json,
// model_vs_simulation.csv) by the rule the report states beside it, so that a verdict printed
// whatever its numbers say, or numbers the report gets wrong, fail.
void check_paper_verdicts(const fs::path& out, const std::string& report) {
    struct Point {
        std::string dir;
        double v_f, ratio, ratio_err, s_max, s_max_err, aspect;
        Columns impulse;
    };
    std::vector<Point> pts;
    for (const char* dir : {"hopper.opening=9.0", "hopper.opening=11.5", "hopper.opening=14.5"}) {
        const std::string s = slurp(out / dir / "summary.json");
        pts.push_back({dir, json_number(s, "flow_velocity"), json_number(s, "ratio_peak_min"), json_number(s, "ratio_error"),
                       json_number(s, "s_max"), json_number(s, "s_max_error"), json_number(s, "cluster_aspect"),
                       read_csv(out / dir / "impulse.csv")});
    }
    std::sort(pts.begin(), pts.end(), [](const Point& a, const Point& b) { return a.v_f < b.v_f; });

    // "The tail collapses": the mean over bins (where every curve is positive) of the spread
    // max - min of log10 P(I) is smaller for I/<I> in [1.5, 4] than in [0, 0.1].
    auto spread = [&](double lo, double hi) {
        double sum = 0;
        int n = 0;
        const auto& i = pts[0].impulse.at("i");
        for (std::size_t k = 0; k < i.size(); ++k) {
            if (i[k] < lo || i[k] > hi) continue;
            double a = INFINITY, b = -INFINITY;
            bool all = true;
            for (const auto& p : pts) {
                const double x = p.impulse.at("p_all")[k];
                all = all && x > 0;
                if (x > 0) a = std::min(a, std::log10(x)), b = std::max(b, std::log10(x));
            }
            if (all) sum += b - a, ++n;
        }
        return sum / n;
    };
    const double tail = spread(1.5, 4), small = spread(0, 0.1);
    {
        const std::string line = statement_line(report, "The tail collapses when scaled by <I>.");
        INFO(line);
        CHECK(line.find(tail < small ? "* **Yes**: the curves lie " : "* **No**: the curves lie ") != std::string::npos);
        CHECK(number_after(line, "the curves lie ") == Approx(tail).margin(0.0006));
        CHECK(number_after(line, "decades apart in the tail against ") == Approx(small).margin(0.0006));
    }
    // "Fills up": the straight line through (v_f, ratio), weighted by 1/sigma^2 with sigma the
    // ratio's error but at least 1% of it, rises with v_f; where it reaches ratio 1 decides
    // whether that agrees with the paper (a positive v_f) or not.
    double sw = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (const auto& p : pts) {
        REQUIRE(std::isfinite(p.ratio_err));
        const double sigma = std::max(p.ratio_err, 0.01 * p.ratio), w = 1 / (sigma * sigma);
        sw += w, sx += w * p.v_f, sy += w * p.ratio, sxx += w * p.v_f * p.v_f, sxy += w * p.v_f * p.ratio;
    }
    const double slope = (sw * sxy - sx * sy) / (sw * sxx - sx * sx), intercept = (sy - slope * sx) / sw;
    const double v_at_one = (1 - intercept) / slope;
    {
        const std::string line =
            statement_line(report, "P(I) fills up at small I as the flow slows (the ratio falls as v_f falls).");
        INFO(line);
        CHECK(line.find(slope > 0 ? "* **Yes**: slope " : "* **No**: slope ") != std::string::npos);
        CHECK(number_after(line, "slope ") == Approx(slope).margin(0.006));
        CHECK(line.find(v_at_one > 0 ? "as the paper says" : "**unlike the paper**") != std::string::npos);
        CHECK(number_after(line, "at v_f = ") == Approx(v_at_one).margin(0.006));
    }
    // "Linear clusters that grow": mean aspect ratio below 0.5; S_max never higher at the
    // faster of two neighbouring points by more than twice the larger of their errors.
    double aspect = 0;
    bool growing = true;
    for (std::size_t k = 0; k < pts.size(); ++k) {
        aspect += pts[k].aspect / static_cast<double>(pts.size());
        if (k > 0 && pts[k].s_max > pts[k - 1].s_max + 2 * std::max(pts[k].s_max_err, pts[k - 1].s_max_err)) growing = false;
    }
    {
        const std::string line = statement_line(report, "Frequent colliders form linear clusters that grow as the flow slows.");
        INFO(line);
        CHECK(line.find(aspect < 0.5 ? "Linear: **yes**" : "Linear: **no**") != std::string::npos);
        CHECK(number_after(line, "mean aspect ratio ") == Approx(aspect).margin(0.006));
        CHECK(line.find(growing ? "Growing: **yes**" : "Growing: **not monotone**") != std::string::npos);
    }
    // "The model predicts the ratio": within 3 sigma (sigma counted as at least 5% of the ratio)
    // of the simulated ratio at every point, and within 25% at the points nearest v_f = 1 and 2: Yes when both hold, Partly when
    // any point passes either, else No.
    const Columns mvs = read_csv(out / "model_vs_simulation.csv");
    const auto& mv = mvs.at("flow_velocity");
    REQUIRE(mv.size() == pts.size());
    int matched = 0, compared = 0, near_ok = 0;
    for (std::size_t k = 0; k < mv.size(); ++k) {
        const double sim = mvs.at("ratio_simulated")[k], model = mvs.at("ratio_model")[k];
        if (!std::isfinite(model) || !std::isfinite(sim)) continue;
        ++compared;
        matched += std::fabs(model - sim) <= 3 * std::max(mvs.at("ratio_error")[k], 0.05 * sim);
    }
    for (double target : {1.0, 2.0}) {
        std::size_t best = 0;
        for (std::size_t k = 1; k < mv.size(); ++k)
            if (std::fabs(mv[k] - target) < std::fabs(mv[best] - target)) best = k;
        const double sim = mvs.at("ratio_simulated")[best], model = mvs.at("ratio_model")[best];
        near_ok += std::isfinite(model) && sim > 0 && std::fabs(model - sim) <= 0.25 * sim;
    }
    {
        const std::string line = statement_line(report, "The model predicts the ratio from S_max.");
        INFO(line);
        const char* verdict = near_ok == 2 && compared > 0 && matched == compared ? "* **Yes**, with"
                              : near_ok > 0 || matched > 0                       ? "* **Partly**, with"
                                                                                 : "* **No**, with";
        CHECK(line.find(verdict) != std::string::npos);
        CHECK(line.find("; " + std::to_string(matched) + " of " + std::to_string(compared) + " points within 3 sigma") !=
              std::string::npos);
    }
    // "Frequent colliders make the small-I excess": at the slow point (opening 9) the frequent
    // colliders' ratio is below the rare ones'.
    {
        const std::string s = slurp(out / "hopper.opening=9.0" / "summary.json");
        // null (no peak) reads as NaN, as the report reads it.
        auto ratio = [&](const std::string& key) {
            return s.find("\"" + key + "\": null") != std::string::npos ? std::nan("") : json_number(s, key);
        };
        const double f = ratio("ratio_peak_min_frequent"), r = ratio("ratio_peak_min_rare");
        const std::string line = statement_line(report, "Frequent colliders make the small-I excess (Fig. 2c/d).");
        INFO(line);
        CHECK(line.find(f < r ? ": **yes**, the frequent part" : ": **no**.") != std::string::npos);
        if (std::isfinite(f)) CHECK(number_after(line, "frequent-collider P(I) is ") == Approx(f).margin(0.006));
        if (std::isfinite(r)) CHECK(number_after(line, " against ") == Approx(r).margin(0.006));
    }
}

TEST_CASE("paper --quick writes every figure as a PNG, report.md names them and its table matches sweep.csv", "[cli]") {
    const fs::path out = scratch("paper");
    const Result r = impulse("paper --quick -q --out " + out.string());
    REQUIRE(r.code == 0);
    const std::string report = slurp(out / "report.md");
    // Its CSVs' units are in README's table.
    check_units(out / "sweep.csv", "`sweep.csv`", {"hopper.opening"});
    check_units(out / "model_ratio.csv", "`model_ratio.csv` (`impulse paper`)");
    check_units(out / "model_vs_simulation.csv", "`model_vs_simulation.csv`");
    for (const char* f : {"fig1_impulse.png", "fig1_ratio.png", "fig2a_snapshot.png", "fig2b_snapshot.png",
                          "fig2c_impulse.png", "fig2d_impulse.png", "fig3a_clusters.png", "fig3b_model.png"}) {
        INFO(f);
        CHECK(is_png(out / f));
        CHECK(report.find(std::string("(") + f + ")") != std::string::npos);
    }
    CHECK(fs::exists(out / "hopper.opening=9.0/movie.mp4"));
    // Every row of sweep.csv appears in the report's table with the same numbers (as rounded there).
    std::ifstream csv(out / "sweep.csv");
    std::string header, line;
    std::getline(csv, header);
    CHECK(header.rfind("hopper.opening,flow_velocity,flow_velocity_error,discharge_rate,mean_impulse,ratio_peak_min,ratio_error,s_max", 0) == 0);
    int rows = 0;
    while (std::getline(csv, line)) {
        std::vector<double> v;
        std::stringstream ss(line);
        for (std::string cell; std::getline(ss, cell, ',');) v.push_back(std::stod(cell));
        REQUIRE(v.size() >= 8);
        char row[256];
        std::snprintf(row, sizeof row, "| %.1f | %.4f | %.4f | %.5f | %.3f | %.3f | %.3f |", v[0], v[1], v[2], v[4],
                      v[5], v[6], v[7]);
        INFO(row);
        CHECK(report.find(row) != std::string::npos);
        ++rows;
    }
    CHECK(rows == 3);
    check_paper_verdicts(out, report);
    // Run again: every point is complete, nothing is re-run, and the report is rebuilt the same.
    const Result again = impulse("paper --quick --out " + out.string());
    REQUIRE(again.code == 0);
    CHECK(again.out.find("0 to run") != std::string::npos);
}

TEST_CASE("paper --study small-impulses --quick writes its figures, one table row per point and a verdict per claim", "[cli]") {
    const fs::path out = scratch("study");
    const Result r = impulse("paper --study small-impulses --quick -q --out " + out.string());
    REQUIRE(r.code == 0);
    const std::string report = slurp(out / "report.md");
    for (const char* f : {"small_a_impulse.png", "small_b_every.png", "small_c_ratio.png", "small_d_clusters.png"}) {
        INFO(f);
        CHECK(is_png(out / f));
        CHECK(report.find(std::string("(") + f + ")") != std::string::npos);
        // Beside each PNG, a link to its SVG twin, which exists.
        const std::string svg = std::string(f).substr(0, std::string(f).size() - 4) + ".svg";
        CHECK(report.find("([SVG](" + svg + "))") != std::string::npos);
        CHECK(slurp(out / svg).find("<svg") != std::string::npos);
    }
    // One table row per point: the quick study runs openings 14.5, 9 and 7 at sieve p = 0.4.
    int rows = 0;
    for (const char* o : {"14.5", "9", "7"}) {
        INFO(o);
        const std::string row = std::string("| ") + o + " | 0.4 | ";
        int n = 0;
        for (auto at = report.find(row); at != std::string::npos; at = report.find(row, at + 1)) ++n;
        CHECK(n == 1);
        rows += n;
        const fs::path point = out / (std::string("hopper.opening=") +
                                      (o == std::string("9") ? "9.0" : o == std::string("7") ? "7.0" : o) +
                                      ",hopper.sieve_reflect=0.4");
        // Every point runs over two seeds (quick), and its v_f is their mean.
        const std::string s1 = slurp(point / "seed=1" / "summary.json"), s2 = slurp(point / "seed=2" / "summary.json");
        CHECK(fs::exists(point / "seed=2" / "impulse_every.csv"));
        const double v1 = json_number(s1, "flow_velocity"), v2 = json_number(s2, "flow_velocity");
        CHECK(v1 != v2);
        const std::size_t at = report.find(row);
        REQUIRE(at != std::string::npos);
        CHECK(std::stod(report.substr(at + row.size())) == Approx(0.5 * (v1 + v2)).margin(6e-5));
        CHECK(report.find(" of 2 |", at) < report.find('\n', at));
    }
    CHECK(rows == 3);
    // Each claim, (i) to (v), with exactly one verdict on its line.
    const std::regex verdict(R"(\*\*(not reproduced|reproduced)\*\*)");
    for (const char* claim : {"- (i) ", "- (ii) ", "- (iii) ", "- (iv) ", "- (v) "}) {
        INFO(claim);
        const auto at = report.find(claim);
        REQUIRE(at != std::string::npos);
        const std::string line = report.substr(at, report.find('\n', at) - at);
        const auto n = std::distance(std::sregex_iterator(line.begin(), line.end(), verdict), std::sregex_iterator());
        CHECK(n == 1);
    }
}

TEST_CASE("paper --study choices --quick: a choice of analysis leaves the dynamics alone, a choice of walls does not", "[cli]") {
    const fs::path out = scratch("choices");
    const Result r = impulse("paper --study choices --quick -q --out " + out.string());
    REQUIRE(r.code == 0);
    CHECK(is_png(out / "choices_impulse.png"));
    const Columns c = read_csv(out / "choices.csv");
    REQUIRE(c.count("flow_velocity"));
    REQUIRE(c.at("flow_velocity").size() == 3);  // quick: defaults, walls-smooth, frequent-by-count
    const auto& v = c.at("flow_velocity");
    const auto& ratio = c.at("ratio_peak_min");
    const auto& smax = c.at("s_max");
    // Counting frequent colliders differently measures the same runs: v_f is identical bit for
    // bit, the ratio to rounding (P(I) is summed from the frequent, mixed and rare parts, which
    // the rule splits differently), and S_max is not the same (busy windows are shorter than
    // average, so the rate rule finds more frequent disks in them).
    CHECK(v[2] == v[0]);
    CHECK(ratio[2] == Approx(ratio[0]).epsilon(1e-12));
    CHECK(smax[2] != smax[0]);
    // Smooth walls change the dynamics: another flow velocity.
    CHECK(v[1] != v[0]);
    const std::string report = slurp(out / "report.md");
    for (const char* name : {"| defaults |", "| walls-smooth |", "| frequent-by-count |"}) {
        INFO(name);
        CHECK(report.find(name) != std::string::npos);
    }
}

TEST_CASE("paper --study with an unknown name exits 2 naming the valid studies", "[cli]") {
    const Result r = impulse("paper --study nonsense --out " + scratch("study-bad").string());
    CHECK(r.code == 2);
    CHECK(lines(r.err) == 1);
    CHECK(r.err.find("small-impulses") != std::string::npos);
    CHECK(r.err.find("choices") != std::string::npos);
}

TEST_CASE("checkpoint: a run interrupted and resumed gives the same summary, histograms, frames and movie, bit for bit", "[cli]") {
    const std::string args = "--events 600000 --set run.discard=50000 --set run.discard_replacements=0 --set output.frames=true "
                             "--set output.frame_every=50 --set output.height=256 --checkpoint-every 100000 -q";
    const fs::path whole = scratch("ckpt-whole"), cut = scratch("ckpt-cut");
    REQUIRE(impulse("run " + args + " --out " + whole.string()).code == 0);
    CHECK_FALSE(fs::exists(whole / "checkpoint.bin"));  // a finished run leaves none behind
    CHECK(fs::exists(whole / "final.bin"));  // but its final state, and the movie parts, for --continue
    CHECK(fs::exists(whole / "movie.part000.mp4"));
    // Interrupt once the first checkpoint exists (wherever the run then is, it resumes from the
    // last checkpoint, so the outcome does not depend on timing).
    const fs::path base = scratch("ckpt-io");
    fs::create_directories(base);
    // set -m: with job control the background job keeps SIGINT's default action (without it a
    // non-interactive shell starts it with SIGINT ignored, which impulse leaves ignored).
    const std::string start = std::string("set -m; ") + IMPULSE_BIN + " run " + args + " --out " + cut.string() + " 2> " +
                              (base / "err").string() + " & pid=$!; while [ ! -f " + (cut / "checkpoint.bin").string() +
                              " ]; do sleep 0.02; done; kill -INT $pid; wait $pid";
    const int status = std::system(("bash -c '" + start + "'").c_str());
    CHECK(WEXITSTATUS(status) == 130);
    REQUIRE(fs::exists(cut / "checkpoint.bin"));
    CHECK(slurp(cut / "summary.json").find("\"interrupted\": true") != std::string::npos);
    const Result r = impulse("run --resume " + cut.string() + " -q");
    REQUIRE(r.code == 0);
    CHECK(reproducible(slurp(whole / "summary.json")) == reproducible(slurp(cut / "summary.json")));
    for (const char* f : {"impulse.csv", "clusters.csv", "velocity.csv", "movie.mp4", "frames/frame_000000.png",
                          "frames/frame_000500.png"}) {
        INFO(f);
        REQUIRE(fs::exists(whole / f));
        CHECK(slurp(whole / f) == slurp(cut / f));
    }
    CHECK_FALSE(fs::exists(cut / "checkpoint.bin"));
}

TEST_CASE("checkpoint: a damaged checkpoint or a scene beside --resume is refused with one line, exit 2", "[cli]") {
    const fs::path dir = scratch("ckpt-bad");
    fs::create_directories(dir);
    Result r = impulse("run --resume " + dir.string());
    CHECK(r.code == 2);
    CHECK(lines(r.err) == 1);
    CHECK(r.err.find("no checkpoint") != std::string::npos);
    std::ofstream(dir / "checkpoint.bin") << "IMPULSE-CHECKPOINT-0\n garbage";
    r = impulse("run --resume " + dir.string());
    CHECK(r.code == 2);
    CHECK(lines(r.err) == 1);
    r = impulse("run --resume " + dir.string() + " --set hopper.opening=5");
    CHECK(r.code == 2);
    CHECK(lines(r.err) == 1);
    // A real checkpoint cut short.
    const fs::path run = scratch("ckpt-trunc");
    const std::string start = std::string("set -m; ") + IMPULSE_BIN + " run --events 100000000 --set run.discard=1000 --set run.discard_replacements=0 " +
                              "--set output.movie=false --checkpoint-every 100000 -q --out " + run.string() +
                              " 2>/dev/null & pid=$!; while [ ! -f " + (run / "checkpoint.bin").string() +
                              " ]; do sleep 0.02; done; kill -INT $pid; wait $pid";
    std::system(("bash -c '" + start + "'").c_str());
    const std::string bytes = slurp(run / "checkpoint.bin");
    REQUIRE(bytes.size() > 1000);
    std::ofstream(run / "checkpoint.bin", std::ios::binary | std::ios::trunc) << bytes.substr(0, bytes.size() / 2);
    r = impulse("run --resume " + run.string());
    CHECK(r.code == 2);
    CHECK(lines(r.err) == 1);
    CHECK(r.err.find("cut short") != std::string::npos);
    // One byte flipped anywhere, or bytes appended: refused by the checksum before anything is
    // used (a flip at half the file used to crash the resume, others resumed into other results).
    for (int tenth = 0; tenth <= 10; ++tenth) {
        std::string damaged = bytes;
        const std::size_t at = std::min(damaged.size() - 1, damaged.size() * static_cast<std::size_t>(tenth) / 10);
        damaged[at] = static_cast<char>(damaged[at] ^ 0x10);
        std::ofstream(run / "checkpoint.bin", std::ios::binary | std::ios::trunc) << damaged;
        r = impulse("run --resume " + run.string());
        INFO("byte " << at << " of " << bytes.size());
        CHECK(r.code == 2);
        CHECK(lines(r.err) == 1);
        CHECK(r.err.find("checksum") != std::string::npos);
    }
    std::ofstream(run / "checkpoint.bin", std::ios::binary | std::ios::trunc) << bytes << "1234567";
    r = impulse("run --resume " + run.string());
    CHECK(r.code == 2);
    CHECK(lines(r.err) == 1);
    // A device as the checkpoint: refused by what it is, not read for ever.
    fs::remove(run / "checkpoint.bin");
    fs::create_symlink("/dev/zero", run / "checkpoint.bin");
    r = impulse("run --resume " + run.string());
    CHECK(r.code == 2);
    CHECK(lines(r.err) == 1);
    CHECK(r.err.find("not a regular file") != std::string::npos);
    // A huge regular file (sparse: 5 GiB of nothing) is refused by its size, not read whole.
    fs::remove(run / "checkpoint.bin");
    { std::ofstream(run / "checkpoint.bin", std::ios::binary) << "x"; }
    std::error_code ec;
    fs::resize_file(run / "checkpoint.bin", std::uintmax_t{5} << 30, ec);
    if (!ec) {
        r = impulse("run --resume " + run.string());
        CHECK(r.code == 2);
        CHECK(lines(r.err) == 1);
        CHECK(r.err.find("at most 4 GiB") != std::string::npos);
    }
    fs::remove(run / "checkpoint.bin");
}

namespace {
// Starts `impulse run ARGS --out DIR` and stops it with SIGTERM once its first checkpoint exists.
void interrupted_run(const std::string& args, const fs::path& dir) {
    const std::string start = std::string("set -m; ") + IMPULSE_BIN + " run " + args + " --out " + dir.string() +
                              " 2>/dev/null & pid=$!; while [ ! -f " + (dir / "checkpoint.bin").string() +
                              " ] && kill -0 $pid 2>/dev/null; do sleep 0.02; done; kill -TERM $pid; wait $pid";
    std::system(("timeout 120 bash -c '" + start + "'").c_str());
    REQUIRE(fs::exists(dir / "checkpoint.bin"));
}
// Every file under a folder with its bytes: what a refusal must leave as it was.
std::map<std::string, std::string> contents(const fs::path& dir) {
    std::map<std::string, std::string> m;
    for (const auto& e : fs::recursive_directory_iterator(dir))
        if (e.is_regular_file()) m[fs::relative(e.path(), dir).string()] = slurp(e.path());
    return m;
}
}  // namespace

TEST_CASE("checkpoint: one of another run (size, seed, scene kind, opening) is refused in one line, the folder untouched", "[cli]") {
    // Windows of 100 collisions make checkpoints every 1e4 collisions, so each run is quick to stop.
    const std::string base = "--events 100000000 --set run.discard=1000 --set run.discard_replacements=0 "
                             "--set analysis.window=100 --set output.height=64 --checkpoint-every 10000 -q";
    const fs::path own = scratch("foreign-own");
    interrupted_run(base, own);
    REQUIRE(fs::exists(own / "run.id"));
    REQUIRE(fs::exists(own / "movie.part000.mp4"));
    struct Foreign {
        std::string name, set;
    };
    const std::vector<Foreign> foreign = {
        {"300 disks", "--set particles.count=300"},
        {"another seed", "--seed 2"},
        {"a box", "--set scene.kind=box --set particles.count=100 --set physics.gravity=0"},
        {"another opening", "--set hopper.opening=12"},
    };
    for (const Foreign& f : foreign) {
        INFO(f.name);
        const fs::path other = scratch("foreign-other");
        interrupted_run(base + " " + f.set, other);
        // Copied in alone, then with the other run's run.id, then with its resolved scene too:
        // the run identity, the scene and the movie parts each refuse it.
        const std::vector<std::pair<std::vector<std::string>, std::string>> copies = {
            {{"checkpoint.bin"}, "a checkpoint resumes only in the folder of its own run"},
            {{"checkpoint.bin", "run.id"}, "differs from this folder's scene.resolved.toml"},
            {{"checkpoint.bin", "run.id", "scene.resolved.toml"}, "movie.part000.mp4 is missing or not the part"},
        };
        for (const auto& [files, says] : copies) {
            INFO(files.size() << " files copied");
            const fs::path victim = scratch("foreign-victim");
            fs::copy(own, victim, fs::copy_options::recursive);
            for (const auto& file : files) fs::copy_file(other / file, victim / file, fs::copy_options::overwrite_existing);
            const auto before = contents(victim);
            const Result r = impulse("run --resume " + victim.string() + " -q");
            CHECK(r.code == 2);
            CHECK(lines(r.err) == 1);
            CHECK(r.err.find(says) != std::string::npos);
            CHECK(contents(victim) == before);
            fs::remove_all(victim);
        }
    }
    // A folder without run.id (a finished run that kept no final state) takes none.
    const fs::path plain = scratch("foreign-plain");
    REQUIRE(impulse("run " + kShort + " --set output.movie=false --out " + plain.string()).code == 0);
    fs::remove(plain / "run.id");
    fs::copy_file(own / "checkpoint.bin", plain / "checkpoint.bin");
    const Result r = impulse("run --resume " + plain.string() + " -q");
    CHECK(r.code == 2);
    CHECK(r.err.find("no run.id") != std::string::npos);
}

TEST_CASE("continue: a finished run extended with --continue equals one longer run, bit for bit, movie and frames included", "[cli]") {
    // Windows of 100 collisions: chunks of 1e4. Checkpoints every 2e4 fall at 2e4, 4e4, 6e4, 8e4,
    // so a run of 6e4 ends where one of 1e5 writes a checkpoint, and keeps that state.
    const std::string scene = "--set run.discard=10000 --set run.discard_replacements=0 --set analysis.window=100 "
                              "--set output.frames=true --set output.frame_every=20 --set output.height=64 "
                              "--checkpoint-every 20000 -q";
    const fs::path a = scratch("cont-a"), b = scratch("cont-b");
    REQUIRE(impulse("run --events 60000 " + scene + " --out " + a.string()).code == 0);
    REQUIRE(fs::exists(a / "final.bin"));
    CHECK_FALSE(fs::exists(a / "checkpoint.bin"));
    CHECK(fs::exists(a / "movie.part002.mp4"));  // kept: the longer movie is joined from them
    const Result r = impulse("run --continue " + a.string() + " --events 100000 -q");
    INFO(r.err);
    REQUIRE(r.code == 0);
    REQUIRE(impulse("run --events 100000 " + scene + " --out " + b.string()).code == 0);
    const std::string sa = slurp(a / "summary.json"), sb = slurp(b / "summary.json");
    CHECK(json_number(sa, "events") == 100000);
    CHECK(reproducible(sa) == reproducible(sb));  // state_hash, histograms' keys, frames, stationarity
    CHECK(uncommented(slurp(a / "scene.resolved.toml")) == uncommented(slurp(b / "scene.resolved.toml")));
    // The same files, with the same bytes (run.id aside: a random identity of each folder).
    auto files_a = contents(a), files_b = contents(b);
    REQUIRE(files_a.count("run.id"));
    for (auto* m : {&files_a, &files_b})
        for (const char* f : {"run.id", "summary.json", "scene.resolved.toml", "final.bin"}) m->erase(f);
    std::vector<std::string> names_a, names_b;
    for (const auto& [name, bytes] : files_a) names_a.push_back(name);
    for (const auto& [name, bytes] : files_b) names_b.push_back(name);
    CHECK(names_a == names_b);
    for (const char* f : {"impulse.csv", "clusters.csv", "velocity.csv", "movie.mp4", "frames/frame_000000.png"}) {
        INFO(f);
        REQUIRE(files_b.count(f));
        CHECK(files_a[f] == files_b[f]);
    }
    for (const auto& [name, bytes] : files_b) {
        INFO(name);
        CHECK(files_a[name] == bytes);
    }
    // Both end on a checkpoint again: the continued run can be continued as the longer one can.
    CHECK(fs::exists(a / "final.bin"));
    CHECK(fs::file_size(a / "final.bin") == fs::file_size(b / "final.bin"));
}

TEST_CASE("continue: no finished run, no final state, too few events, another scene or an interrupted run: one line, exit 2, folder untouched", "[cli]") {
    const std::string scene = "--set run.discard=10000 --set run.discard_replacements=0 --set analysis.window=100 "
                              "--set output.movie=false -q";
    const fs::path done = scratch("cont-done"), plain = scratch("cont-plain"), off = scratch("cont-off"),
                   empty = scratch("cont-empty");
    REQUIRE(impulse("run --events 20000 " + scene + " --checkpoint-every 20000 --out " + done.string()).code == 0);
    REQUIRE(fs::exists(done / "final.bin"));
    // 20050 and 25050: the last window of 100 is cut short, which a longer run does not do: nothing kept.
    REQUIRE(impulse("run --events 20050 " + scene + " --out " + plain.string()).code == 0);
    REQUIRE(impulse("run --events 25050 " + scene + " --checkpoint-every 20000 --out " + off.string()).code == 0);
    CHECK_FALSE(fs::exists(off / "final.bin"));
    CHECK_FALSE(fs::exists(off / "run.id"));
    fs::create_directories(empty);
    const fs::path interrupted = scratch("cont-interrupted");
    fs::copy(done, interrupted, fs::copy_options::recursive);
    std::ofstream(interrupted / "checkpoint.bin") << "a checkpoint";
    // A summary.json cut short, or one that only contains the words: read as JSON, not searched.
    const fs::path cut = scratch("cont-cut"), words = scratch("cont-words");
    fs::copy(done, cut, fs::copy_options::recursive);
    fs::copy(done, words, fs::copy_options::recursive);
    const std::string summary = slurp(done / "summary.json");
    std::ofstream(cut / "summary.json") << summary.substr(0, summary.find("\"completed\": true") + 17);
    std::ofstream(words / "summary.json") << "xx \"completed\": true yy";
    struct Refusal {
        std::string args, says;
        fs::path dir;
    };
    const std::vector<Refusal> refusals = {
        {"--continue " + empty.string() + " --events 40000", "no finished run", empty},
        {"--continue " + plain.string() + " --events 40000", "no final state", plain},
        {"--continue " + off.string() + " --events 40000", "no final state", off},
        {"--continue " + done.string() + " --events 20000", "must be more", done},
        {"--continue " + done.string() + " --events 15000", "must be more", done},
        {"--continue " + done.string() + " --events 100", "must be more", done},  // below the discard too
        {"--continue " + cut.string() + " --events 40000", "summary.json is damaged", cut},
        {"--continue " + words.string() + " --events 40000", "summary.json is damaged", words},
        {"--continue " + done.string() + " --events 40000 --set hopper.opening=5", "only --events", done},
        {"--continue " + done.string() + " --events 40000 --seed 2", "only --events", done},
        {"--continue " + done.string(), "needs --events", done},
        {"--continue " + interrupted.string() + " --events 40000", "--resume", interrupted},
    };
    for (const Refusal& f : refusals) {
        INFO(f.args);
        const auto before = contents(f.dir);
        const Result r = impulse("run " + f.args);
        CHECK(r.code == 2);
        CHECK(lines(r.err) == 1);
        CHECK(r.err.find(f.says) != std::string::npos);
        CHECK(contents(f.dir) == before);
    }
    // The final state of another run of another seed, copied in: not this folder's run.
    const fs::path other = scratch("cont-other");
    REQUIRE(impulse("run --events 20000 " + scene + " --seed 2 --checkpoint-every 20000 --out " + other.string()).code == 0);
    fs::copy_file(other / "final.bin", done / "final.bin", fs::copy_options::overwrite_existing);
    const auto before = contents(done);
    const Result r = impulse("run --continue " + done.string() + " --events 40000");
    CHECK(r.code == 2);
    CHECK(lines(r.err) == 1);
    CHECK(r.err.find("final.bin") != std::string::npos);
    CHECK(contents(done) == before);
}

TEST_CASE("a write that fails (file size limit) leaves no temporary, the other files and a summary saying which", "[cli]") {
    // ulimit -f 20: no file over 20 KiB (impulse.csv is about 48 KiB, summary.json 2 KiB). impulse
    // ignores SIGXFSZ, so the write fails with EFBIG as on a full disk; no root needed.
    const fs::path out = scratch("write-fail"), base = scratch("write-fail-io");
    fs::create_directories(base);
    if (std::system("bash -c 'ulimit -f 20' 2>/dev/null") != 0) {
        WARN("ulimit -f is not available here: the write-failure test is skipped");
        return;
    }
    const std::string cmd = "bash -c 'ulimit -f 20; " + std::string(IMPULSE_BIN) + " run " + kShort +
                            " --set output.movie=false --out " + out.string() + "' 2> " + (base / "err").string();
    const int status = std::system(cmd.c_str());
    const std::string err = slurp(base / "err");
    INFO(err);
    REQUIRE(WIFEXITED(status));
    CHECK(WEXITSTATUS(status) == 1);
    CHECK(lines(err) == 1);
    CHECK(err.find("impulse.csv: write failed") != std::string::npos);
    // The summary says what failed, and every file that fits was still written.
    const std::string summary = slurp(out / "summary.json");
    CHECK(summary.find("\"completed\": false") != std::string::npos);
    CHECK(summary.find("impulse.csv: write failed") != std::string::npos);
    CHECK(summary.find("\"state_hash\"") != std::string::npos);  // complete, not cut short
    CHECK(fs::exists(out / "clusters.csv"));
    CHECK(fs::exists(out / "scene.resolved.toml"));
    CHECK_FALSE(fs::exists(out / "impulse.csv"));
    for (const auto& e : fs::directory_iterator(out)) {
        INFO(e.path().filename());
        CHECK(e.path().extension() != ".tmp");
        CHECK(e.path().filename() != ".summary.reserve");
    }
}

TEST_CASE("live driven from a pipe: run, steer, stats, frame, plot, save and load, with live.png kept", "[cli]") {
    const fs::path out = scratch("live");
    fs::create_directories(out);
    const fs::path script = out / "script.txt";
    std::ofstream(script) << "# a session\n"
                             "run 20000\n"
                             "set hopper.opening 9\n"
                             "run 20000\n"
                             "stats\n"
                             "frame " << (out / "frame.png").string() << "\n"
                             "plot " << (out / "plot.png").string() << "\n"
                             "save " << (out / "ck").string() << "\n"
                             "run 10000\n"
                             "stats\n"
                             "load " << (out / "ck").string() << "\n"
                             "run 10000\n"
                             "stats\n"
                             "quit\n";
    const Result r = impulse("live -q --out " + out.string(), script.string());
    INFO(r.out << r.err);
    CHECK(r.code == 0);
    CHECK(r.err.empty());
    CHECK(r.out.find("ok: hopper.opening = 9.0") != std::string::npos);
    CHECK(r.out.find("parameters: opening 9,") != std::string::npos);
    CHECK(r.out.find("saved ") != std::string::npos);
    CHECK(r.out.find("loaded ") != std::string::npos);
    for (const char* f : {"live.png", "frame.png", "plot.png"}) {
        INFO(f);
        CHECK(is_png(out / f));
    }
    CHECK(slurp(out / "plot.svg").find("<svg") != std::string::npos);  // the plot's vector twin
    // After load, the same 10000 collisions give the same state as they did the first time.
    std::smatch m;
    const std::regex ke("kinetic_energy ([0-9.e+]+)");
    std::vector<std::string> kes;
    for (std::sregex_iterator it(r.out.begin(), r.out.end(), ke), end; it != end; ++it) kes.push_back((*it)[1]);
    REQUIRE(kes.size() == 3);
    CHECK(kes[1] == kes[2]);
    CHECK(kes[0] != kes[1]);
}

TEST_CASE("live: bad commands get one line each naming the line, the rest still runs, exit 2", "[cli]") {
    const fs::path out = scratch("live-bad");
    fs::create_directories(out);
    const fs::path script = out / "script.txt";
    std::ofstream(script) << "jump\nrun many\nset physics.restitution 1.5\nset hopper.opening 2\n"
                             "set nothing.here 1\nrun 5000\nstats\n";
    const Result r = impulse("live -q --out " + out.string(), script.string());
    CHECK(r.code == 2);
    CHECK(lines(r.err) == 5);
    CHECK(r.err.find("line 1: unknown command 'jump'") != std::string::npos);
    CHECK(r.err.find("line 3: physics.restitution") != std::string::npos);
    CHECK(r.err.find("line 4: ") != std::string::npos);  // would put disks outside the walls
    CHECK(r.out.find("ran 5000 collisions") != std::string::npos);
    CHECK(r.out.find("opening 9,") != std::string::npos);  // nothing was changed
}

TEST_CASE("live: an error line quotes at most a short part of a long word", "[cli]") {
    const fs::path out = scratch("live-long");
    fs::create_directories(out);
    const fs::path script = out / "script.txt";
    const std::string big(100000, '9'), mid(1000, 'x');
    std::ofstream(script) << "run " << big << "\nset hopper.opening " << mid << "\n" << std::string(100000, 'y')
                          << "\nrun " << mid << "\n";
    const Result r = impulse("live -q --out " + out.string(), script.string());
    CHECK(r.code == 2);
    CHECK(lines(r.err) == 4);
    std::istringstream in(r.err);
    for (std::string line; std::getline(in, line);) {
        INFO(line.substr(0, 300));
        CHECK(line.size() < 300);
    }
}

TEST_CASE("live: load reads only a regular file (a FIFO or /dev/zero would block or never end)", "[cli]") {
    const fs::path out = scratch("live-load-bad");
    fs::create_directories(out);
    const fs::path fifo = out / "fifo";
    REQUIRE(std::system(("mkfifo " + fifo.string()).c_str()) == 0);
    const fs::path script = out / "script.txt";
    std::ofstream(script) << "load " << fifo.string() << "\nload /dev/zero\nload " << (out / "none").string()
                          << "\nrun 1000 # a comment after a command\n";
    const Result r = impulse("live -q --out " + out.string(), script.string());
    INFO(r.err);
    CHECK(r.code == 2);
    CHECK(lines(r.err) == 3);
    CHECK(r.err.find("line 1: load: " + fifo.string() + ": not a regular file") != std::string::npos);
    CHECK(r.err.find("line 2: load: /dev/zero: not a regular file") != std::string::npos);
    CHECK(r.err.find("line 3: load: " + (out / "none").string() + ": no such file") != std::string::npos);
    CHECK(r.out.find("ran 1000 collisions") != std::string::npos);
}

TEST_CASE("live: stats with nothing measured (before a run, after load) says not measured yet", "[cli]") {
    const fs::path out = scratch("live-unmeasured");
    fs::create_directories(out);
    const fs::path script = out / "script.txt";
    std::ofstream(script) << "stats\nrun 20000\nstats\nsave " << (out / "ck").string() << "\nload "
                          << (out / "ck").string() << "\nstats\n";
    const Result r = impulse("live -q --out " + out.string(), script.string());
    INFO(r.out << r.err);
    REQUIRE(r.code == 0);
    CHECK(r.err.empty());
    // Three stats; the first and the last had no collision to measure.
    const std::vector<std::string> names{"flow_velocity", "discharge_rate", "mean_impulse", "ratio_peak_min",
                                         "s_max", "frequent_fraction"};
    for (const std::string& name : names) {
        INFO(name);
        const std::regex missing(name + " not measured yet\n"), number(name + " [-0-9.e+]+( \\+- [-0-9.e+]+)?\n");
        CHECK(std::distance(std::sregex_iterator(r.out.begin(), r.out.end(), missing), std::sregex_iterator()) == 2);
        CHECK(std::distance(std::sregex_iterator(r.out.begin(), r.out.end(), number), std::sregex_iterator()) == 1);
    }
    CHECK(r.out.find("0.0000 +- 0.0000") == std::string::npos);
    // The state itself is always known.
    const std::regex ke("kinetic_energy [0-9.e+]+\n");
    CHECK(std::distance(std::sregex_iterator(r.out.begin(), r.out.end(), ke), std::sregex_iterator()) == 3);
}

TEST_CASE("README shows tools/slurm/sweep-array.sh as it is (the file the Slurm test submits)", "[cli]") {
    const std::string readme = slurp(fs::path(IMPULSE_SOURCE_DIR) / "README.md");
    std::ifstream script(fs::path(IMPULSE_SOURCE_DIR) / "tools/slurm/sweep-array.sh");
    int n = 0;
    for (std::string line; std::getline(script, line);) {
        if (line.empty()) continue;
        INFO(line);
        CHECK(readme.find("  " + line + "\n") != std::string::npos);
        ++n;
    }
    CHECK(n > 10);
}

TEST_CASE("the discard can last a number of disk replacements, and every run tests its stationarity", "[cli]") {
    // At a 9 d opening about 450 disks leave per 4e5 collisions: one replacement of the 500
    // disks needs more than run.discard's 1.5e5 collisions, so the discard grows past it.
    const fs::path out = scratch("replacements");
    const Result r = impulse("run --set hopper.opening=9 --events 800000 --set run.discard_replacements=1 "
                             "--set output.movie=false --set output.plots=false -q --out " + out.string());
    REQUIRE(r.code == 0);
    const std::string s = slurp(out / "summary.json");
    const double discarded = json_number(s, "discarded_events");
    CHECK(discarded > 150000);
    CHECK(discarded < 800000);
    CHECK(std::fmod(discarded, 1000) == 0);  // whole windows
    CHECK(s.find("\"stationarity\": {") != std::string::npos);
    CHECK(s.find("\"stationary\": ") != std::string::npos);
    CHECK(s.find("\"ratio_error_converged\": ") != std::string::npos);
    // A discard that never ends within run.events: exit 1, one line, nothing measured.
    const fs::path out2 = scratch("replacements2");
    const Result r2 = impulse("run --set hopper.opening=9 --events 200000 --set run.discard_time=1e6 "
                              "--set output.movie=false -q --out " + out2.string());
    CHECK(r2.code == 1);
    CHECK(r2.err.find("nothing was measured") != std::string::npos);
    // No disk ever leaves a box: the replacements do not apply, run.discard alone ends it.
    const fs::path out3 = scratch("replacements3");
    const Result r3 = impulse("run " + (fs::path(IMPULSE_SOURCE_DIR) / "media/scenes/elastic-box.toml").string() +
                              " --events 60000 --set run.discard_replacements=3 -q --out " + out3.string());
    CHECK(r3.code == 0);
    CHECK(json_number(slurp(out3 / "summary.json"), "discarded_events") == 40000);
}

namespace {

// The fields of one CSV line ("" quoted fields may hold commas; "" inside is a quote).
std::vector<std::string> csv_fields(const std::string& line) {
    std::vector<std::string> f(1);
    bool quoted = false;
    for (std::size_t k = 0; k < line.size(); ++k) {
        const char c = line[k];
        if (quoted && c == '"' && k + 1 < line.size() && line[k + 1] == '"') {
            f.back() += '"';
            ++k;
        } else if (c == '"') {
            quoted = !quoted;
        } else if (c == ',' && !quoted) {
            f.emplace_back();
        } else {
            f.back() += c;
        }
    }
    return f;
}

// Rows of a CSV file as column name -> value, checking every row has the header's width.
std::vector<std::map<std::string, std::string>> csv_rows(const fs::path& p, const std::string& header) {
    std::ifstream in(p);
    std::string line;
    REQUIRE(std::getline(in, line));
    CHECK(line == header);
    const std::vector<std::string> names = csv_fields(line);
    std::vector<std::map<std::string, std::string>> rows;
    while (std::getline(in, line)) {
        const std::vector<std::string> f = csv_fields(line);
        INFO(line);
        REQUIRE(f.size() == names.size());
        std::map<std::string, std::string> row;
        for (std::size_t k = 0; k < f.size(); ++k) row[names[k]] = f[k];
        rows.push_back(row);
    }
    return rows;
}

bool finite_number(const std::string& s) {
    if (s.empty()) return false;
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    return end == s.c_str() + s.size() && std::isfinite(v);
}

}  // namespace

TEST_CASE("bench convergence --quick: a row per run and per aggregate, finite z-scores, a choice", "[cli]") {
    const fs::path out = scratch("bench-convergence");
    const Result r = impulse("bench convergence --quick --jobs 2 --out " + out.string());
    INFO(r.err);
    REQUIRE(r.code == 0);
    CHECK(r.out.find("| 9 | tc 1e-4 | 2 |") != std::string::npos);
    CHECK(r.out.find("| 14.5 | none | 2 |") != std::string::npos);
    CHECK(r.out.find("Chosen: ") != std::string::npos);
    const auto rows = csv_rows(
        out / "bench_convergence.csv",
        "kind,opening,remedy,value,seed,runs,failed,events,discard,ratio,ratio_se,ratio_error,p_min,p_min_se,"
        "mean_impulse,mean_impulse_se,s_max,s_max_se,s_max_error,v_f,v_f_se,v_f_error,collisions_per_unit_time,"
        "wall_seconds,regularised_fraction,z_ratio,z_p_min,z_s_max,z_v_f,ratio_bias,ratio_bias_se,"
        "ratio_half_error,ok,remedy_ok,chosen,error,machine");
    int runs = 0, aggregates = 0, chosen = 0;
    for (const auto& row : rows) {
        INFO(row.at("kind") << " " << row.at("opening") << " " << row.at("remedy") << " " << row.at("value"));
        CHECK(!row.at("machine").empty());
        if (row.at("kind") == "run") {
            ++runs;
            CHECK(row.at("failed") == "0");
            CHECK(row.at("events") == "300000");
            for (const char* c : {"ratio", "ratio_error", "p_min", "s_max", "v_f", "collisions_per_unit_time"})
                CHECK(finite_number(row.at(c)));
        } else {
            REQUIRE(row.at("kind") == "aggregate");
            ++aggregates;
            CHECK(row.at("runs") == "2");
            for (const char* c : {"z_ratio", "z_p_min", "z_s_max", "z_v_f", "ratio_bias", "ratio_half_error",
                                  "ratio_se", "v_f_se"})
                CHECK(finite_number(row.at(c)));
            if (row.at("remedy") == "none") {  // against itself
                CHECK(std::stod(row.at("z_ratio")) == 0);
                CHECK(row.at("ok") == "1");
            }
            chosen += row.at("chosen") == "1";
        }
    }
    CHECK(runs == 2 * 4 * 2);  // openings 9 and 14.5, four remedies, two seeds
    CHECK(aggregates == 2 * 4);
    CHECK(chosen <= 2);  // one remedy (a row at each opening) or none
}

TEST_CASE("bench errors --quick: a row per run and per opening, finite chi^2/dof", "[cli]") {
    const fs::path out = scratch("bench-errors");
    const Result r = impulse("bench errors --quick --jobs 2 --out " + out.string());
    INFO(r.err);
    REQUIRE(r.code == 0);
    CHECK(r.out.find("| 9 | v_f | 4 |") != std::string::npos);
    CHECK(r.out.find("| 14.5 | S_max | 4 |") != std::string::npos);
    const auto rows = csv_rows(out / "bench_errors.csv",
                               "kind,opening,remedy,value,seed,runs,failed,events,discard,v_f,v_f_error,v_f_sd,"
                               "v_f_chi2_dof,v_f_honest,ratio,ratio_error,ratio_sd,ratio_chi2_dof,ratio_honest,"
                               "s_max,s_max_error,s_max_sd,s_max_chi2_dof,s_max_honest,wall_seconds,error,machine");
    int runs = 0, aggregates = 0;
    for (const auto& row : rows) {
        if (row.at("kind") == "run") {
            ++runs;
            CHECK(row.at("failed") == "0");
            for (const char* c : {"v_f", "v_f_error", "ratio", "ratio_error", "s_max", "s_max_error"})
                CHECK(finite_number(row.at(c)));
        } else {
            REQUIRE(row.at("kind") == "aggregate");
            ++aggregates;
            CHECK(row.at("runs") == "4");
            for (const char* c : {"v_f_chi2_dof", "ratio_chi2_dof", "s_max_chi2_dof", "v_f_sd", "ratio_sd"})
                CHECK(finite_number(row.at(c)));
        }
    }
    CHECK(runs == 2 * 4);  // openings 9 and 14.5, four seeds
    CHECK(aggregates == 2);
}

TEST_CASE("bench: --seeds, --jobs and --openings are for convergence and errors, and a bad opening exits 2", "[cli]") {
    const fs::path out = scratch("bench-bad");
    Result r = impulse("bench events --seeds 3 --out " + out.string());
    CHECK(r.code == 2);
    CHECK(lines(r.err) == 1);
    r = impulse("bench errors --openings 30 --out " + out.string());
    CHECK(r.code == 2);
    CHECK(r.err.find("hopper.opening") != std::string::npos);
    CHECK(!fs::exists(out));
    // Every bench: an --out that is a file is refused in one line, before anything runs.
    fs::create_directories(out.parent_path());
    const fs::path file = out.string() + "-file";
    std::ofstream(file) << "a file";
    for (const char* b : {"events", "memory", "render", "accuracy"}) {
        r = impulse(std::string("bench ") + b + " --quick --out " + file.string());
        INFO(b << ": " << r.err);
        CHECK(r.code == 2);
        CHECK(lines(r.err) == 1);
    }
}

TEST_CASE("diff: a pixel differs beyond --tolerance, --max-pixels and --max-fraction set the exit code, --json reports it", "[cli]") {
    const fs::path dir = scratch("diff-known");
    fs::create_directories(dir);
    // 10x10 grey; B differs in three pixels of the top row: red by 10, green by 3, alpha by 200.
    std::vector<std::uint8_t> a(10 * 10 * 4, 100), b;
    for (std::size_t k = 3; k < a.size(); k += 4) a[k] = 255;
    b = a;
    b[0] += 10;
    b[4 + 1] += 3;
    b[8 + 3] -= 200;
    const fs::path pa = dir / "a.png", pb = dir / "b.png", small = dir / "small.png";
    write_rgba_png(pa, 10, 10, a);
    write_rgba_png(pb, 10, 10, b);
    write_rgba_png(small, 10, 9, std::vector<std::uint8_t>(a.begin(), a.begin() + 10 * 9 * 4));
    const std::string ab = "diff " + pa.string() + " " + pb.string();
    auto report = [&](const std::string& opts) {
        const Result r = impulse(ab + " --json " + opts);
        INFO(opts << ": " << r.out << r.err);
        REQUIRE(lines(r.out) == 1);
        auto j = nlohmann::json::parse(r.out);
        j["exit"] = r.code;
        return j;
    };
    nlohmann::json j = report("");
    CHECK(j["same_size"] == true);
    CHECK(j["differing_pixels"] == 3);
    CHECK(j["pixels"] == 100);
    CHECK(j["differing_fraction"] == 0.03);
    CHECK(j["max_channel_difference"] == 200);
    CHECK(j["mean_channel_difference"].get<double>() == Approx((10 + 3 + 200) / 400.0));
    CHECK(j["max_pixels"] == 0);  // neither limit given: no pixel may differ
    CHECK(j["max_fraction"].is_null());
    CHECK(j["within"] == false);
    CHECK(j["exit"] == 1);
    // The tolerance decides which pixels differ: more than 3 leaves red and alpha, more than 10
    // alpha only, 200 and 255 none (then exit 0, whatever the largest difference).
    for (const auto& [tol, n] : std::vector<std::pair<int, int>>{{2, 3}, {3, 2}, {9, 2}, {10, 1}, {199, 1}, {200, 0}, {255, 0}}) {
        INFO("tolerance " << tol);
        j = report("--tolerance " + std::to_string(tol));
        CHECK(j["differing_pixels"] == n);
        CHECK(j["exit"] == (n == 0 ? 0 : 1));
        CHECK(j["max_channel_difference"] == 200);
    }
    // The limits, each on its own and together (both must hold); the exit code follows them.
    CHECK(report("--tolerance 3 --max-pixels 2")["exit"] == 0);
    CHECK(report("--tolerance 3 --max-pixels 1")["exit"] == 1);
    CHECK(report("--tolerance 3 --max-fraction 0.02")["exit"] == 0);
    CHECK(report("--tolerance 3 --max-fraction 0.019")["exit"] == 1);
    CHECK(report("--tolerance 3 --max-fraction 0.02")["max_pixels"].is_null());  // only the fraction limits
    CHECK(report("--tolerance 3 --max-pixels 5 --max-fraction 0.01")["exit"] == 1);
    CHECK(report("--tolerance 3 --max-pixels 1 --max-fraction 0.5")["exit"] == 1);
    CHECK(report("--tolerance 3 --max-pixels 2 --max-fraction 0.02")["within"] == true);
    // The line without --json says the same.
    Result r = impulse(ab + " --tolerance 3");
    CHECK(r.code == 1);
    CHECK(r.out.find("max 200 mean 0.5325 differing 2 of 100 pixels (2.0000%) at tolerance 3: beyond the limits") != std::string::npos);
    // Sizes that differ never pass; bad limits are usage errors.
    r = impulse("diff " + pa.string() + " " + small.string() + " --json --tolerance 255 --max-fraction 1");
    CHECK(r.code == 1);
    j = nlohmann::json::parse(r.out);
    CHECK(j["same_size"] == false);
    CHECK(j["b_size"] == nlohmann::json::array({10, 9}));
    CHECK(j["max_channel_difference"].is_null());
    CHECK(impulse(ab + " --max-fraction 1.5").code == 2);
    CHECK(impulse(ab + " --max-pixels -1").code == 2);
    CHECK(impulse(ab + " --max 0").code == 2);  // the old option is gone, not silently different
}

TEST_CASE("summary.json is strict JSON with provenance, and scene.resolved.toml carries it as comments and still reproduces the run", "[cli]") {
    const fs::path out = scratch("provenance");
    const auto before = std::chrono::system_clock::now();
    const std::string args = "run " + kShort + " --out " + out.string();
    REQUIRE(impulse(args).code == 0);
    const std::string text = slurp(out / "summary.json");
    const auto j = nlohmann::ordered_json::parse(text);  // throws on anything not RFC 8259
    // Key order as written: the status first.
    CHECK(j.begin().key() == "completed");
    const auto& p = j.at("provenance");
    CHECK(p.at("version") == "0.1.0");
    CHECK(p.at("command_line") == std::string(IMPULSE_BIN) + " " + args);
    char host[256] = {};
    REQUIRE(gethostname(host, sizeof host - 1) == 0);
    CHECK(p.at("host") == std::string(host));
    CHECK(p.at("threads").get<unsigned>() > 0);
    CHECK_FALSE(p.at("cpu").get<std::string>().empty());
    // The commit: git's own answer for this source tree, when git is here. A build is taken
    // from HEAD (after a fresh clone, CI's case); one made before the latest commits (ctest does
    // not rebuild) names a commit that HEAD descends from, never one git does not know.
    const fs::path head = scratch("git-head");
    const std::string git = "git -C " + std::string(IMPULSE_SOURCE_DIR);
    if (std::system((git + " rev-parse HEAD > " + head.string() + " 2>/dev/null").c_str()) == 0) {
        std::string sha = slurp(head);
        sha.erase(sha.find_last_not_of("\n") + 1);
        std::string built = p.at("commit").get<std::string>();
        const bool dirty = built.size() > 6 && built.compare(built.size() - 6, 6, "-dirty") == 0;
        if (dirty) built.resize(built.size() - 6);
        INFO("HEAD " << sha << ", built from " << p.at("commit").get<std::string>());
        REQUIRE(built.size() == 40);
        CHECK((built == sha ||
               std::system((git + " merge-base --is-ancestor " + built + " HEAD 2>/dev/null").c_str()) == 0));
    }
    // The start time: UTC, to the second, within this test's run.
    std::tm tm{};
    const std::string start = p.at("start_time");
    REQUIRE(strptime(start.c_str(), "%Y-%m-%dT%H:%M:%SZ", &tm) != nullptr);
    const auto t = std::chrono::system_clock::from_time_t(timegm(&tm));
    CHECK(t >= std::chrono::time_point_cast<std::chrono::seconds>(before));
    CHECK(t <= std::chrono::system_clock::now());
    // Doubles round-trip: the text of each is the shortest that reads back to the same double.
    const double sim_time = j.at("sim_time");
    CHECK(nlohmann::json(sim_time).dump() == [&] {  // the text as written (no regex over the whole file: libstdc++'s recursion overflows the stack under ASan)
        const std::size_t a = text.find("\"sim_time\": ") + 12;
        return text.substr(a, text.find_first_of(",\n", a) - a);
    }());
    // scene.resolved.toml: the same provenance as leading comments.
    const std::string toml = slurp(out / "scene.resolved.toml");
    CHECK(toml.rfind("# impulse 0.1.0, commit " + p.at("commit").get<std::string>() + "\n# command: ", 0) == 0);
    CHECK(toml.find("\n# started " + start + " on " + host) != std::string::npos);
    // ... and still runs to the same results (reproducible() leaves provenance and wall clock out).
    const fs::path again = scratch("provenance-again");
    REQUIRE(impulse("run " + (out / "scene.resolved.toml").string() + " -q --out " + again.string()).code == 0);
    CHECK(reproducible(slurp(again / "summary.json")) == reproducible(text));
    CHECK(uncommented(slurp(again / "scene.resolved.toml")) == uncommented(toml));
    CHECK(nlohmann::json::parse(slurp(again / "summary.json"))["provenance"]["command_line"] ==
          std::string(IMPULSE_BIN) + " run " + (out / "scene.resolved.toml").string() + " -q --out " + again.string());
}

TEST_CASE("a damaged summary.json or sweep.json: merge says which file in one line, exit 1 or 2, nothing read as 0", "[cli]") {
    const fs::path dir = scratch("damaged");
    REQUIRE(impulse("sweep --vary hopper.opening=5,7 --set run.events=20000 --set run.discard=5000 "
                    "--set run.discard_replacements=0 -q --out " + dir.string()).code == 0);
    const fs::path point = dir / "hopper.opening=5" / "summary.json";
    const std::string good = slurp(point);
    const std::string plan = slurp(dir / "sweep.json");
    CHECK(nlohmann::json::parse(plan)["vary"][0]["values"] == nlohmann::json::array({"5", "7"}));
    // Hex, NaN, a trailing comma, a cut-off file: each refused, naming the file.
    for (const std::string& bad : {std::regex_replace(good, std::regex("\"events\": [0-9]+"), "\"events\": 0x10"),
                                   std::regex_replace(good, std::regex("\"flow_velocity\": [^,\n]+"), "\"flow_velocity\": NaN"),
                                   std::regex_replace(good, std::regex("\n}"), ",\n}"), good.substr(0, good.size() / 2)}) {
        std::ofstream(point) << bad;
        const Result r = impulse("merge " + dir.string());
        INFO(bad.substr(0, 200));
        CHECK(r.code == 1);
        CHECK(lines(r.err) == 1);
        CHECK(r.err.find(point.string() + ": summary.json is damaged") != std::string::npos);
    }
    // null is "not measured": an empty cell in sweep.csv, not 0.
    std::ofstream(point) << std::regex_replace(good, std::regex("\"s_max\": [^,\n]+"), "\"s_max\": null");
    REQUIRE(impulse("merge " + dir.string() + " ").code == 0);
    const Columns c = read_csv(dir / "sweep.csv");
    REQUIRE(c.at("s_max").size() == 2);
    CHECK(std::isnan(c.at("s_max")[0]));
    CHECK(c.at("s_max")[1] > 0);
    std::ofstream(dir / "sweep.json") << plan.substr(0, plan.size() - 3);
    const Result r = impulse("merge " + dir.string());
    CHECK(r.code != 0);
    CHECK(lines(r.err) == 1);
    CHECK(r.err.find((dir / "sweep.json").string() + ": not a sweep plan") != std::string::npos);
}

TEST_CASE("every CSV column a run, a sweep and impulse model write has its unit in README's table", "[cli]") {
    const fs::path run = scratch("units-run"), sweep = scratch("units-sweep"), model = scratch("units-model");
    REQUIRE(impulse("run " + kShort + " --set output.movie=false --out " + run.string()).code == 0);
    for (const char* f : {"impulse.csv", "impulse_wall.csv", "impulse_every.csv"}) check_units(run / f, "`impulse.csv`");
    check_units(run / "velocity.csv", "`velocity.csv`");
    check_units(run / "clusters.csv", "`clusters.csv`");
    REQUIRE(impulse("sweep --vary hopper.opening=5 --vary run.seed=1,2 --set run.events=20000 --set run.discard=5000 "
                    "--set run.discard_replacements=0 --set output.movie=false -q --out " + sweep.string()).code == 0);
    check_units(sweep / "sweep.csv", "`sweep.csv`", {"hopper.opening", "run.seed"});
    check_units(sweep / "sweep_seeds.csv", "`sweep_seeds.csv`", {"hopper.opening"});
    REQUIRE(impulse("model --from " + run.string() + " --smax 5,20 --out " + model.string()).code == 0);
    check_units(model / "model_ratio.csv", "`model_ratio.csv` (`impulse model`)");
    check_units(model / "model_ratio_comparison.csv", "`model_ratio.csv` (`impulse model`)");
    check_units(model / "model_pi.csv", "`model_pi.csv`");
}

TEST_CASE("a run that measured nothing writes null, not 0, for what it did not measure", "[cli]") {
    const fs::path out = scratch("unmeasured");
    // 5000 collisions, all of them the discard (not over then: too few disks replaced): the run
    // fails, nothing measured, but its summary is written.
    CHECK(impulse("run --events 5000 --set run.discard=5000 --set output.movie=false -q --out " + out.string()).code == 1);
    const auto j = nlohmann::json::parse(slurp(out / "summary.json"));
    CHECK(j["events"] == 5000);
    for (const char* k : {"mean_impulse", "ratio_peak_min", "small_impulse_slope", "tau_bar", "frequent_fraction",
                          "s_max", "mean_cluster_size", "cluster_aspect", "mean_approach_speed"}) {
        INFO(k);
        REQUIRE(j.contains(k));
        CHECK(j[k].is_null());
    }
    CHECK(j["speed_fit"].is_null());
    CHECK(j["impulse_fraction_below"].is_null());
    CHECK(j["flow_velocity"].is_null());
    CHECK(j["flow_velocity_error"].is_null());
    // What was measured stays a number: the collisions counted, and a zero that is a zero.
    CHECK(j["impulse_collisions"] == 0);
    CHECK(j["counts"]["disk"].is_number());
    // 4000 measured collisions: values, but too few samples for some errors (0 before), and no
    // impulse in the I_min bin (a ratio of 0 before): those are null, the rest numbers.
    const fs::path brief = scratch("unmeasured-errors");
    REQUIRE(impulse("run --events 5000 --set run.discard=1000 --set run.discard_replacements=0 --set output.movie=false -q --out " +
                    brief.string()).code == 0);
    const auto b = nlohmann::json::parse(slurp(brief / "summary.json"));
    for (const char* k : {"flow_velocity", "mean_impulse", "mean_impulse_error", "s_max", "tau_bar", "frequent_fraction"}) {
        INFO(k);
        CHECK(b[k].get<double>() > 0);
    }
    for (const char* k : {"flow_velocity_error", "s_max_error", "ratio_peak_min", "ratio_error"}) {
        INFO(k);
        CHECK(b[k].is_null());
    }
}

TEST_CASE("watchdogs end to end: an overlap, a disk outside, a non-finite impulse and an energy rise each stop a real run",
          "[cli]") {
    // IMPULSE_TEST_FAULT (test only, tools/run/simulate.cpp) breaks the engine's state after the
    // first chunk that ends at or past collision 5000 (here: the end of the discard). Each
    // watchdog must end the run with exit 1, one line on stderr naming the event, and a
    // summary.json that says the run did not complete and why.
    struct Case {
        const char* fault;
        const char* scene;
        const char* names;
    };
    // The energy watchdog watches where nothing is re-injected; an elastic box, where the energy
    // must stay put, shows a 1% rise in the velocities at once (in a dissipative scene the
    // losses of the next chunk could hide it).
    static const char* kElasticBox = " --set scene.kind=box --set physics.restitution=1 --set physics.gravity=0";
    for (const Case& c : {Case{"overlap", "", "overlap of "}, Case{"outside", "", "left the domain"},
                          Case{"nonfinite", "", "non-finite state at disk"},
                          Case{"energy", kElasticBox, "energy grew"}}) {
        INFO(c.fault);
        const fs::path out = scratch(std::string("fault-") + c.fault);
        const fs::path base = scratch("fault-io");
        fs::create_directories(base);
        const std::string cmd = std::string("IMPULSE_TEST_FAULT=") + c.fault + ":5000 " + IMPULSE_BIN + " run " +
                                kShort + c.scene + " --set output.movie=false --out " + out.string() + " 2> " +
                                (base / "err").string();
        const int status = std::system(cmd.c_str());
        const std::string err = slurp(base / "err");
        INFO("stderr: " << err);
        CHECK(WIFEXITED(status));
        CHECK(WEXITSTATUS(status) == 1);
        CHECK(lines(err) == 1);
        CHECK(err.find(c.names) != std::string::npos);
        REQUIRE(fs::exists(out / "summary.json"));
        const auto s = nlohmann::json::parse(slurp(out / "summary.json"));
        CHECK(s["completed"] == false);
        CHECK(s["error"].get<std::string>().find(c.names) != std::string::npos);
        // The engine's watchdogs stop the chunk they fire in; the energy watchdog looks between
        // chunks, here at the end of the run's last one.
        CHECK(s["events"].get<double>() >= 5000);
        if (std::string(c.fault) != "energy") CHECK(s["events"].get<double>() < 20000);
    }
    // The same runs without the fault complete: the fault, not the scene, stopped them. The
    // open hopper's summary has a flow velocity measured by the flow observer, and disks
    // leaving: 1.89 sqrt(g d) here, the start-up transient of the lattice's release measured
    // after only 5000 collisions, faster than the steady 1.0 (engine/scene.h).
    for (const char* scene : {"", kElasticBox}) {
        const fs::path out = scratch("fault-none");
        const Result r = impulse("run " + kShort + scene + " --set output.movie=false --out " + out.string());
        INFO(r.err);
        CHECK(r.code == 0);
        if (*scene) continue;  // the box: no flow
        const auto s = nlohmann::json::parse(slurp(out / "summary.json"));
        REQUIRE(s["flow_velocity"].is_number());
        CHECK(s["flow_velocity"].get<double>() > 0.5);
        CHECK(s["flow_velocity"].get<double>() < 3);
        CHECK(s["discharge_rate"].get<double>() > 0);
    }
}

TEST_CASE("atomic write end to end: a summary.json that cannot be written is not left half-written, the run says why with exit 1",
          "[cli]") {
    // The temporary name is taken (a folder summary.json.tmp sits there), so the run cannot write
    // its summary: it says so in one line with exit 1 and no summary.json appears under the final
    // name. A writer that skipped the temporary name would have written summary.json directly.
    // (A second run into a folder that holds a run is refused, and --force removes the old files
    // first, so the replace-in-place case is covered by output_tests.)
    const fs::path out = scratch("atomic");
    fs::create_directories(out / "summary.json.tmp");
    const Result r = impulse("run " + kShort + " --set output.movie=false --out " + out.string());
    INFO(r.err);
    CHECK(r.code == 1);
    CHECK(lines(r.err) == 1);
    CHECK(r.err.find("summary.json") != std::string::npos);
    CHECK_FALSE(fs::exists(out / "summary.json"));
}

TEST_CASE("a misspelt scene key is answered with the nearest key, an unrelated word with the list", "[cli]") {
    const fs::path out = scratch("did-you-mean");
    const Result r = impulse("run --set hopper.openning=8 -q --out " + out.string());
    CHECK(r.code == 2);
    CHECK(r.err == "impulse: --set hopper.openning=8: unknown key; did you mean hopper.opening?\n");
    CHECK(impulse("run --set particles.cont=8 -q --out " + out.string()).err.find("did you mean particles.count?") !=
          std::string::npos);
    const Result far = impulse("run --set zebra.stripes=8 -q --out " + out.string());
    CHECK(far.err.find("did you mean") == std::string::npos);
    CHECK(far.err.find("unknown key (see `impulse run --help` for the list)") != std::string::npos);
    // In a scene file too, and for sweep's --vary.
    const fs::path scene = scratch("did-you-mean.toml");
    std::ofstream(scene) << "[physics]\nrestitutoin = 0.9\n";
    CHECK(impulse("run " + scene.string() + " -q --out " + out.string()).err.find(
              ":2: physics.restitutoin: unknown key; did you mean physics.restitution?") != std::string::npos);
    CHECK(impulse("sweep --vary hoper.opening=8,9 -q --out " + out.string()).err ==
          "impulse: --vary hoper.opening: unknown key; did you mean hopper.opening?\n");
    CHECK_FALSE(fs::exists(out));
}

TEST_CASE("an unknown command is named, with the nearest command when one is close", "[cli]") {
    const Result r = impulse("rn --events 1000");
    CHECK(r.code == 2);
    CHECK(r.err == "impulse: rn: unknown command; did you mean run? (see impulse --help)\n");
    CHECK(impulse("swep").err.find("did you mean sweep?") != std::string::npos);
    const Result far = impulse("xylophone");
    CHECK(far.code == 2);
    CHECK(far.err == "impulse: xylophone: unknown command (see impulse --help)\n");
    CHECK(impulse("--version").code == 0);  // options before a command are still CLI11's
    CHECK(impulse("--help").code == 0);
    // An option before any command is named (CLI11 said only that a command is required), and
    // --version takes nothing after it.
    const Result opt = impulse("--bogus");
    CHECK(opt.code == 2);
    CHECK(opt.err == "impulse: --bogus: not an option here; options come after a command (see impulse --help)\n");
    CHECK(impulse("--version extra").code == 2);
    // A bench opening that is not a positive number is named in one short line.
    const Result neg = impulse("bench errors --openings -1");
    CHECK(neg.code == 2);
    CHECK(neg.err.find("-1 is not a positive number of disk diameters") != std::string::npos);
    CHECK(neg.err.size() < 200);
}

TEST_CASE("every --set error names the key and the value given", "[cli]") {
    const fs::path out = scratch("set-value");
    // Refused by validation (the scene as a whole) ...
    CHECK(impulse("run --set particles.count=-5 -q --out " + out.string()).err ==
          "impulse: --set particles.count=-5: must be at least 1\n");
    // ... and by the key's own reader.
    CHECK(impulse("run --set physics.restitution=high -q --out " + out.string()).err ==
          "impulse: --set physics.restitution=high: expected a number, got 'high'\n");
    // A file's error keeps FILE:LINE, not --set.
    const fs::path scene = scratch("set-value.toml");
    std::ofstream(scene) << "[particles]\ncount = -5\n";
    CHECK(impulse("run " + scene.string() + " -q --out " + out.string()).err.find(":2: particles.count: must be at least 1") !=
          std::string::npos);
    CHECK_FALSE(fs::exists(out));
}

TEST_CASE("live: a misspelt key in set is an unknown key with the nearest one, not a key that cannot change", "[cli]") {
    const fs::path out = scratch("live-misspelt");
    fs::create_directories(out);
    const fs::path script = out / "script.txt";
    std::ofstream(script) << "set hopper.openin 8\nset particles.count 5\nset hopper.widht 30\n";
    const Result r = impulse("live -q --out " + out.string(), script.string());
    CHECK(r.code == 2);
    CHECK(lines(r.err) == 3);
    // Only keys that `set` takes are suggested: hopper.width is nearest but cannot be steered.
    CHECK(r.err.find("line 3: set hopper.widht: unknown key; the keys that can be set here: hopper.opening, "
                     "hopper.sieve_reflect") != std::string::npos);
    CHECK(r.err.find("did you mean hopper.width") == std::string::npos);
    CHECK(r.err.find("line 1: set hopper.openin: unknown key; did you mean hopper.opening?") != std::string::npos);
    CHECK(r.err.find("cannot be changed while running") != std::string::npos);  // line 2: a real key
    CHECK(r.err.find("line 1: hopper.openin: cannot be changed") == std::string::npos);
}

TEST_CASE("merge and sweep count one point as 1 point", "[cli]") {
    const fs::path out = scratch("one-point");
    const Result r = impulse("sweep --vary hopper.opening=9 --set run.events=3000 --set run.discard=1000 "
                             "--set run.discard_replacements=0 --set output.movie=false --set output.plots=false "
                             "--jobs 1 --out " + out.string());
    REQUIRE(r.code == 0);
    CHECK(r.out.find("impulse: sweep of 1 point: 1 to run, 0 already done") != std::string::npos);
    CHECK(r.out.find("1 points") == std::string::npos);
}

TEST_CASE("a short run with the default discard discards a quarter of it and says so, a given discard is kept", "[cli]") {
    const fs::path out = scratch("short-run");
    const std::string common = " --set run.discard_replacements=0 --set output.movie=false --set output.plots=false";
    const Result r = impulse("run --events 1e4" + common + " --out " + out.string());
    INFO(r.err);
    REQUIRE(r.code == 0);
    CHECK(r.err.find("impulse: run.events = 10000 is short: discarding 2500 collisions, not 150000\n") != std::string::npos);
    CHECK(json_number(slurp(out / "summary.json"), "discarded_events") == 2500);
    CHECK(slurp(out / "scene.resolved.toml").find("discard = 2500 ") != std::string::npos);
    // README's short run as a new user types it: nothing given but the length.
    const fs::path plain = scratch("short-run-plain");
    const Result u = impulse("run --events 1e5 --set output.movie=false --set output.plots=false --out " + plain.string());
    INFO(u.err);
    CHECK(u.code == 0);
    CHECK(u.err.find("impulse: run.events = 100000 is short: discarding 25000 collisions, not 150000, without waiting "
                     "for every disk to be replaced once (run.discard_replacements = 0)\n") != std::string::npos);
    CHECK(json_number(slurp(plain / "summary.json"), "discarded_events") == 25000);
    // -q: the note is not printed, the cap is the same.
    const fs::path quiet = scratch("short-run-q");
    const Result q = impulse("run --events 1e4 -q" + common + " --out " + quiet.string());
    CHECK(q.code == 0);
    CHECK(q.err.empty());
    // A discard the user gave is never changed: one over run.events is still refused.
    const Result given = impulse("run --events 1e4 --set run.discard=20000 -q --out " + scratch("short-run-given").string());
    CHECK(given.code == 2);
    CHECK(given.err.find("run.discard=20000: 20000 exceeds run.events = 10000") != std::string::npos);
    // sweep takes --events and --seed as run does (and says the same once).
    const fs::path sw = scratch("short-sweep");
    const Result s = impulse("sweep --vary hopper.opening=9,10 --events 8000 --seed 3" + common + " --jobs 1 --out " + sw.string());
    INFO(s.err);
    REQUIRE(s.code == 0);
    CHECK(s.err.find("impulse: run.events = 8000 is short: discarding 2000 collisions, not 150000\n") != std::string::npos);
    const std::string p = slurp(sw / "hopper.opening=9" / "scene.resolved.toml");
    CHECK(p.find("events = 8000 ") != std::string::npos);
    CHECK(p.find("seed = 3 ") != std::string::npos);
}

TEST_CASE("a run ends with one human line on stderr: the measured numbers and where the files are (none with -q)", "[cli]") {
    const fs::path out = scratch("human-summary");
    const Result r = impulse("run --events 30000 --set run.discard=5000 --set run.discard_replacements=0 "
                             "--set output.movie=false --out " + out.string());
    REQUIRE(r.code == 0);
    INFO(r.err);
    const auto j = nlohmann::json::parse(slurp(out / "summary.json"));
    // The line's numbers are summary.json's, to three figures.
    REQUIRE(j["flow_velocity"].is_number());
    char vf[32];
    std::snprintf(vf, sizeof vf, "v_f %.3g", j["flow_velocity"].get<double>());
    CHECK(r.err.find("impulse: done: 30000 collisions in ") != std::string::npos);
    CHECK(r.err.find(vf) != std::string::npos);
    CHECK(r.err.find("<I> ") != std::string::npos);
    CHECK(r.err.find("; results in " + out.string() + "/ (summary.json, impulse.png)\n") != std::string::npos);
    CHECK(r.err.find("movie.mp4") == std::string::npos);  // not written, not named
    CHECK(r.err.find("frames") == std::string::npos);
    // Unmeasured values (null in summary.json) are left out, never shown as 0.
    if (j["ratio_peak_min"].is_null()) CHECK(r.err.find("ratio") == std::string::npos);
    const Result q = impulse("run --events 30000 --set run.discard=5000 --set run.discard_replacements=0 "
                             "--set output.movie=false -q --out " + scratch("human-summary-q").string());
    CHECK(q.code == 0);
    CHECK(q.err.empty());
}

TEST_CASE("run into a folder that holds another run is refused, and --force removes that run's files, and only those", "[cli]") {
    const fs::path out = scratch("rerun");
    const std::string small = "run --events 6000 --set run.discard=1000 --set run.discard_replacements=0 "
                              "--set output.movie=false --set output.plots=false -q --out " + out.string();
    REQUIRE(impulse(small + " --trajectory xyz").code == 0);
    REQUIRE(fs::exists(out / "trajectory.xyz"));
    std::ofstream(out / "notes.txt") << "mine\n";
    const std::string before = slurp(out / "summary.json");
    const Result r = impulse(small);
    CHECK(r.code == 2);
    CHECK(r.err == "impulse: " + out.string() +
                       " holds another run (summary.json); choose another --out or add --force to replace it\n");
    CHECK(slurp(out / "summary.json") == before);  // untouched
    CHECK(fs::exists(out / "trajectory.xyz"));
    // A folder with only a resolved scene (a run stopped before its summary) is a run too.
    const fs::path half = scratch("rerun-half");
    fs::create_directories(half);
    std::ofstream(half / "scene.resolved.toml") << "\n";
    CHECK(impulse("run --events 1000 -q --out " + half.string()).err.find("holds another run (scene.resolved.toml)") !=
          std::string::npos);
    // --force: the new run alone, no stale trajectory beside it; the user's file stays.
    const Result f = impulse(small + " --force");
    CHECK(f.code == 0);
    CHECK(fs::exists(out / "summary.json"));
    CHECK_FALSE(fs::exists(out / "trajectory.xyz"));
    CHECK(slurp(out / "notes.txt") == "mine\n");
    CHECK(json_number(slurp(out / "summary.json"), "events") == 6000);
    // --force belongs to a new run.
    CHECK(impulse("run --resume " + out.string() + " --force").code == 2);
}
