#include "engine.h"

#include <cmath>
#include <cstring>

#include "engine_loop.h"

namespace impulse {

namespace {

// Gravity from magnitude and direction, exact on the axes: a vertical wall must see n.g == 0
// exactly, not 6e-17 (cos(-90 deg) in floating point), or its contact times pick up a spurious
// quadratic term.
Vec2 gravity_vector(double magnitude, double degrees) {
    double r = std::fmod(degrees, 360.0);
    if (r < 0) r += 360.0;
    if (r == 0) return Vec2(magnitude, 0);
    if (r == 90) return Vec2(0, magnitude);
    if (r == 180) return Vec2(-magnitude, 0);
    if (r == 270) return Vec2(0, -magnitude);
    const double a = degrees * M_PI / 180.0;
    return magnitude * Vec2(std::cos(a), std::sin(a));
}

EngineParams make_params(const SceneDef& s) {
    EngineParams p;
    p.sigma = s.particles.diameter;
    p.sigma2 = p.sigma * p.sigma;
    p.radius = 0.5 * p.sigma;
    p.mass = s.particles.mass;
    p.restitution = s.physics.restitution;
    p.sieve_reflect = s.hopper.sieve_reflect;
    p.tc = s.physics.tc;
    p.v_cutoff = s.physics.v_cutoff;
    p.gravity = gravity_vector(s.physics.gravity, s.physics.gravity_direction);
    p.regularise = s.physics.regularise;  // reset to None in init() if nothing dissipates
    p.inject_velocity = s.hopper.inject_velocity;
    p.window = s.analysis.window;
    return p;
}

// Initial velocities: Gaussian components from the seed, total momentum removed, then scaled so
// that sum m v^2 / 2 = n_dof / 2 * T (box) or the rms speed is `rms` (hopper).
std::vector<Vec2> random_velocities(std::size_t n, Random& rng, double mean_square) {
    std::vector<Vec2> v(n);
    Vec2 mean(0, 0);
    for (auto& x : v) {
        x = Vec2(rng.normal(), rng.normal());
        mean += x;
    }
    mean /= static_cast<double>(n);
    double sq = 0;
    for (auto& x : v) {
        if (n > 1) x -= mean;
        sq += x.squaredNorm();
    }
    const double scale = sq > 0 ? std::sqrt(mean_square * static_cast<double>(n) / sq) : 0.0;
    for (auto& x : v) x *= scale;
    return v;
}

}  // namespace

Engine::Engine(const SceneDef& scene) : scene_(scene), p_(make_params(scene)), rng_(scene.run.seed) {
    std::vector<Vec2> pos, vel;
    const auto n = static_cast<std::size_t>(scene.particles.count);
    if (scene.scene.kind == SceneKind::Box) {
        geometry_ = build_box(scene);
        const double L = geometry_.hi.x();
        const int side = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(n))));
        const double a = L / side;
        for (std::size_t k = 0; k < n; ++k)
            pos.emplace_back((static_cast<double>(k % side) + 0.5) * a,
                             (static_cast<double>(k / side) + 0.5) * a);
        // T = sum m v^2 / 2 / (N - 1)  =>  <v^2> = 2 (N - 1) T / (N m).
        const double T = scene.particles.temperature;
        vel = random_velocities(n, rng_, 2.0 * (static_cast<double>(n) - 1) * T /
                                             (static_cast<double>(n) * p_.mass));
    } else {
        geometry_ = build_hopper(scene);
        Placement pl = scene.run.start == StartState::Pile ? deposit_in_hopper(geometry_, scene, rng_)
                                                            : place_in_hopper(geometry_, scene);
        if (pl.positions.empty())
            throw ValidationFailure(
                {"particles.count", std::to_string(n) + " disks do not fit below the injection "
                                    "line of this hopper (room for " + std::to_string(pl.room) +
                                    "); make it taller or wider"});
        pos = std::move(pl.positions);
        const double v0 = scene.run.initial_speed;
        vel = random_velocities(n, rng_, v0 * v0);
    }
    init(pos, vel);
}

