// Uniform cell grid (side >= one diameter) with intrusive doubly linked lists, so a disk moves
// between cells in O(1) and the neighbours of a disk are the disks in its 3 x 3 block of cells.
// Each cell also lists the walls a disk centred in it can touch (distance <= R from the cell),
// so a disk predicts wall events against those walls only: before it can reach any other wall
// it has to cross into another cell, and then predicts again.
//
// A disk's cell index changes only through a cell-crossing event (set from the event, never by
// re-evaluating floor(x / side), which roundoff can put on the wrong side of the face).
#pragma once
#include <cstdint>
#include <vector>

#include "walls.h"

namespace impulse {

// The most cells a grid may have: about 32 bytes each while it is built (the heads, the wall
// offsets and a wall list per cell), so 1e7 cells take some 320 MB. Checked by validate() for a
// scene and by Engine::load for a checkpoint, before anything is allocated.
inline constexpr double kMaxCells = 1e7;
inline constexpr double kBytesPerCell = 32;

// The cells of a grid over [lo, hi] with sides of at least min_side (as CellGrid makes it), as a
// double so that no extent overflows it; infinity when the extent is not finite.
double grid_cells(const Vec2& lo, const Vec2& hi, double min_side);

class CellGrid {
public:
    CellGrid() = default;
    // Grid over [lo, hi]; periodic grids tile [lo, hi) exactly and need >= 3 cells a side.
    CellGrid(const Vec2& lo, const Vec2& hi, double min_side, bool periodic, std::size_t particles);

    int nx() const { return nx_; }
    int ny() const { return ny_; }
    bool periodic() const { return periodic_; }
    const Vec2& origin() const { return origin_; }
    const Vec2& side() const { return side_; }
    Vec2 extent() const { return Vec2(side_.x() * nx_, side_.y() * ny_); }

    int index(int cx, int cy) const { return cy * nx_ + cx; }
    int cx(int cell) const { return cell % nx_; }
    int cy(int cell) const { return cell / nx_; }
    // Initial assignment only (placement, injection): clamped floor.
    int locate(const Vec2& r) const;
    Vec2 cell_lo(int cell) const {
        return origin_ + Vec2(side_.x() * cx(cell), side_.y() * cy(cell));
    }

    void insert(int particle, int cell);
    void remove(int particle, int cell);
    int head(int cell) const { return head_[cell]; }
    int next(int particle) const { return next_[particle]; }
    // The lists as arrays, for the neighbour scan's inner loop (valid until the grid is rebuilt).
    const std::int32_t* heads() const { return head_.data(); }
    const std::int32_t* nexts() const { return next_.data(); }
    // Neither on the grid's edge: all eight neighbours exist, unclipped and unwrapped.
    bool interior(int x, int y) const { return x > 0 && y > 0 && x < nx_ - 1 && y < ny_ - 1; }

    // The linked lists, for checkpoints: their order is the neighbour scan order, which fixes
    // tie-breaking, so a resumed run must get them back exactly.
    template <class Io>
    void serialize_lists(Io& io) {
        io.vec(head_);
        io.vec(next_);
        io.vec(prev_);
    }
    template <class Io>
    void serialize_lists(Io& io) const {
        io.vec(head_);
        io.vec(next_);
        io.vec(prev_);
    }

    bool lists_fit(std::size_t particles) const {
        return head_.size() == static_cast<std::size_t>(nx_) * ny_ && next_.size() == particles &&
               prev_.size() == particles;
    }

    // Walls reachable from a cell.
    void assign_walls(const std::vector<Wall>& walls, double radius);
    const std::uint16_t* walls_begin(int cell) const { return wall_idx_.data() + wall_off_[cell]; }
    const std::uint16_t* walls_end(int cell) const {
        return wall_idx_.data() + wall_off_[cell + 1];
    }

private:
    Vec2 origin_{0, 0}, side_{1, 1};
    int nx_ = 1, ny_ = 1;
    bool periodic_ = false;
    std::vector<std::int32_t> head_, next_, prev_;
    std::vector<std::uint32_t> wall_off_;
    std::vector<std::uint16_t> wall_idx_;
};

}  // namespace impulse
