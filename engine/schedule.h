// The event queue: a tournament tree (complete binary tree over particle slots) holding each
// particle's next event time. Each particle has exactly one slot, so the queue never grows with
// stale entries; an event invalidated by a partner's collision is detected when popped (the
// partner's collision counter no longer matches) and the particle simply predicts again.
//
// Every node stores the winning (time, index) pair itself, not just the index: siblings then sit
// side by side in memory, and an update walks up reading one cache line per level instead of
// looking up two leaves' times per level in a separate array. An update stops as soon as a node's
// winner is unchanged, since nothing above it can change then; most updates of a large system
// stop within a few levels. (Measured with `impulse bench events`, box N = 1e6.)
//
// Tie policy: equal times are won by the lower particle index (the left child), so the order of
// simultaneous events (a disk dropped into a V corner touches both walls at once) is fixed and a
// run is reproducible bit for bit.
#pragma once
#include <cstdint>
#include <vector>

#include "vec.h"

namespace impulse {

class Tournament {
public:
    explicit Tournament(std::size_t n = 0) { reset(n); }

    void reset(std::size_t n) {
        leaves_ = 1;
        while (leaves_ < n) leaves_ <<= 1;
        node_.assign(2 * leaves_, Node{kInf, 0});
        for (std::size_t i = 0; i < leaves_; ++i) node_[leaves_ + i] = Node{kInf, static_cast<std::uint32_t>(i)};
        rebuild();
    }

    // The new winner of each level is carried up in registers and played against the sibling
    // alone (one node read per level, not both children), with the same tie rule as winner():
    // the left one wins a tie, whichever of the two the carried winner is. The match is decided
    // without a branch (times are never NaN, so "not sooner" is "later or equal"): which side w
    // comes from and which time is smaller are both coin flips, and a mispredicted branch per
    // level cost more than the selects (measured with the engine driver's CPU-time rate).
    void set(std::uint32_t i, double t) {
        std::size_t p = leaves_ + i;
        node_[p].t = t;
        Node w{t, i};
        for (; p > 1; p >>= 1) {
            const Node& s = node_[p ^ 1];
            const bool w_is_left = !(p & 1);
            const bool w_wins = (w.t < s.t) | (w_is_left & (w.t == s.t));
            w.t = w_wins ? w.t : s.t;
            w.i = w_wins ? w.i : s.i;
            Node& up = node_[p >> 1];
            if (w.i == up.i && w.t == up.t) break;  // unchanged: so is all above
            up = w;
        }
    }

    std::uint32_t top() const { return node_[1].i; }
    double key(std::uint32_t i) const { return node_[leaves_ + i].t; }

    // Shift every time by -dt (clock rebase) and rebuild: rounding may create new ties.
    void shift(double dt) {
        for (std::size_t i = 0; i < leaves_; ++i) node_[leaves_ + i].t -= dt;
        rebuild();
    }

    // Checkpoints: the leaves' times decide every inner node (each is the winner of its children,
    // updates included), so saving the leaves and rebuilding restores the tree exactly.
    std::vector<double> leaf_times() const {
        std::vector<double> t(leaves_);
        for (std::size_t i = 0; i < leaves_; ++i) t[i] = node_[leaves_ + i].t;
        return t;
    }
    void set_leaf_times(const std::vector<double>& t) {
        for (std::size_t i = 0; i < leaves_ && i < t.size(); ++i) node_[leaves_ + i].t = t[i];
        rebuild();
    }

private:
    struct Node {
        double t;
        std::uint32_t i;
    };
    // Left child always has the lower index: on a tie it wins.
    static Node winner(const Node& a, const Node& b) { return b.t < a.t ? b : a; }
    void rebuild() {
        for (std::size_t p = leaves_ - 1; p >= 1; --p) node_[p] = winner(node_[2 * p], node_[2 * p + 1]);
    }

    std::size_t leaves_ = 1;
    std::vector<Node> node_;
};

}  // namespace impulse