Engine::Engine(const SceneDef& scene, Geometry geometry, const std::vector<Vec2>& positions,
               const std::vector<Vec2>& velocities)
    : scene_(scene), geometry_(std::move(geometry)), p_(make_params(scene)), rng_(scene.run.seed) {
    IMPULSE_CHECK_OP(positions.size(), ==, velocities.size());
    init(positions, velocities);
}

void Engine::init(const std::vector<Vec2>& pos, const std::vector<Vec2>& vel) {
    effects_ = impulse::effects(scene_);
    if (geometry_.walls.empty()) {
        // Hand-built geometries without walls: no wall effects even for a hopper-kind scene.
        std::erase_if(effects_, [](const std::string& e) {
            return e == "walls" || e.rfind("wall_", 0) == 0 || e.rfind("sieve", 0) == 0 ||
                   e == "reinjection";
        });
    }
    if (geometry_.sieve < 0)
        std::erase_if(effects_, [](const std::string& e) {
            return e.rfind("sieve", 0) == 0 || e == "reinjection";
        });
    if (p_.gravity.squaredNorm() == 0) std::erase(effects_, std::string("gravity"));

    // Regularisation only where something dissipates: an elastic world runs the plain loop.
    bool lossy = p_.restitution < 1;
    for (const auto& w : geometry_.walls) lossy = lossy || w.restitution < 1 || w.tangential < 1;
    if (!lossy) p_.regularise = Regularise::None;

    const std::size_t n = pos.size();
    double v2 = 0;
    for (const auto& v : vel) v2 += v.squaredNorm();
    const double v_scale = std::max(std::sqrt(p_.gravity.norm() * p_.sigma),
                                    n > 0 ? std::sqrt(v2 / static_cast<double>(n)) : 0.0);
    p_.stall_span = v_scale > 0 ? 1e-10 * p_.sigma / v_scale : 0.0;
    stall_ring_.assign(static_cast<std::size_t>(p_.stall_block), -kInf);
    disk_.resize(n);
    pending_.assign(n, PendingEvent{});
    t_last_.assign(p_.regularise == Regularise::TC ? n : 0, -kInf);
    queue_.reset(n);
    Vec2 lo = geometry_.lo, hi = geometry_.hi;
    if (!geometry_.periodic) {  // a margin of one diameter: roundoff never leaves the grid
        lo -= Vec2(p_.sigma, p_.sigma);
        hi += Vec2(p_.sigma, p_.sigma);
    }
    grid_lo_ = lo;
    grid_hi_ = hi;
    cells_ = CellGrid(lo, hi, p_.sigma, geometry_.periodic, n);
    cells_.assign_walls(geometry_.walls, p_.radius);
    for (std::size_t i = 0; i < n; ++i) {
        disk_[i].r = pos[i];
        disk_[i].v = vel[i];
        disk_[i].t = 0;
        disk_[i].cell = cells_.locate(pos[i]);
        cells_.insert(static_cast<int>(i), disk_[i].cell);
    }
    // At least one: a scene built by hand with window 0 flushes after every collision.
    records_room_ = static_cast<std::size_t>(std::max<std::int64_t>(1, p_.window));
    records_ = std::make_unique_for_overwrite<CollisionRecord[]>(records_room_);
    with_loop(false, [](auto& loop) { loop.predict_all(); });
}

