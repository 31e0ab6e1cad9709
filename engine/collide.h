// Collision rules as pure functions (docs/physics.md §2). Smooth disks, no rotation.
#pragma once
#include <cmath>

#include "vec.h"

namespace impulse {

// Disk-disk: n is the unit normal from j to i, gn = (v_i - v_j).n < 0 the approach speed along n.
// v_i' = v_i - (1+e)/2 gn n, v_j' = v_j + (1+e)/2 gn n: momentum conserved, tangential parts kept.
// Returns the impulse magnitude I = m (1+e)/2 |gn| (equal masses m, reduced mass m/2).
inline double collide_disks(Vec2& vi, Vec2& vj, const Vec2& n, double gn, double e, double m) {
    const double q = 0.5 * (1.0 + e) * gn;
    vi -= q * n;
    vj += q * n;
    return -m * q;
}

// The TC remedy's rule for a pair (Luding & McNamara): the collision is made elastic when either
// partner collided less than t_c ago. last_i, last_j: their last collisions' times.
inline bool tc_elastic(double now, double last_i, double last_j, double tc) {
    return now - last_i < tc || now - last_j < tc;
}

// Disk-wall with normal restitution e and tangential restitution beta:
// v' = -e v_n n + beta v_t t. Returns |J| = m |v' - v|.
inline double collide_wall(Vec2& v, const Vec2& n, const Vec2& t, double e, double beta, double m) {
    const double vn = v.dot(n);
    const double vt = v.dot(t);
    v = (-e * vn) * n + (beta * vt) * t;
    return m * std::hypot((1.0 + e) * vn, (1.0 - beta) * vt);
}

}  // namespace impulse
