// The paper's hopper (docs/physics.md §6), built from a HopperDef. Coordinates: the opening (the
// sieve) lies on y = 0 between x = -opening/2 and +opening/2; symmetric funnel walls rise to the
// vertical section of inner width `width` at y = funnel_top; a ceiling closes it at
// y = funnel_top + height. Walls are listed counter-clockwise, so the domain is a convex polygon:
// every corner is concave seen from inside, and no disk can touch a segment end from inside
// (docs/physics.md §1: no quartic endpoint events are needed).
#pragma once
#include <optional>
#include <vector>

#include "random.h"
#include "scene.h"
#include "walls.h"

namespace impulse {

struct Geometry {
    std::vector<Wall> walls;
    Vec2 lo{0, 0}, hi{0, 0};  // bounding box of the domain
    bool periodic = false;    // box scenes: [lo, hi) wraps in both directions, no walls
    int sieve = -1;           // index of the sieve wall, -1 if none
    double funnel_top = 0;    // hopper: y where the funnel meets the vertical walls
    double inject_y = 0;      // hopper: height of the injection line
    double inject_x_lo = 0, inject_x_hi = 0;  // hopper: range of injected disk centres

    // Is a disk of radius R centred at r inside, with clearance `margin` from every wall?
    bool contains(const Vec2& r, double R, double margin = 0) const;
};

Geometry build_hopper(const SceneDef& scene);
Geometry build_box(const SceneDef& scene);

// Lattice positions, filled from the bottom up, for `count` disks in the hopper below the
// injection line; nullopt with the room there is when they do not fit.
struct Placement {
    std::vector<Vec2> positions;
    std::size_t room = 0;
};
Placement place_in_hopper(const Geometry& g, const SceneDef& scene);

// A pile deposited under gravity, disk by disk (Visscher & Bolsterli, Nature 239, 504 (1972)):
// each disk is dropped at a random x below the injection line and moves downhill, falling,
// sliding along a wall or rolling over a disk, until it rests on two supports (or on a
// horizontal wall). Surfaces keep a gap of 1e-3 d, so no two disks touch at t = 0.
Placement deposit_in_hopper(const Geometry& g, const SceneDef& scene, Random& rng);

}  // namespace impulse
