#include "hopper.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace impulse {

bool Geometry::contains(const Vec2& r, double R, double margin) const {
    if (periodic) return r.x() >= lo.x() && r.x() < hi.x() && r.y() >= lo.y() && r.y() < hi.y();
    for (const auto& w : walls)
        if (wall_distance(w, r) < R + margin) return false;
    return true;
}

Geometry build_hopper(const SceneDef& s) {
    const auto& h = s.hopper;
    const auto& ph = s.physics;
    const double W = h.width, w = h.opening;
    const double yf = 0.5 * (W - w) * std::tan(h.funnel_angle * M_PI / 180.0);
    const double top = yf + h.height;
    const double e = ph.wall_restitution, b = ph.wall_tangential;

    Geometry g;
    const Vec2 a(-0.5 * w, 0), c(0.5 * w, 0), d(0.5 * W, yf), f(0.5 * W, top), k(-0.5 * W, top),
        m(-0.5 * W, yf);
    g.walls.push_back(make_wall(a, c, h.sieve_restitution, 1.0, WallKind::Sieve));
    g.sieve = 0;
    g.walls.push_back(make_wall(c, d, e, b));  // right funnel
    g.walls.push_back(make_wall(d, f, e, b));  // right side
    g.walls.push_back(make_wall(f, k, e, b));  // ceiling
    g.walls.push_back(make_wall(k, m, e, b));  // left side
    g.walls.push_back(make_wall(m, a, e, b));  // left funnel
    g.lo = Vec2(-0.5 * W, 0);
    g.hi = Vec2(0.5 * W, top);
    g.funnel_top = yf;
    const double R = 0.5 * s.particles.diameter;
    g.inject_y = top - h.inject_below_ceiling;
    g.inject_x_lo = -0.5 * W + R;
    g.inject_x_hi = 0.5 * W - R;
    return g;
}

Geometry build_box(const SceneDef& s) {
    Geometry g;
    const double L = box_side(s);
    g.lo = Vec2(0, 0);
    g.hi = Vec2(L, L);
    g.periodic = true;
    return g;
}

Placement place_in_hopper(const Geometry& g, const SceneDef& s) {
    const double d = s.particles.diameter, R = 0.5 * d;
    // Square lattice at 1.1 d: no two disks touch, so the first events are clean approaches.
    const double a = 1.1 * d;
    std::vector<Vec2> sites;
    for (double y = g.lo.y() + R * 1.05; y < g.inject_y - d; y += a)
        for (double x = g.lo.x() + R * 1.05; x < g.hi.x(); x += a) {
            const Vec2 r(x, y);
            if (g.contains(r, R, 0.05 * d)) sites.push_back(r);
        }
    Placement p;
    p.room = sites.size();
    if (sites.size() >= static_cast<std::size_t>(s.particles.count))
        p.positions.assign(sites.begin(), sites.begin() + s.particles.count);
    return p;
}

namespace {

// Steepest feasible descent for a disk pressed against supports with unit normals n (pointing
// from each support to the disk): gravity itself if no support holds it back, else gravity
// projected onto one support's tangent if that keeps clear of the others, else none (at rest).
Vec2 downhill(const std::vector<Vec2>& normals) {
    const Vec2 g(0, -1);
    auto feasible = [&](const Vec2& d) {
        for (const auto& n : normals)
            if (d.dot(n) < -1e-12) return false;
        return true;
    };
    if (feasible(g)) return g;
    Vec2 best(0, 0);
    for (const auto& n : normals) {
        const Vec2 d = g - g.dot(n) * n;
        if (feasible(d) && d.squaredNorm() > best.squaredNorm()) best = d;
    }
    return best;
}

}  // namespace

Placement deposit_in_hopper(const Geometry& g, const SceneDef& s, Random& rng) {
    const double d = s.particles.diameter;
    const double gap = 1e-3 * d, reach_wall = 0.5 * d + 0.5 * gap, reach_disk = d + gap;
    const double touch = 1e-9 * d, roll_step = 0.02 * d;
    const double x_lo = g.lo.x() + reach_wall, x_hi = g.hi.x() - reach_wall;
    const double y_drop = g.inject_y - d;
    const auto n = static_cast<std::size_t>(s.particles.count);
    std::vector<Vec2> placed;
    placed.reserve(n);
    std::vector<Vec2> normals;
    std::vector<std::size_t> rolling_on;
    for (std::size_t i = 0; i < n; ++i) {
        Vec2 p(x_lo + (x_hi - x_lo) * rng.uniform(), y_drop);
        bool blocked = false;
        for (const auto& c : placed) blocked = blocked || (p - c).norm() < reach_disk;
        if (blocked) break;  // the pile has reached the drop line: no room for more
        for (int step = 0; step < 100000; ++step) {
            normals.clear();
            rolling_on.clear();
            for (std::size_t j = 0; j < placed.size(); ++j) {
                const Vec2 r = p - placed[j];
                const double dist = r.norm();
                if (dist < reach_disk + touch) {
                    normals.push_back(r / dist);
                    rolling_on.push_back(j);
                }
            }
            const std::size_t disk_contacts = normals.size();
            for (const auto& w : g.walls)
                if (wall_distance(w, p) < reach_wall + touch) normals.push_back(w.normal);
            Vec2 dir = downhill(normals);
            if (dir.norm() < 1e-9) {
                // Balanced on top of a single disk (a measure-zero start): tip it to one side.
                if (normals.size() == 1 && disk_contacts == 1 && normals[0].y() > 1 - 1e-9)
                    dir = Vec2(rng.uniform() < 0.5 ? -1.0 : 1.0, 0);
                else
                    break;  // at rest
            }
            dir.normalize();
            // Move along dir to the first new contact; rolling over a disk goes in short steps
            // along the tangent, each put back onto the circle of contact.
            double t = normals.empty() ? std::numeric_limits<double>::infinity() : roll_step;
            // (Supports already touched are not obstacles: dir keeps clear of them.)
            for (std::size_t j = 0; j < placed.size(); ++j) {
                if (std::find(rolling_on.begin(), rolling_on.end(), j) != rolling_on.end()) continue;
                const Vec2 r = p - placed[j];
                const double b = r.dot(dir);
                if (b >= 0) continue;  // moving away from this disk
                const double disc = b * b - (r.squaredNorm() - reach_disk * reach_disk);
                if (disc < 0) continue;
                t = std::min(t, std::max(0.0, -b - std::sqrt(disc)));
            }
            for (const auto& w : g.walls) {
                const double closing = w.normal.dot(dir);
                if (closing < 0 && wall_distance(w, p) >= reach_wall + touch) t = std::min(t, std::max(0.0, (reach_wall - wall_distance(w, p)) / closing));
            }
            if (!std::isfinite(t)) break;  // cannot happen in a closed hopper
            p += t * dir;
            for (std::size_t j = 0; j < disk_contacts; ++j) {
                if (std::abs(normals[j].dot(dir)) > 1e-6) continue;  // not the disk rolled over
                const Vec2 r = p - placed[rolling_on[j]];
                p = placed[rolling_on[j]] + reach_disk * r / r.norm();
            }
        }
        placed.push_back(p);
    }
    Placement pl;
    pl.room = placed.size();
    if (placed.size() >= n) pl.positions = std::move(placed);
    return pl;
}

}  // namespace impulse
