#include "cells.h"

#include <algorithm>
#include <cmath>

#include "check.h"

namespace impulse {

CellGrid::CellGrid(const Vec2& lo, const Vec2& hi, double min_side, bool periodic,
                   std::size_t particles)
    : periodic_(periodic) {
    const Vec2 size = hi - lo;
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

void CellGrid::assign_walls(const std::vector<Wall>& walls, double radius) {
    const int n = nx_ * ny_;
    std::vector<std::vector<std::uint16_t>> lists(n);
    for (int c = 0; c < n; ++c) {
        const Vec2 lo = cell_lo(c), hi = lo + side_;
        for (std::size_t w = 0; w < walls.size(); ++w) {
            // Distance from the segment to the cell rectangle, bounded by sampling the segment
            // finely against the rectangle (clamped point) and, conservatively, adding the
            // sample spacing: a wall is listed if any disk centred in the cell could touch it.
            const Wall& wall = walls[w];
            const int samples = std::max(2, static_cast<int>(std::ceil(wall.length / 0.05)) + 1);
            const double step = wall.length / (samples - 1);
            bool near = false;
            for (int k = 0; k < samples && !near; ++k) {
                const Vec2 p = wall.p0 + (step * k) * wall.tangent;
                const Vec2 q(std::clamp(p.x(), lo.x(), hi.x()), std::clamp(p.y(), lo.y(), hi.y()));
                near = (p - q).norm() <= radius + step + 1e-9;
            }
            if (near) lists[c].push_back(static_cast<std::uint16_t>(w));
        }
    }
    wall_off_.assign(n + 1, 0);
    wall_idx_.clear();
    for (int c = 0; c < n; ++c) {
        wall_off_[c] = static_cast<std::uint32_t>(wall_idx_.size());
        wall_idx_.insert(wall_idx_.end(), lists[c].begin(), lists[c].end());
    }
    wall_off_[n] = static_cast<std::uint32_t>(wall_idx_.size());
}

}  // namespace impulse