// Picks the loop instantiation for this scene's effects and hands it to `f`. Everything is
// decided here, once per call, never inside the loop.
template <class F>
void Engine::with_loop(bool record, F&& f) {
    const bool gravity = p_.gravity.squaredNorm() > 0;
    const bool periodic = geometry_.periodic;
    auto go = [&](auto config) {
        EventLoop<decltype(config)> loop(*this);
        f(loop);
    };
    auto with_record = [&](auto g, auto p, auto r) {
        if (record) go(LoopConfig<decltype(g)::value, decltype(p)::value, decltype(r)::value, true>{});
        else go(LoopConfig<decltype(g)::value, decltype(p)::value, decltype(r)::value, false>{});
    };
    auto with_reg = [&](auto g, auto p) {
        switch (p_.regularise) {
            case Regularise::TC:
                with_record(g, p, std::integral_constant<Regularise, Regularise::TC>{});
                break;
            case Regularise::Cutoff:
                with_record(g, p, std::integral_constant<Regularise, Regularise::Cutoff>{});
                break;
            case Regularise::None:
                with_record(g, p, std::integral_constant<Regularise, Regularise::None>{});
                break;
        }
    };
    auto with_periodic = [&](auto g) {
        if (periodic) with_reg(g, std::true_type{});
        else with_reg(g, std::false_type{});
    };
    if (gravity) with_periodic(std::true_type{});
    else with_periodic(std::false_type{});
}

void Engine::run(std::int64_t collisions, const std::vector<Observer*>& observers) {
    if (collisions <= 0) return;
    with_loop(!observers.empty(), [&](auto& loop) { loop.run(collisions, observers); });
}

Vec2 Engine::position(std::size_t i) const {
    const DiskState& d = disk_[i];
    if (d.cell < 0) return d.r;
    return flight_position(d.r, d.v, p_.gravity, now_ - d.t);
}

Vec2 Engine::velocity(std::size_t i) const {
    const DiskState& d = disk_[i];
    if (d.cell < 0) return d.v;
    return flight_velocity(d.v, p_.gravity, now_ - d.t);
}

double Engine::kinetic_energy() const {
    double ke = 0;
    for (std::size_t i = 0; i < size(); ++i) ke += 0.5 * p_.mass * velocity(i).squaredNorm();
    return ke;
}

double Engine::potential_energy() const {
    double pe = 0;
    for (std::size_t i = 0; i < size(); ++i) pe -= p_.mass * p_.gravity.dot(position(i));
    return pe;
}

Vec2 Engine::momentum() const {
    Vec2 p(0, 0);
    for (std::size_t i = 0; i < size(); ++i) p += p_.mass * velocity(i);
    return p;
}

double Engine::temperature() const {
    const std::size_t n = size();
    if (n < 2) return 0;
    const Vec2 mean = momentum() / (p_.mass * static_cast<double>(n));
    double sum = 0;
    for (std::size_t i = 0; i < n; ++i) sum += (velocity(i) - mean).squaredNorm();
    return 0.5 * p_.mass * sum / static_cast<double>(n - 1);
}

double Engine::measure_overlap() const {
    double worst = 0;
    const Vec2 L = cells_.extent();
    for (std::size_t i = 0; i < size(); ++i) {
        if (parked(i)) continue;
        const Vec2 ri = position(i);
        const int c = disk_[i].cell, cx = cells_.cx(c), cy = cells_.cy(c);
        for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
                int x = cx + dx, y = cy + dy;
                if (geometry_.periodic) {
                    x = (x + cells_.nx()) % cells_.nx();
                    y = (y + cells_.ny()) % cells_.ny();
                } else if (x < 0 || y < 0 || x >= cells_.nx() || y >= cells_.ny()) {
                    continue;
                }
                for (int j = cells_.head(cells_.index(x, y)); j >= 0; j = cells_.next(j)) {
                    if (static_cast<std::size_t>(j) <= i) continue;
                    Vec2 dr = ri - position(static_cast<std::size_t>(j));
                    if (geometry_.periodic) {
                        dr.x() -= L.x() * std::nearbyint(dr.x() / L.x());
                        dr.y() -= L.y() * std::nearbyint(dr.y() / L.y());
                    }
                    worst = std::max(worst, p_.sigma - dr.norm());
                }
            }
        for (const auto& w : geometry_.walls)
            if (segment_distance(w, ri) < p_.sigma)
                worst = std::max(worst, p_.radius - wall_distance(w, ri));
    }
    return worst;
}

