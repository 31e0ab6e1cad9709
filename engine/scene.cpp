#include "scene.h"

#include <cmath>
#include <cstdio>

#include "cells.h"

namespace impulse {

namespace {
std::optional<ValidationError> fail(const char* key, std::string reason) {
    return ValidationError{key, std::move(reason)};
}
bool finite_positive(double x) { return std::isfinite(x) && x > 0; }

// The cell grid the engine builds for this extent (one diameter a side, a margin of one diameter
// round a hopper), checked against kMaxCells before anything is allocated.
std::optional<ValidationError> check_cells(const char* key, double width, double height, double d, const char* advice) {
    const double cells = grid_cells(Vec2(0, 0), Vec2(width, height), d);
    if (cells <= kMaxCells) return std::nullopt;
    char b[200];
    std::snprintf(b, sizeof b, "the cell grid would have %.3g cells (about %.2g GB); at most 1e7 cells (%.2g GB): %s",
                  cells, cells * kBytesPerCell / 1e9, kMaxCells * kBytesPerCell / 1e9, advice);
    return fail(key, b);
}
}  // namespace

bool discard_complete(const RunDef& run, bool leaves, std::int64_t collisions, double time, std::int64_t exits,
                      std::size_t disks) {
    return collisions >= run.discard && time >= run.discard_time &&
           (!leaves || static_cast<double>(exits) >= run.discard_replacements * static_cast<double>(disks));
}

bool disks_leave(const SceneDef& s) {
    return s.scene.kind == SceneKind::Hopper && s.hopper.sieve_reflect < 1;
}

double box_side(const SceneDef& s) {
    const double d = s.particles.diameter;
    return std::sqrt(static_cast<double>(s.particles.count) * M_PI * d * d / 4.0 /
                     s.particles.packing_fraction);
}

namespace {

// Each section's own ranges, in the order validate reports them (the first failure wins).
std::optional<ValidationError> check_particles(const ParticlesDef& p) {
    if (p.count < 1) return fail("particles.count", "must be at least 1");
    if (p.count > 50000000) return fail("particles.count", "more than 5e7 disks is not supported");
    // The units are d = m = g = 1; far from them lengths, cells or energies leave what a double
    // holds (mass 1e300 made every energy infinite, diameter 1e-300 a grid of 1e300 cells).
    if (!(finite_positive(p.diameter) && p.diameter >= 1e-3 && p.diameter <= 1e3))
        return fail("particles.diameter", "must lie in [1e-3, 1e3] (the unit of length is 1)");
    if (!(finite_positive(p.mass) && p.mass >= 1e-6 && p.mass <= 1e6))
        return fail("particles.mass", "must lie in [1e-6, 1e6] (the unit of mass is 1)");
    return std::nullopt;
}

std::optional<ValidationError> check_physics(const PhysicsDef& ph) {
    if (!(ph.restitution > 0 && ph.restitution <= 1))
        return fail("physics.restitution", "must lie in (0, 1]");
    if (!(ph.wall_restitution > 0 && ph.wall_restitution <= 1))
        return fail("physics.wall_restitution", "must lie in (0, 1]");
    if (!(ph.wall_tangential >= 0 && ph.wall_tangential <= 1))
        return fail("physics.wall_tangential", "must lie in [0, 1]");
    if (!(std::isfinite(ph.gravity) && ph.gravity >= 0))
        return fail("physics.gravity", "must be zero or positive (set its direction with "
                                       "physics.gravity_direction)");
    if (ph.gravity > 1e6) return fail("physics.gravity", "must be at most 1e6 (the unit is g = 1)");
    if (!std::isfinite(ph.gravity_direction)) return fail("physics.gravity_direction", "not finite");
    if (!(std::isfinite(ph.tc) && ph.tc >= 0)) return fail("physics.tc", "must not be negative");
    if (!(std::isfinite(ph.v_cutoff) && ph.v_cutoff >= 0))
        return fail("physics.v_cutoff", "must not be negative");
    return std::nullopt;
}

std::optional<ValidationError> check_run(const RunDef& r) {
    if (r.events < 0) return fail("run.events", "must not be negative");
    if (r.discard < 0) return fail("run.discard", "must not be negative");
    if (r.discard > r.events)
        return fail("run.discard", std::to_string(r.discard) + " exceeds run.events = " +
                                       std::to_string(r.events) + " (lower run.discard)");
    if (!(std::isfinite(r.discard_time) && r.discard_time >= 0))
        return fail("run.discard_time", "must be zero or positive");
    if (!(std::isfinite(r.discard_replacements) && r.discard_replacements >= 0 && r.discard_replacements <= 1e6))
        return fail("run.discard_replacements", "must lie in [0, 1e6]");
    if (!(std::isfinite(r.initial_speed) && r.initial_speed >= 0))
        return fail("run.initial_speed", "must not be negative");
    return std::nullopt;
}

std::optional<ValidationError> check_analysis(const AnalysisDef& a) {
    if (!finite_positive(a.frequent_factor))
        return fail("analysis.frequent_factor", "must be positive");
    if (a.window < 1) return fail("analysis.window", "must be at least 1 collision");
    // A window's records are held in memory (40 bytes each): 1e12 was a bare std::bad_alloc.
    if (a.window > 10000000)
        return fail("analysis.window", "must be at most 1e7 collisions (a window's records, 40 bytes each, are held in memory)");
    if (!(a.i_min > 0 && a.i_min < 1)) return fail("analysis.i_min", "must lie in (0, 1)");
    if (!(a.contact_distance >= 1.0 && a.contact_distance <= 3.0))
        return fail("analysis.contact_distance", "must lie in [1, 3] diameters");
    if (a.bin_count < 1 || a.bin_count > 1000000)
        return fail("analysis.bin_count", "must lie in [1, 1e6]");
    if (!(a.i_max > (a.bins == BinScale::Log ? 1e-4 : 0.0)) || !std::isfinite(a.i_max))
        return fail("analysis.i_max", "must be positive (above 1e-4 for log bins)");
    if (!(a.flow_window_top > a.flow_window_bottom))
        return fail("analysis.flow_window_top", "must lie above analysis.flow_window_bottom");
    return std::nullopt;
}

std::optional<ValidationError> check_output(const OutputDef& o, const AnalysisDef& a) {
    if (o.snapshot_every < 1) return fail("output.snapshot_every", "must be at least 1");
    // The observers see whole analysis windows, so a snapshot can only be taken at a window's end:
    // any other interval would silently become the next multiple of the window (250 gave one
    // frame per 1000 collisions). Refused, where something consumes snapshots, rather than bent.
    if ((o.movie || o.frames || o.trajectory != "none") && o.snapshot_every % a.window != 0)
        return fail("output.snapshot_every", "must be a multiple of analysis.window (" +
                                                 std::to_string(a.window) +
                                                 " collisions): snapshots are taken at window ends");
    if (o.width != 0 && (o.width < 16 || o.width > 8192))
        return fail("output.width", "must be 0 (from the aspect) or lie in [16, 8192]");
    if (o.height < 16 || o.height > 8192) return fail("output.height", "must lie in [16, 8192]");
    if (o.frame_every < 1) return fail("output.frame_every", "must be at least 1");
    {
        static const char* presets[] = {"ultrafast", "superfast", "veryfast", "faster", "fast", "medium"};
        bool known = false;
        for (const char* name : presets) known |= o.video_preset == name;
        if (!known)
            return fail("output.video_preset",
                        "expected ultrafast, superfast, veryfast, faster, fast or medium");
    }
    if (o.video_crf < 0 || o.video_crf > 51) return fail("output.video_crf", "must lie in [0, 51]");
    if (!(std::isfinite(o.colour_max) && o.colour_max >= 0))
        return fail("output.colour_max", "must be 0 (automatic) or positive");
    if (o.fps < 1 || o.fps > 1000) return fail("output.fps", "must lie in [1, 1000]");
    if (o.trajectory != "none" && o.trajectory != "xyz" && o.trajectory != "vtp")
        return fail("output.trajectory", "expected \"none\", \"xyz\" or \"vtp\"");
    return std::nullopt;
}

// A periodic box: its density, temperature and size.
std::optional<ValidationError> check_box(const SceneDef& s) {
    const auto& p = s.particles;
    if (!(p.packing_fraction > 0 && p.packing_fraction <= 0.65))
        return fail("particles.packing_fraction",
                    "must lie in (0, 0.65]: denser fluids crystallise (hexatic at 0.70)");
    if (!(std::isfinite(p.temperature) && p.temperature > 0 && p.temperature <= 1e6))
        return fail("particles.temperature", "must lie in (0, 1e6]");
    if (p.count < 2) return fail("particles.count", "a box needs at least 2 disks");
    const double L = box_side(s);
    if (auto err = check_cells("particles.packing_fraction", L, L, p.diameter,
                               "fewer or denser disks (a larger particles.packing_fraction)"))
        return err;
    // Under gravity the disks of a periodic box fall through its floor and speed up for ever:
    // no steady state, and a dissipative box's energy grows until the watchdog stops it. A
    // vanishing g (benchmarks of the gravity loop) is let through.
    if (s.physics.gravity > 1e-6)
        return fail("physics.gravity", "must be 0 (at most 1e-6) in a periodic box (scene.kind = \"box\"): there the "
                                       "disks would fall through the floor and speed up for ever");
    if (L < 3.0 * p.diameter)
        return fail("particles.count",
                    "box side " + std::to_string(L) +
                        " d is under 3 d: too few disks for a periodic box");
    // The initial square lattice needs spacing >= d (plus a margin).
    const double n = std::ceil(std::sqrt(static_cast<double>(p.count)));
    if (L / n < p.diameter * (1.0 + 1e-6))
        return fail("particles.packing_fraction",
                    "too dense to place the disks on a square lattice without overlap");
    return std::nullopt;
}

// A hopper: its geometry (and the cell grid it needs), sieve, injection line and flow band.
std::optional<ValidationError> check_hopper(const SceneDef& s) {
    const auto& p = s.particles;
    const auto& h = s.hopper;
    const auto& a = s.analysis;
    const double d = p.diameter;
    if (!finite_positive(h.width)) return fail("hopper.width", "must be positive");
    if (h.width < 3 * d) return fail("hopper.width", "must be at least 3 disk diameters");
    if (h.width > 1e4 * d) return fail("hopper.width", "must be at most 1e4 disk diameters");
    if (!finite_positive(h.height)) return fail("hopper.height", "must be positive");
    if (h.height > 1e5 * d) return fail("hopper.height", "must be at most 1e5 disk diameters");
    if (!(h.funnel_angle > 0 && h.funnel_angle < 90))
        return fail("hopper.funnel_angle", "must lie strictly between 0 and 90 degrees");
    if (!finite_positive(h.opening)) return fail("hopper.opening", "must be positive");
    if (h.opening > h.width)
        return fail("hopper.opening", "is wider than the hopper (hopper.width)");
    if (h.opening < d) return fail("hopper.opening", "is narrower than one disk diameter");
    {
        // The extent as build_hopper makes it, with the engine's margin of one diameter.
        const double funnel = 0.5 * (h.width - h.opening) * std::tan(h.funnel_angle * M_PI / 180.0);
        const char* key = h.width > funnel + h.height ? "hopper.width"
                          : funnel > h.height         ? "hopper.funnel_angle"
                                                      : "hopper.height";
        if (auto err = check_cells(key, h.width + 2 * d, funnel + h.height + 2 * d, d,
                                   "a smaller hopper (hopper.width, hopper.height, a flatter hopper.funnel_angle)"))
            return err;
    }
    if (!(h.sieve_reflect >= 0 && h.sieve_reflect <= 1))
        return fail("hopper.sieve_reflect", "is a probability: must lie in [0, 1]");
    if (!(h.sieve_restitution > 0 && h.sieve_restitution <= 1))
        return fail("hopper.sieve_restitution", "must lie in (0, 1]");
    if (!(h.inject_below_ceiling >= 0.5 * d * (1 + 1e-9)) || !std::isfinite(h.inject_below_ceiling))
        return fail("hopper.inject_below_ceiling", "must be at least one disk radius");
    if (h.inject_below_ceiling > h.height)
        return fail("hopper.inject_below_ceiling", "puts the injection line below the funnel");
    if (a.flow_window_top > h.height)
        return fail("analysis.flow_window_top", "lies above the vertical section");
    return std::nullopt;
}

}  // namespace

std::optional<ValidationError> validate(const SceneDef& s) {
    if (auto e = check_particles(s.particles)) return e;
    if (auto e = check_physics(s.physics)) return e;
    if (auto e = check_run(s.run)) return e;
    if (auto e = check_analysis(s.analysis)) return e;
    if (auto e = check_output(s.output, s.analysis)) return e;
    return s.scene.kind == SceneKind::Box ? check_box(s) : check_hopper(s);
}

bool dissipative(const SceneDef& s) {
    const auto& ph = s.physics;
    if (ph.restitution < 1) return true;
    if (s.scene.kind == SceneKind::Box) return false;
    return ph.wall_restitution < 1 || ph.wall_tangential < 1 || s.hopper.sieve_restitution < 1;
}

std::vector<std::string> effects(const SceneDef& s) {
    std::vector<std::string> e;
    const auto& ph = s.physics;
    if (ph.gravity > 0) e.push_back("gravity");
    if (ph.restitution < 1) e.push_back("inelastic_collisions");
    if (s.scene.kind == SceneKind::Box) {
        e.push_back("periodic_box");
    } else {
        e.push_back("walls");
        if (ph.wall_restitution < 1) e.push_back("wall_normal_dissipation");
        if (ph.wall_tangential < 1) e.push_back("wall_tangential_friction");
        e.push_back("sieve");
        if (s.hopper.sieve_reflect > 0 && s.hopper.sieve_reflect < 1) e.push_back("sieve_random");
        if (s.hopper.sieve_reflect < 1) e.push_back("reinjection");
    }
    // Regularisation is an effect only where something dissipates: an elastic scene runs the
    // unregularised loop whatever physics.regularise says (engine.cpp picks the same way).
    if (dissipative(s)) {
        switch (ph.regularise) {
            case Regularise::TC: e.push_back("regularise_tc"); break;
            case Regularise::Cutoff: e.push_back("regularise_cutoff"); break;
            case Regularise::None: break;
        }
    }
    return e;
}

}  // namespace impulse
