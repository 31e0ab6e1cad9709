// The event queue: a tournament tree (complete binary tree over particle slots) holding each
// particle's next event time. Each particle has exactly one slot, so the queue never grows with
// stale entries; an event invalidated by a partner's collision is detected when popped (the
// partner's collision counter no longer matches) and the particle simply predicts again.
//
// Tie policy: equal times are won by the lower particle index, so the order of simultaneous
// events (a disk dropped into a V corner touches both walls at once) is fixed and a run is
// reproducible bit for bit.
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
        key_.assign(leaves_, kInf);
        node_.assign(2 * leaves_, 0);
        for (std::size_t i = 0; i < leaves_; ++i) node_[leaves_ + i] = static_cast<std::uint32_t>(i);
        for (std::size_t p = leaves_ - 1; p >= 1; --p) node_[p] = winner(node_[2 * p], node_[2 * p + 1]);
    }

    void set(std::uint32_t i, double t) {
        key_[i] = t;
        std::size_t p = (leaves_ + i) >> 1;
        while (p >= 1) {
            node_[p] = winner(node_[2 * p], node_[2 * p + 1]);
            p >>= 1;
        }
    }

    std::uint32_t top() const { return node_[1]; }
    double top_time() const { return key_[top()]; }
    double key(std::uint32_t i) const { return key_[i]; }

    // Shift every key by -dt (clock rebase) and rebuild.
    void shift(double dt) {
        for (auto& k : key_) k -= dt;
        for (std::size_t p = leaves_ - 1; p >= 1; --p) node_[p] = winner(node_[2 * p], node_[2 * p + 1]);
    }

private:
    // Left child always has the lower index: on a tie it wins.
    std::uint32_t winner(std::uint32_t a, std::uint32_t b) const { return key_[b] < key_[a] ? b : a; }

    std::size_t leaves_ = 1;
    std::vector<double> key_;
    std::vector<std::uint32_t> node_;
};

}  // namespace impulse