bool Engine::all_inside(double tol) const {
    for (std::size_t i = 0; i < size(); ++i) {
        if (parked(i)) continue;
        const Vec2 r = position(i);
        if (!std::isfinite(r.x()) || !std::isfinite(r.y())) return false;
        if (geometry_.periodic) {
            if (r.x() < -tol || r.y() < -tol || r.x() > geometry_.hi.x() + tol ||
                r.y() > geometry_.hi.y() + tol)
                return false;
        } else if (!geometry_.contains(r, p_.radius, -tol)) {
            return false;
        }
    }
    return true;
}

std::uint64_t Engine::state_hash() const {
    std::uint64_t h = 1469598103934665603ULL;
    auto mix = [&h](double x) {
        unsigned char b[sizeof x];
        std::memcpy(b, &x, sizeof x);
        for (unsigned char c : b) h = (h ^ c) * 1099511628211ULL;
    };
    for (std::size_t i = 0; i < size(); ++i) {
        const Vec2 r = position(i), v = velocity(i);
        mix(r.x());
        mix(r.y());
        mix(v.x());
        mix(v.y());
    }
    mix(time());
    return h;
}

Snapshot Engine::snapshot(std::int64_t event) const {
    Snapshot s;
    s.t = time();
    s.event = event;
    s.radius = p_.radius;
    s.positions.resize(size());
    s.velocities.resize(size());
    s.classes.assign(size(), DiskClass::Rare);
    for (std::size_t i = 0; i < size(); ++i) {
        s.positions[i] = position(i);
        s.velocities[i] = velocity(i);
        if (parked(i)) s.classes[i] = DiskClass::Parked;
    }
    return s;
}

}  // namespace impulse

