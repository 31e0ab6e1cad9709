// Walls: oriented line segments P0 -> P1 with a unit normal pointing into the domain. A disk of
// radius R touches a wall when n.(r - P0) = R with its contact point on the segment.
#pragma once
#include <cstdint>
#include <vector>

#include "vec.h"

namespace impulse {

enum class WallKind : std::uint8_t { Solid, Sieve };

struct Wall {
    Vec2 p0, p1;
    Vec2 tangent;  // (p1 - p0) / length
    Vec2 normal;   // unit, into the domain
    double length = 0;
    double restitution = 1;  // normal, e_w
    double tangential = 1;   // tangential, beta_w
    WallKind kind = WallKind::Solid;
};

// A wall from p0 to p1 whose inside lies to the left of the direction p0 -> p1.
Wall make_wall(const Vec2& p0, const Vec2& p1, double restitution, double tangential,
               WallKind kind = WallKind::Solid);

// Signed distance of a point from the wall's line, positive inside.
inline double wall_distance(const Wall& w, const Vec2& r) { return w.normal.dot(r - w.p0); }

// Distance from point r to the segment (not the line).
double segment_distance(const Wall& w, const Vec2& r);

}  // namespace impulse
