// Event times as pure functions of state (docs/physics.md §1). Each returns the time tau >= 0 from
// "now" until the event, or kInf when there is none.
//
// Rounding policy, in one place:
//  - Roots are taken in the cancellation-free form 2c / (-b + sqrt(disc)) (or its mirror), never
//    (-b - sqrt(disc)) / a, which loses every digit as the gap c -> 0 (grazing and touching pairs).
//  - A pair or a wall gap that is receding (b >= 0, h1 >= 0 with no force pushing it back) has no
//    event, even if a roundoff overlap makes the gap slightly negative: it is separating, so it is
//    left alone. This is what stops a pair that has just collided (b' = -mu b > 0) from being
//    rescheduled at tau = 0.
//  - An approaching pair that touches or overlaps by roundoff collides now (tau = 0, clamped).
//  - Ties between events at the same time are broken by particle index in the scheduler
//    (schedule.h); the popped event is re-validated in the engine loop before it is applied.
#pragma once
#include <algorithm>
#include <cmath>

#include "vec.h"

namespace impulse {

// Two disks at separation dr = r_i - r_j and relative velocity dv = v_i - v_j at the same time;
// contact distance sigma (sigma2 = sigma^2). Gravity cancels in relative motion, so this is exact
// with or without it, provided both disks were brought to the same time first.
//
// `bound`: the caller only wants events sooner than this (its best candidate so far). Since
// sqrt(disc) <= |b|, tau >= c / (2|b|); when that lower bound already reaches `bound` the
// square root and the division are skipped and kInf returned. The margin of 1e-12 keeps the
// shortcut from ever deciding a near-tie that full evaluation would decide the other way by
// rounding (it is also far more than the rounding of the test itself, however it is grouped).
// Events sooner than the bound come out bit-identical to the unbounded call.
//
// The three rejections (receding, cannot beat the bound, miss) are combined into one branch:
// each alone is a coin flip for the branch predictor, and one mispredicted branch costs more
// than the few multiplications computed for nothing (measured: +6% collisions/s in the hopper).
//
// The neighbour scan keeps the bound as `bound_factor(bound)`, computed once each time its best
// candidate changes instead of once per pair, and calls predict_disk_disk_factor.
inline double bound_factor(double bound) { return -2.0 * (1.0 + 1e-12) * bound; }

// The sooner root of |dr + dv tau| = sigma for an approaching pair that meets (b < 0, disc > 0),
// in the cancellation-free form; clamped at 0 for a pair that already overlaps by roundoff.
inline double contact_root(double b, double c, double disc) { return std::max(0.0, c / (-b + std::sqrt(disc))); }

inline double predict_disk_disk_factor(const Vec2& dr, const Vec2& dv, double sigma2,
                                       double factor) {
    const double b = dr.dot(dv);
    const double c = dr.squaredNorm() - sigma2;
    const double a = dv.squaredNorm();
    const double disc = b * b - a * c;
    const bool receding = b >= 0;  // or sliding past: never an event
    const bool too_late = (c > 0) & (c >= b * factor);  // c / (2|b|) >= bound: cannot beat it
    const bool miss = disc <= 0;
    if (receding | too_late | miss) return kInf;
    return contact_root(b, c, disc);
}

inline double predict_disk_disk(const Vec2& dr, const Vec2& dv, double sigma2,
                                double bound = kInf) {
    return predict_disk_disk_factor(dr, dv, sigma2, bound_factor(bound));
}

// The first time the gap h(tau) = h0 + h1 tau + h2 tau^2 / 2 closes (reaches 0 from above while
// decreasing), for a gap that is positive inside. Used for disk-wall contact (h0 = n.(r-P0) - R,
// h1 = n.v, h2 = n.g) and for leaving a cell through one face (h0 = distance to the face,
// h1 = velocity towards the inside, h2 = acceleration towards the inside).
inline double predict_gap_closing(double h0, double h1, double h2) {
    if (h2 == 0) return h1 < 0 ? std::max(0.0, -h0 / h1) : kInf;
    const double A = h1 * h1 - 2.0 * h2 * h0;
    if (h2 > 0) {  // pulled away from the wall: only a fast enough approach reaches it
        if (h1 < 0 && A > 0) return std::max(0.0, 2.0 * h0 / (-h1 + std::sqrt(A)));
        return kInf;
    }
    // h2 < 0: pushed towards the wall; it always gets there.
    if (h1 <= 0) return h0 <= 0 ? 0.0 : 2.0 * h0 / (-h1 + std::sqrt(A));  // A > 0 here
    // Rising (h1 > 0).
    if (A <= 0) {
        // A roundoff overlap (h0 < 0) too deep to rise out of at this speed. docs/physics.md §1 puts
        // the event at the apex, -h1/h2, where the normal speed is zero; a wall cannot reflect a
        // zero normal speed, so the next prediction would be tau = 0 with v_n = 0 again: a
        // zero-time loop. Instead the overlap is taken as the contact level: the event is the
        // return to the present gap, where the disk arrives with v_n = -h1 and is reflected.
        // Never a tunnel (it is reflected at its present depth), and the clock moves on.
        return -2.0 * h1 / h2;
    }
    return (-h1 - std::sqrt(A)) / h2;  // the later root: both terms positive, no cancellation
}

// Free flight under uniform acceleration g (exact for any g, including zero).
inline Vec2 flight_position(const Vec2& r, const Vec2& v, const Vec2& g, double tau) {
    return r + tau * (v + (0.5 * tau) * g);
}
inline Vec2 flight_velocity(const Vec2& v, const Vec2& g, double tau) { return v + tau * g; }

}  // namespace impulse
