#include "walls.h"

#include <algorithm>

namespace impulse {

Wall make_wall(const Vec2& p0, const Vec2& p1, double restitution, double tangential,
               WallKind kind) {
    Wall w;
    w.p0 = p0;
    w.p1 = p1;
    const Vec2 d = p1 - p0;
    w.length = d.norm();
    w.tangent = d / w.length;
    w.normal = Vec2(-w.tangent.y(), w.tangent.x());  // left of p0 -> p1
    w.restitution = restitution;
    w.tangential = tangential;
    w.kind = kind;
    return w;
}

double segment_distance(const Wall& w, const Vec2& r) {
    const double s = std::clamp(w.tangent.dot(r - w.p0), 0.0, w.length);
    return (r - (w.p0 + s * w.tangent)).norm();
}

}  // namespace impulse
