#include "scene_keys.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>
#include <utility>

namespace impulse {

std::string quoted_part(std::string_view text, std::size_t max) {
    if (text.size() <= max) return std::string(text);
    return std::string(text.substr(0, max)) + "... (" + std::to_string(text.size()) + " characters)";
}

std::string format_double(double x) {
    char buf[64];
    auto res = std::to_chars(buf, buf + sizeof buf, x);  // shortest round-trip form
    std::string s(buf, res.ptr);
    // Keep floats visibly floats in TOML ("20.0", not "20").
    if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
    return s;
}

namespace {

std::optional<std::string> parse_double(const std::string& text, double& out) {
    const char* b = text.c_str();
    char* e = nullptr;
    errno = 0;
    const double v = std::strtod(b, &e);
    if (e == b || *e != '\0') return "expected a number, got '" + quoted_part(text) + "'";
    if (errno == ERANGE || !std::isfinite(v)) return "number out of range: '" + quoted_part(text) + "'";
    out = v;
    return std::nullopt;
}

template <class Int>
std::optional<std::string> parse_int(const std::string& text, Int& out) {
    // Accept 2000000, 2e6 and 2_000_000: scene files are written by hand.
    std::string t;
    for (char c : text)
        if (c != '_') t += c;
    Int v{};
    auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    // A TOML integer is 64-bit signed: a larger unsigned value (a seed) could not be written to
    // scene.resolved.toml and read back, so it is refused here already.
    constexpr auto kTomlMax = static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
    if (ec == std::errc() && p == t.data() + t.size()) {
        if (std::is_unsigned_v<Int> && static_cast<std::uint64_t>(v) > kTomlMax)
            return "integer out of range: '" + quoted_part(text) + "' (at most 2^63 - 1, a TOML integer)";
        out = v;
        return std::nullopt;
    }
    double d = 0;
    if (!parse_double(t, d) && d == std::floor(d) && std::fabs(d) < 9.0e15) {
        if (d < 0 && std::is_unsigned_v<Int>) return "expected a non-negative integer, got '" + quoted_part(text) + "'";
        out = static_cast<Int>(d);
        return std::nullopt;
    }
    if (ec == std::errc::result_out_of_range || (!parse_double(t, d) && std::fabs(d) >= 9.0e15))
        return "integer out of range: '" + quoted_part(text) + "'";
    return "expected an integer, got '" + quoted_part(text) + "'";
}

std::optional<std::string> parse_bool(const std::string& text, bool& out) {
    if (text == "true" || text == "1") {
        out = true;
        return std::nullopt;
    }
    if (text == "false" || text == "0") {
        out = false;
        return std::nullopt;
    }
    return "expected true or false, got '" + quoted_part(text) + "'";
}

std::string quote(const std::string& s) { return "\"" + s + "\""; }

template <class Section, class T>
SceneKey make_key(std::string name, std::string unit, std::string help, Section SceneDef::*sec,
                  T Section::*mem) {
    SceneKey k{std::move(name), std::move(unit), std::move(help), {}, {}};
    if constexpr (std::is_same_v<T, double>) k.type = SceneValue::Number;
    else if constexpr (std::is_same_v<T, bool>) k.type = SceneValue::Boolean;
    else if constexpr (std::is_integral_v<T>) k.type = SceneValue::Integer;
    k.set = [sec, mem](SceneDef& s, const std::string& text) -> std::optional<std::string> {
        T& ref = s.*sec.*mem;
        if constexpr (std::is_same_v<T, double>) return parse_double(text, ref);
        else if constexpr (std::is_same_v<T, bool>) return parse_bool(text, ref);
        else if constexpr (std::is_integral_v<T>) return parse_int(text, ref);
        else {
            ref = text;
            return std::nullopt;
        }
    };
    k.get = [sec, mem](const SceneDef& s) -> std::string {
        const T& ref = s.*sec.*mem;
        if constexpr (std::is_same_v<T, double>) return format_double(ref);
        else if constexpr (std::is_same_v<T, bool>) return ref ? "true" : "false";
        else if constexpr (std::is_integral_v<T>) return std::to_string(ref);
        else return quote(ref);
    };
    return k;
}

template <class Section, class E>
SceneKey make_enum_key(std::string name, std::string help, Section SceneDef::*sec, E Section::*mem,
                       std::vector<std::pair<std::string, E>> names) {
    std::string choices;
    for (auto& [n, v] : names) choices += (choices.empty() ? "" : " | ") + quote(n);
    SceneKey k{std::move(name), "-", help + " (" + choices + ")", {}, {}};
    k.set = [sec, mem, names, choices](SceneDef& s, const std::string& text)
        -> std::optional<std::string> {
        for (auto& [n, v] : names)
            if (n == text) {
                s.*sec.*mem = v;
                return std::nullopt;
            }
        return "expected one of " + choices + ", got '" + quoted_part(text) + "'";
    };
    k.get = [sec, mem, names](const SceneDef& s) -> std::string {
        for (auto& [n, v] : names)
            if (v == s.*sec.*mem) return quote(n);
        return "\"?\"";
    };
    return k;
}

void add_scene_keys(std::vector<SceneKey>& k) {
    using S = SceneDef;
    k.push_back(make_enum_key("scene.kind",
                              "geometry: the paper's hopper, or a periodic box for validation",
                              &S::scene, &SceneSection::kind,
                              {{"hopper", SceneKind::Hopper}, {"box", SceneKind::Box}}));
}

void add_particles_keys(std::vector<SceneKey>& k) {
    using S = SceneDef;
    k.push_back(make_key("particles.count", "-", "number of disks (constant during a run)",
                         &S::particles, &ParticlesDef::count));
    k.push_back(make_key("particles.diameter", "d", "disk diameter (the length unit)",
                         &S::particles, &ParticlesDef::diameter));
    k.push_back(make_key("particles.mass", "m", "disk mass (the mass unit)", &S::particles,
                         &ParticlesDef::mass));
    k.push_back(make_key("particles.packing_fraction", "-",
                         "box only: area fraction covered by disks; sets the box side",
                         &S::particles, &ParticlesDef::packing_fraction));
    k.push_back(make_key("particles.temperature", "m g d",
                         "box only: initial granular temperature T = KE/(N-1)", &S::particles,
                         &ParticlesDef::temperature));
}

void add_hopper_keys(std::vector<SceneKey>& k) {
    using S = SceneDef;
    k.push_back(make_key("hopper.width", "d", "inner width of the vertical section", &S::hopper,
                         &HopperDef::width));
    k.push_back(make_key("hopper.height", "d", "height of the vertical section above the funnel",
                         &S::hopper, &HopperDef::height));
    k.push_back(make_key("hopper.funnel_angle", "degrees",
                         "angle of the funnel walls from the horizontal", &S::hopper,
                         &HopperDef::funnel_angle));
    k.push_back(make_key("hopper.opening", "d", "width of the opening (sieve) at the bottom",
                         &S::hopper, &HopperDef::opening));
    k.push_back(make_key("hopper.sieve_reflect", "-",
                         "probability p that the sieve reflects a disk (else it leaves and is "
                         "re-injected at the top)",
                         &S::hopper, &HopperDef::sieve_reflect));
    k.push_back(make_key("hopper.sieve_restitution", "-",
                         "normal restitution of a sieve reflection", &S::hopper,
                         &HopperDef::sieve_restitution));
    k.push_back(make_enum_key("hopper.inject_velocity",
                              "velocity of a re-injected disk: (0, v_y at exit) or at rest",
                              &S::hopper, &HopperDef::inject_velocity,
                              {{"exit", InjectVelocity::Exit}, {"rest", InjectVelocity::Rest}}));
    k.push_back(make_key("hopper.inject_below_ceiling", "d",
                         "height of the injection line below the ceiling", &S::hopper,
                         &HopperDef::inject_below_ceiling));
}

void add_physics_keys(std::vector<SceneKey>& k) {
    using S = SceneDef;
    k.push_back(make_key("physics.gravity", "g", "magnitude of gravity (0 for none)",
                         &S::physics, &PhysicsDef::gravity));
    k.push_back(make_key("physics.gravity_direction", "degrees",
                         "direction of gravity from the +x axis (-90 = down)", &S::physics,
                         &PhysicsDef::gravity_direction));
    k.push_back(make_key("physics.restitution", "-", "disk-disk coefficient of restitution mu",
                         &S::physics, &PhysicsDef::restitution));
    k.push_back(make_key("physics.wall_restitution", "-", "wall restitution, normal direction",
                         &S::physics, &PhysicsDef::wall_restitution));
    k.push_back(make_key("physics.wall_tangential", "-",
                         "wall restitution, tangential direction (1 = smooth wall)", &S::physics,
                         &PhysicsDef::wall_tangential));
    k.push_back(make_enum_key("physics.regularise",
                              "inelastic-collapse remedy: TC model, velocity cutoff, or none",
                              &S::physics, &PhysicsDef::regularise,
                              {{"tc", Regularise::TC},
                               {"cutoff", Regularise::Cutoff},
                               {"none", Regularise::None}}));
    k.push_back(make_key("physics.tc", "sqrt(d/g)",
                         "TC model: a collision is elastic if a partner collided within tc",
                         &S::physics, &PhysicsDef::tc));
    k.push_back(make_key("physics.v_cutoff", "sqrt(g d)",
                         "cutoff model: a collision is elastic below this normal speed",
                         &S::physics, &PhysicsDef::v_cutoff));
}

void add_run_keys(std::vector<SceneKey>& k) {
    using S = SceneDef;
    k.push_back(make_key("run.events", "-", "collisions to simulate, discarded ones included",
                         &S::run, &RunDef::events));
    k.push_back(make_key("run.discard", "-", "first collisions left out of every measurement (left at 150000, a run under 600000 collisions discards a quarter)",
                         &S::run, &RunDef::discard));
    k.push_back(make_key("run.discard_time", "sqrt(d/g)",
                         "the discard lasts at least this much simulated time as well",
                         &S::run, &RunDef::discard_time));
    k.push_back(make_key("run.discard_replacements", "N disks",
                         "hopper: the discard lasts until this many times N disks have left through the sieve as well (ignored where none leave)",
                         &S::run, &RunDef::discard_replacements));
    k.push_back(make_key("run.seed", "-", "random seed (initial state, sieve, injection)",
                         &S::run, &RunDef::seed));
    k.push_back(make_key("run.initial_speed", "sqrt(g d)",
                         "hopper: rms speed of the random initial velocities", &S::run,
                         &RunDef::initial_speed));
    k.push_back(make_enum_key("run.start",
                              "hopper: initial state: a square lattice at 1.1 d, or a pile deposited disk by disk under gravity; "
                              "docs/statistics.md says why the lattice is the default",
                              &S::run, &RunDef::start,
                              {{"lattice", StartState::Lattice}, {"pile", StartState::Pile}}));
}

void add_analysis_keys(std::vector<SceneKey>& k) {
    using S = SceneDef;
    k.push_back(make_key("analysis.impulses", "-", "record impulses: P(I) split by frequent/rare, wall P(I), approach speeds",
                         &S::analysis, &AnalysisDef::impulses));
    k.push_back(make_key("analysis.frequent_factor", "-",
                         "omega0 = 1/(factor * tau_bar) defines frequent colliders", &S::analysis,
                         &AnalysisDef::frequent_factor));
    k.push_back(make_enum_key("analysis.frequent_rule",
                              "frequent if a disk's rate in the window exceeds omega0 (\"rate\"), or its count exceeds the "
                              "window's collisions / frequent_factor, 20 of 1000 (\"count\", the paper's "
                              "wording); impulse paper --study choices compares them",
                              &S::analysis, &AnalysisDef::frequent_rule,
                              {{"rate", FrequentRule::Rate}, {"count", FrequentRule::Count}}));
    k.push_back(make_key("analysis.window", "events", "collisions per observer window (flow and pressure samples, frequent-collider classification)",
                         &S::analysis, &AnalysisDef::window));
    k.push_back(make_key("analysis.clusters", "-", "find clusters of frequent colliders, P(S), S_max",
                         &S::analysis, &AnalysisDef::clusters));
    k.push_back(make_enum_key("analysis.cluster_link",
                              "what joins two frequent disks into a cluster: a collision between "
                              "them in the window, or centres closer than contact_distance at "
                              "its end",
                              &S::analysis, &AnalysisDef::cluster_link,
                              {{"collision", ClusterLink::Collision}, {"contact", ClusterLink::Contact}}));
    k.push_back(make_key("analysis.contact_distance", "d",
                         "cluster_link = \"contact\": largest centre distance of linked disks",
                         &S::analysis, &AnalysisDef::contact_distance));
    k.push_back(make_key("analysis.i_min", "<I>", "I_min of the ratio P(I_peak)/P(I_min)",
                         &S::analysis, &AnalysisDef::i_min));
    k.push_back(make_enum_key("analysis.bins", "binning of P(I) in impulse.csv", &S::analysis,
                              &AnalysisDef::bins,
                              {{"linear", BinScale::Linear}, {"log", BinScale::Log}}));
    k.push_back(make_key("analysis.bin_count", "-", "number of P(I) bins", &S::analysis,
                         &AnalysisDef::bin_count));
    k.push_back(make_key("analysis.i_max", "<I>",
                         "upper end of the P(I) bins (linear from 0, log from 1e-4)",
                         &S::analysis, &AnalysisDef::i_max));
    k.push_back(make_key("analysis.flow", "-", "measure the flow velocity (hopper)",
                         &S::analysis, &AnalysisDef::flow));
    k.push_back(make_key("analysis.flow_window_bottom", "d",
                         "flow velocity window: lower edge above the funnel top", &S::analysis,
                         &AnalysisDef::flow_window_bottom));
    k.push_back(make_key("analysis.flow_window_top", "d",
                         "flow velocity window: upper edge above the funnel top", &S::analysis,
                         &AnalysisDef::flow_window_top));
}

void add_output_keys(std::vector<SceneKey>& k) {
    using S = SceneDef;
    k.push_back(make_key("output.snapshot_every", "events",
                         "collisions between snapshots (movie frames, PNG frames, trajectory); a multiple of "
                         "analysis.window: snapshots are taken at window ends",
                         &S::output, &OutputDef::snapshot_every));
    k.push_back(make_key("output.movie", "-", "write movie.mp4 (H.264, one frame per snapshot)",
                         &S::output, &OutputDef::movie));
    k.push_back(make_key("output.frames", "-", "write PNG frames into frames/", &S::output,
                         &OutputDef::frames));
    k.push_back(make_key("output.frame_every", "snapshots", "frames = true: a PNG for every n-th snapshot",
                         &S::output, &OutputDef::frame_every));
    k.push_back(make_key("output.plots", "-", "write impulse.png and clusters.png", &S::output,
                         &OutputDef::plots));
    k.push_back(make_key("output.width", "px", "frame width; 0 = from the height and the scene's aspect",
                         &S::output, &OutputDef::width));
    k.push_back(make_key("output.height", "px", "frame height", &S::output, &OutputDef::height));
    k.push_back(make_key("output.fps", "1/s", "movie frame rate", &S::output, &OutputDef::fps));
    k.push_back(make_key("output.video_preset", "-",
                         "x264 preset: ultrafast (fastest, 3x the file), superfast, veryfast, faster, fast, "
                         "medium (smaller files, slower)",
                         &S::output, &OutputDef::video_preset));
    k.push_back(make_key("output.video_crf", "-", "x264 constant quality: 0 lossless .. 51 worst",
                         &S::output, &OutputDef::video_crf));
    k.push_back(make_enum_key("output.colour_by",
                              "disk colours: frequent (red) / rare (grey) as in the paper, or a "
                              "colour scale of speed or last impulse",
                              &S::output, &OutputDef::colour_by,
                              {{"class", FrameColour::Class},
                               {"speed", FrameColour::Speed},
                               {"impulse", FrameColour::Impulse}}));
    k.push_back(make_key("output.colour_max", "sqrt(g d) or <I>",
                         "top of the speed or impulse colour scale; 0 = 4 sqrt(g d) or 3 <I>",
                         &S::output, &OutputDef::colour_max));
    k.push_back(make_enum_key("output.antialias",
                              "disk and wall edges: analytic smoothing, none, or 4x multisampling",
                              &S::output, &OutputDef::antialias,
                              {{"smooth", FrameAntialias::Smooth},
                               {"none", FrameAntialias::None},
                               {"msaa4", FrameAntialias::Msaa4}}));
    k.push_back(make_key("output.trajectory", "-", "trajectory export: \"none\", \"xyz\" (extended XYZ for ASE and OVITO) or \"vtp\" (VTK PolyData series for ParaView)",
                         &S::output, &OutputDef::trajectory));
}

// The keys in the order of the scene file, README's key table and the resolved scene.
std::vector<SceneKey> build_keys() {
    std::vector<SceneKey> k;
    add_scene_keys(k);
    add_particles_keys(k);
    add_hopper_keys(k);
    add_physics_keys(k);
    add_run_keys(k);
    add_analysis_keys(k);
    add_output_keys(k);
    return k;
}

}  // namespace

const std::vector<SceneKey>& scene_keys() {
    static const std::vector<SceneKey> keys = build_keys();
    return keys;
}

const SceneKey* find_scene_key(const std::string& name) {
    for (const auto& k : scene_keys())
        if (k.name == name) return &k;
    return nullptr;
}

// Names are short, so O(n m) is fine.
std::size_t edit_distance(const std::string& a, const std::string& b) {
    std::vector<std::size_t> row(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
        std::size_t diag = row[0];
        row[0] = i;
        for (std::size_t j = 1; j <= b.size(); ++j) {
            const std::size_t up = row[j];
            row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
            diag = up;
        }
    }
    return row[b.size()];
}

std::string unknown_key_reason(const std::string& name, const std::vector<std::string>& among) {
    // A slip is up to a third of the name (at least 2): "openning", "hoper", "partcles.cont"
    // are found, while an unrelated word is not answered with a random key.
    const std::size_t limit = std::max<std::size_t>(2, name.size() / 3);
    const SceneKey* best = nullptr;
    std::size_t best_d = limit + 1;
    for (const auto& k : scene_keys()) {
        if (!among.empty() && std::find(among.begin(), among.end(), k.name) == among.end()) continue;
        std::size_t d = edit_distance(name, k.name);
        // A key given without its section (opening for hopper.opening) counts as a slip too.
        const std::string tail = k.name.substr(k.name.find('.') + 1);
        if (name.find('.') == std::string::npos) d = std::min(d, edit_distance(name, tail) + 1);
        if (d < best_d) best_d = d, best = &k;
    }
    if (best) return "unknown key; did you mean " + best->name + "?";
    if (!among.empty()) {
        std::string list;
        for (const auto& a : among) list += (list.empty() ? "" : ", ") + a;
        return "unknown key; the keys that can be set here: " + list;
    }
    return "unknown key (see `impulse run --help` for the list)";
}

std::optional<ValidationError> set_scene_key(SceneDef& scene, const std::string& name,
                                             const std::string& text) {
    const SceneKey* k = find_scene_key(name);
    if (!k) return ValidationError{quoted_part(name), unknown_key_reason(name)};
    if (auto err = k->set(scene, text)) return ValidationError{name, *err};
    return std::nullopt;
}

std::string scene_to_toml(const SceneDef& scene) {
    std::string out;
    std::string section;
    for (const auto& k : scene_keys()) {
        const auto dot = k.name.find('.');
        const std::string sec = k.name.substr(0, dot);
        if (sec != section) {
            out += (section.empty() ? "" : "\n") + std::string("[") + sec + "]\n";
            section = sec;
        }
        out += k.name.substr(dot + 1) + " = " + k.get(scene) + "    # " + k.unit + "\n";
    }
    return out;
}

}  // namespace impulse
