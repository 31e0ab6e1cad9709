#include "hopper.h"

#include <algorithm>
#include <cmath>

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

}  // namespace impulse
