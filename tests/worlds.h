// Hand-built worlds for engine tests: a closed convex polygon of walls, and an observer that
// keeps every collision record.
#pragma once
#include <vector>

#include "check.h"
#include "engine.h"

namespace impulse::test {

// Convex polygon from counter-clockwise corners; every wall gets (e, beta).
inline Geometry polygon(const std::vector<Vec2>& corners, double e, double beta) {
    Geometry g;
    g.lo = g.hi = corners.front();
    for (std::size_t k = 0; k < corners.size(); ++k) {
        const Vec2& a = corners[k];
        const Vec2& b = corners[(k + 1) % corners.size()];
        g.walls.push_back(make_wall(a, b, e, beta));
        g.lo = g.lo.cwiseMin(a);
        g.hi = g.hi.cwiseMax(a);
    }
    return g;
}

inline Geometry walled_box(double x0, double y0, double x1, double y1, double e, double beta) {
    return polygon({{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}, e, beta);
}

inline Geometry periodic_square(double L) {
    Geometry g;
    g.lo = Vec2(0, 0);
    g.hi = Vec2(L, L);
    g.periodic = true;
    return g;
}

// A scene with given gravity, restitution and regularisation; geometry comes separately.
inline SceneDef scene_with(double gravity, double restitution, Regularise reg, double tc = 1e-4) {
    SceneDef s;
    s.physics.gravity = gravity;
    s.physics.restitution = restitution;
    s.physics.regularise = reg;
    s.physics.tc = tc;
    s.analysis.window = 1000;
    return s;
}

class Recorder final : public Observer {
public:
    void on_window(const Window& w) override {
        records.insert(records.end(), w.records.begin(), w.records.end());
    }
    std::vector<CollisionRecord> records;
};

}  // namespace impulse::test