namespace impulse {

// Version 1 layout: counts, clocks, stall detector, then per-disk state, TC clocks, pending
// events, queue leaves, cell lists, random state. The scene itself travels beside it (the caller
// stores scene_to_toml), and geometry, parameters and wall lists are rebuilt from it.
void Engine::save(CheckpointWriter& out) const {
    out.section("engine.v1");
    out.pod(static_cast<std::uint64_t>(disk_.size()));
    out.pod(counts_);
    out.pod(now_);
    out.pod(t_offset_);
    out.pod(max_overlap_);
    out.pod(collisions_done_);
    out.pod(stall_run_events_);
    out.pod(p_.stall_span);
    out.pod(static_cast<std::int32_t>(p_.regularise));
    out.vec(stall_ring_);
    for (const DiskState& d : disk_) {
        const double x[5] = {d.r.x(), d.r.y(), d.v.x(), d.v.y(), d.t};
        out.pod(x);
        out.pod(d.count);
        out.pod(d.cell);
    }
    out.vec(t_last_);
    out.vec(pending_);
    out.vec(queue_.leaf_times());
    // The grid's extent: a hopper steered to another opening keeps its grid, while the same scene
    // rebuilt from its TOML may round the new extent differently (one ulp moves the cell sides).
    const double grid[4] = {grid_lo_.x(), grid_lo_.y(), grid_hi_.x(), grid_hi_.y()};
    out.pod(grid);
    cells_.serialize_lists(out);
    std::uint64_t rng[4];
    rng_.get_state(rng);
    out.pod(rng);
    if (records_used_ != 0) throw CheckpointError("checkpoint in the middle of a window");
}

void Engine::load(CheckpointReader& in) {
    in.section("engine.v1");
    std::uint64_t n = 0;
    in.pod(n);
    if (n != disk_.size())
        throw CheckpointError("checkpoint holds " + std::to_string(n) + " disks, the scene " +
                              std::to_string(disk_.size()));
    in.pod(counts_);
    in.pod(now_);
    in.pod(t_offset_);
    in.pod(max_overlap_);
    in.pod(collisions_done_);
    in.pod(stall_run_events_);
    in.pod(p_.stall_span);
    std::int32_t reg = 0;
    in.pod(reg);
    if (reg != static_cast<std::int32_t>(p_.regularise)) throw CheckpointError("checkpoint: regularisation differs");
    in.vec(stall_ring_);
    for (DiskState& d : disk_) {
        double x[5];
        in.pod(x);
        d.r = Vec2(x[0], x[1]);
        d.v = Vec2(x[2], x[3]);
        d.t = x[4];
        in.pod(d.count);
        in.pod(d.cell);
    }
    in.vec(t_last_);
    in.vec(pending_);
    std::vector<double> leaves;
    in.vec(leaves);
    if (pending_.size() != disk_.size() || (!t_last_.empty() && t_last_.size() != disk_.size()) ||
        stall_ring_.size() != static_cast<std::size_t>(p_.stall_block) || leaves.size() < disk_.size())
        throw CheckpointError("checkpoint: state arrays of the wrong size");
    queue_.set_leaf_times(leaves);
    double grid[4];
    in.pod(grid);
    const Vec2 glo(grid[0], grid[1]), ghi(grid[2], grid[3]);
    // A grid moved by roundoff or a steered opening, never one of another size: its cells are
    // bounded before anything is allocated.
    if (!((glo - grid_lo_).cwiseAbs().maxCoeff() <= p_.sigma && (ghi - grid_hi_).cwiseAbs().maxCoeff() <= p_.sigma) ||
        !(grid_cells(glo, ghi, p_.sigma) <= kMaxCells) || (geometry_.periodic && !(ghi.x() - glo.x() >= 3 * p_.sigma && ghi.y() - glo.y() >= 3 * p_.sigma)))
        throw CheckpointError("checkpoint: its cell grid is not this scene's");
    if (glo != grid_lo_ || ghi != grid_hi_) {
        grid_lo_ = glo;
        grid_hi_ = ghi;
        cells_ = CellGrid(glo, ghi, p_.sigma, geometry_.periodic, disk_.size());
        cells_.assign_walls(geometry_.walls, p_.radius);
    }
    cells_.serialize_lists(in);
    if (!cells_.lists_fit(disk_.size())) throw CheckpointError("checkpoint: cell lists do not fit the grid");
    for (std::size_t i = 0; i < disk_.size(); ++i) {
        const DiskState& d = disk_[i];
        // A disk that left through the sieve and waits for room on the injection line is in no
        // cell (cell -1) with an injection pending; only a hopper has such disks.
        if (d.cell == -1 && !geometry_.periodic && pending_[i].kind == EventKind::Inject) continue;
        if (d.cell < 0 || d.cell >= cells_.nx() * cells_.ny()) throw CheckpointError("checkpoint: a disk in a cell outside the grid");
    }
    std::uint64_t rng[4];
    in.pod(rng);
    rng_.set_state(rng);
    records_used_ = 0;
}

}  // namespace impulse

