#include "cells.h"

#include <algorithm>
#include <cmath>

#include "check.h"

namespace impulse {

double grid_cells(const Vec2& lo, const Vec2& hi, double min_side) {
    const Vec2 size = hi - lo;
    const double nx = std::max(1.0, std::floor(size.x() / min_side)), ny = std::max(1.0, std::floor(size.y() / min_side));
    if (!std::isfinite(nx) || !std::isfinite(ny)) return INFINITY;
    return nx * ny;
}

CellGrid::CellGrid(const Vec2& lo, const Vec2& hi, double min_side, bool periodic,
                   std::size_t particles)
    : periodic_(periodic) {
    const Vec2 size = hi - lo;
    IMPULSE_CHECK_OP(grid_cells(lo, hi, min_side), <=, kMaxCells);
    nx_ = std::max(1, static_cast<int>(std::floor(size.x() / min_side)));
    ny_ = std::max(1, static_cast<int>(std::floor(size.y() / min_side)));
    if (periodic) {
        IMPULSE_CHECK_OP(nx_, >=, 3);
        IMPULSE_CHECK_OP(ny_, >=, 3);
    }
    origin_ = lo;
    side_ = Vec2(size.x() / nx_, size.y() / ny_);
    head_.assign(static_cast<std::size_t>(nx_) * ny_, -1);
    next_.assign(particles, -1);
    prev_.assign(particles, -1);
    wall_off_.assign(head_.size() + 1, 0);
}

int CellGrid::locate(const Vec2& r) const {
    const Vec2 u = r - origin_;
    const int x = std::clamp(static_cast<int>(std::floor(u.x() / side_.x())), 0, nx_ - 1);
    const int y = std::clamp(static_cast<int>(std::floor(u.y() / side_.y())), 0, ny_ - 1);
    return index(x, y);
}

void CellGrid::insert(int p, int cell) {
    prev_[p] = -1;
    next_[p] = head_[cell];
    if (head_[cell] >= 0) prev_[head_[cell]] = p;
    head_[cell] = p;
}

void CellGrid::remove(int p, int cell) {
    if (prev_[p] >= 0) next_[prev_[p]] = next_[p];
    else head_[cell] = next_[p];
    if (next_[p] >= 0) prev_[next_[p]] = prev_[p];
    next_[p] = prev_[p] = -1;
}

namespace {
// Distance from the segment a-b to the axis-aligned rectangle [lo, hi]: zero if they meet,
// else the least of the endpoint-to-rectangle and corner-to-segment distances.
double point_segment(const Vec2& p, const Vec2& a, const Vec2& b) {
    const Vec2 d = b - a;
    const double L2 = d.squaredNorm();
    const double s = L2 > 0 ? std::clamp((p - a).dot(d) / L2, 0.0, 1.0) : 0.0;
    return (p - (a + s * d)).norm();
}
double point_rect(const Vec2& p, const Vec2& lo, const Vec2& hi) {
    const Vec2 q(std::clamp(p.x(), lo.x(), hi.x()), std::clamp(p.y(), lo.y(), hi.y()));
    return (p - q).norm();
}
bool segment_meets_rect(const Vec2& a, const Vec2& b, const Vec2& lo, const Vec2& hi) {
    // Liang-Barsky clipping of the segment against the rectangle.
    double t0 = 0, t1 = 1;
    const Vec2 d = b - a;
    for (int axis = 0; axis < 2; ++axis) {
        const double p0 = a[axis], dp = d[axis];
        if (dp == 0) {
            if (p0 < lo[axis] || p0 > hi[axis]) return false;
            continue;
        }
        double ta = (lo[axis] - p0) / dp, tb = (hi[axis] - p0) / dp;
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
        if (t0 > t1) return false;
    }
    return true;
}
double segment_rect(const Vec2& a, const Vec2& b, const Vec2& lo, const Vec2& hi) {
    if (segment_meets_rect(a, b, lo, hi)) return 0;
    double d = std::min(point_rect(a, lo, hi), point_rect(b, lo, hi));
    for (const Vec2& c : {lo, hi, Vec2(lo.x(), hi.y()), Vec2(hi.x(), lo.y())})
        d = std::min(d, point_segment(c, a, b));
    return d;
}
}  // namespace

void CellGrid::assign_walls(const std::vector<Wall>& walls, double radius) {
    // A wall is listed for a cell if a disk centred anywhere in the cell could touch it: the
    // segment comes within the radius (plus a roundoff margin) of the cell's rectangle. Only the
    // cells in the segment's bounding box, grown by the radius, are examined.
    const int n = nx_ * ny_;
    std::vector<std::vector<std::uint16_t>> lists(n);
    const double reach = radius * (1 + 1e-9) + 1e-12;
    for (std::size_t w = 0; w < walls.size(); ++w) {
        const Wall& wall = walls[w];
        const Vec2 blo = wall.p0.cwiseMin(wall.p1) - Vec2(reach, reach) - origin_;
        const Vec2 bhi = wall.p0.cwiseMax(wall.p1) + Vec2(reach, reach) - origin_;
        const int x0 = std::clamp(static_cast<int>(std::floor(blo.x() / side_.x())), 0, nx_ - 1);
        const int x1 = std::clamp(static_cast<int>(std::floor(bhi.x() / side_.x())), 0, nx_ - 1);
        const int y0 = std::clamp(static_cast<int>(std::floor(blo.y() / side_.y())), 0, ny_ - 1);
        const int y1 = std::clamp(static_cast<int>(std::floor(bhi.y() / side_.y())), 0, ny_ - 1);
        for (int y = y0; y <= y1; ++y)
            for (int x = x0; x <= x1; ++x) {
                const int c = index(x, y);
                const Vec2 lo = cell_lo(c);
                if (segment_rect(wall.p0, wall.p1, lo, lo + side_) <= reach)
                    lists[c].push_back(static_cast<std::uint16_t>(w));
            }
    }
    wall_off_.assign(static_cast<std::size_t>(n) + 1, 0);
    wall_idx_.clear();
    for (int c = 0; c < n; ++c) {
        wall_off_[c] = static_cast<std::uint32_t>(wall_idx_.size());
        wall_idx_.insert(wall_idx_.end(), lists[c].begin(), lists[c].end());
    }
    wall_off_[n] = static_cast<std::uint32_t>(wall_idx_.size());
}

}  // namespace impulse