namespace impulse {

std::string Engine::steer(const std::string& key, double value) {
    SceneDef s = scene_;
    const bool hopper = s.scene.kind == SceneKind::Hopper;
    if (key == "hopper.opening" && hopper) {
        // Keep the ceiling (and so the injection line and the cell grid) in place.
        const double top = geometry_.hi.y();
        s.hopper.opening = value;
        s.hopper.height = top - 0.5 * (s.hopper.width - value) * std::tan(s.hopper.funnel_angle * M_PI / 180.0);
    } else if (key == "hopper.sieve_reflect" && hopper) {
        s.hopper.sieve_reflect = value;
    } else if (key == "physics.restitution") {
        s.physics.restitution = value;
    } else if (key == "physics.gravity") {
        s.physics.gravity = value;
    } else if (key == "physics.wall_tangential" && hopper) {
        s.physics.wall_tangential = value;
    } else {
        return key + ": cannot be changed while running (hopper.opening, hopper.sieve_reflect, "
                     "physics.restitution, physics.gravity, physics.wall_tangential can)";
    }
    s.run.discard = 0;  // a running system has no discard left to check against run.events
    if (auto err = validate(s)) return err->message();
    Geometry g = geometry_;
    if (hopper && (key == "hopper.opening" || key == "physics.wall_tangential")) {
        g = build_hopper(s);
        if (g.hi.y() > geometry_.hi.y() + 1e-9 || g.lo.x() < geometry_.lo.x() - 1e-9)
            return key + ": the hopper would outgrow its cell grid";
        int outside = 0;
        for (std::size_t i = 0; i < disk_.size(); ++i)
            if (disk_[i].cell >= 0 && !g.contains(position(i), p_.radius)) ++outside;
        if (outside > 0)
            return key + " = " + std::to_string(value) + ": " + std::to_string(outside) +
                   " disks would be outside the new walls; narrow it in smaller steps or let them drain";
    }
    // Every disk to the current time: flights are re-predicted under the new parameters.
    for (std::size_t i = 0; i < disk_.size(); ++i) {
        DiskState& d = disk_[i];
        if (d.cell < 0) continue;
        d.r = position(i);
        d.v = velocity(i);
        d.t = now_;
        ++d.count;  // events predicted with the old parameters are stale
    }
    scene_.hopper = s.hopper;
    scene_.physics = s.physics;
    p_.restitution = s.physics.restitution;
    p_.sieve_reflect = s.hopper.sieve_reflect;
    p_.gravity = gravity_vector(s.physics.gravity, s.physics.gravity_direction);
    geometry_ = g;
    cells_.assign_walls(geometry_.walls, p_.radius);
    // Regularisation follows whether anything dissipates now.
    bool lossy = p_.restitution < 1;
    for (const auto& w : geometry_.walls) lossy = lossy || w.restitution < 1 || w.tangential < 1;
    p_.regularise = lossy ? s.physics.regularise : Regularise::None;
    if (p_.regularise == Regularise::TC && t_last_.size() != disk_.size()) t_last_.assign(disk_.size(), -kInf);
    effects_ = impulse::effects(scene_);
    with_loop(false, [](auto& loop) { loop.predict_all(); });
    return {};
}

bool Engine::inject_test_fault(TestFault fault) {
    for (std::size_t i = 0; i < disk_.size(); ++i) {  // every disk to now, as steer() does
        DiskState& d = disk_[i];
        if (d.cell < 0) continue;
        d.r = position(i);
        d.v = velocity(i);
        d.t = now_;
        ++d.count;
    }
    auto move = [&](std::size_t i, const Vec2& r, const Vec2& v) {
        DiskState& d = disk_[i];
        const int cell = cells_.locate(r);
        cells_.remove(static_cast<int>(i), d.cell);
        cells_.insert(static_cast<int>(i), cell);
        d.cell = cell;
        d.r = r;
        d.v = v;
    };
    switch (fault) {
    case TestFault::Overlap: {
        std::size_t a = 0, b = 0;
        double best = kInf;
        for (std::size_t i = 0; i < disk_.size(); ++i)
            for (std::size_t j = i + 1; j < disk_.size(); ++j) {
                if (disk_[i].cell < 0 || disk_[j].cell < 0) continue;
                const double d2 = (disk_[i].r - disk_[j].r).squaredNorm();
                if (d2 < best) best = d2, a = i, b = j;
            }
        if (!(best < kInf)) return false;
        const Vec2 u = (disk_[a].r - disk_[b].r).normalized();
        move(a, disk_[b].r + 0.99 * p_.sigma * u, disk_[b].v - u);
        break;
    }
    case TestFault::Outside: {
        const Vec2 corner = geometry_.lo + Vec2(p_.radius, p_.radius) * 1.2;
        // The hopper's bounding box has corners beside the funnel, outside its walls.
        if (scene_.scene.kind != SceneKind::Hopper || geometry_.periodic) return false;
        std::size_t i = 0;
        while (i < disk_.size() && disk_[i].cell < 0) ++i;
        if (i == disk_.size()) return false;
        move(i, corner, Vec2(-1, -1));
        break;
    }
    case TestFault::NonFinite: p_.mass = std::nan(""); break;
    case TestFault::EnergyRise:
        for (auto& d : disk_) d.v *= 1.01;
        break;
    }
    with_loop(false, [](auto& loop) { loop.predict_all(); });
    return true;
}

}  // namespace impulse
