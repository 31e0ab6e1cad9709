// Event-time functions against closed forms (docs/physics.md §1).
#include <catch2/catch.hpp>
#include <cmath>

#include "collide.h"
#include "predict.h"

using namespace impulse;

TEST_CASE("disk-disk contact times match closed forms", "[predict]") {
    // Head-on, gap 1 closing at speed 1.
    CHECK(predict_disk_disk({2, 0}, {-1, 0}, 1.0) == Approx(1.0).epsilon(1e-15));
    // Oblique: (3 - tau)^2 + 0.5^2 = 1.
    CHECK(predict_disk_disk({3, 0.5}, {-1, 0}, 1.0) == Approx(3.0 - std::sqrt(0.75)).epsilon(1e-15));
    // Miss: impact parameter 1.5 > sigma.
    CHECK(std::isinf(predict_disk_disk({3, 1.5}, {-1, 0}, 1.0)));
    // Receding: no event, even from a roundoff overlap.
    CHECK(std::isinf(predict_disk_disk({2, 0}, {1, 0}, 1.0)));
    CHECK(std::isinf(predict_disk_disk({1.0 - 1e-13, 0}, {1e-9, 0}, 1.0)));
    // Overlapping and approaching: collide now.
    CHECK(predict_disk_disk({1.0 - 1e-13, 0}, {-1, 0}, 1.0) == 0.0);
}

TEST_CASE("tiny gaps keep full relative accuracy (cancellation-free root)", "[predict]") {
    // The gap is 1e-12 and the closing speed 1: tau must be 1e-12 to ~1e-4 relative; the
    // textbook (-b - sqrt(disc))/a would return a few ulps of 1, i.e. garbage.
    const double gap = 1e-12;
    const double tau = predict_disk_disk({1.0 + gap, 0}, {-1, 0}, 1.0);
    CHECK(tau == Approx(gap).epsilon(1e-3));
    CHECK(tau > 0);
}

TEST_CASE("a grazing pair is never rescheduled at tau = 0 after its collision", "[predict]") {
    // Touching (|dr| = sigma up to roundoff), approaching at 1e-12 along the normal and fast
    // tangentially: disc ~ 0, b ~ 0-.
    Vec2 vi(1e-12 * -1.0, 1.0), vj(0, 0);
    const Vec2 dr(1.0, 0.0);
    REQUIRE(predict_disk_disk(dr, vi - vj, 1.0) == 0.0);
    const Vec2 n = dr.normalized();
    const double gn = (vi - vj).dot(n);
    collide_disks(vi, vj, n, gn, 0.9, 1.0);
    // b' = -mu b > 0: receding, no event at all.
    CHECK(dr.dot(vi - vj) > 0);
    CHECK(std::isinf(predict_disk_disk(dr, vi - vj, 1.0)));
}

TEST_CASE("wall gap closing under gravity matches closed forms", "[predict]") {
    CHECK(predict_gap_closing(1, -2, 0) == Approx(0.5));
    CHECK(std::isinf(predict_gap_closing(1, 2, 0)));
    // Pulled away (h2 > 0): 1 - 2 tau + tau^2/2 = 0 -> 2 - sqrt(2); too slow: never.
    CHECK(predict_gap_closing(1, -2, 1) == Approx(2 - std::sqrt(2.0)));
    CHECK(std::isinf(predict_gap_closing(1, -1, 1)));
    // Pushed in (h2 < 0) from rest: sqrt(2 h0 / g).
    CHECK(predict_gap_closing(1, 0, -1) == Approx(std::sqrt(2.0)));
    // Rising first: 1 + tau - tau^2/2 = 0 -> 1 + sqrt(3).
    CHECK(predict_gap_closing(1, 1, -1) == Approx(1 + std::sqrt(3.0)));
    // Just reflected from contact (h0 = 0, rising): the flight time 2 h1 / g, never 0.
    CHECK(predict_gap_closing(0, 1e-3, -1) == Approx(2e-3).epsilon(1e-12));
}

TEST_CASE("near-parallel approach and roundoff overlaps never tunnel", "[predict]") {
    // Gap 1e-14, normal speed ~0, pushed in: a small positive time, not 0 and not infinity.
    const double tau = predict_gap_closing(1e-14, 0.0, -1.0);
    CHECK(tau == Approx(std::sqrt(2e-14)).epsilon(1e-9));
    // Gap 1e-14, tiny normal speed away (h1 ~ 0+), pushed in: comes back, no tunnel.
    CHECK(predict_gap_closing(1e-14, 1e-17, -1.0) > 0);
    // Roundoff overlap, approaching: collide now.
    CHECK(predict_gap_closing(-1e-14, -1e-3, -1.0) == 0.0);
    CHECK(predict_gap_closing(-1e-14, -1e-3, 0.0) == 0.0);
    CHECK(predict_gap_closing(-1e-14, -1e-3, 1.0) == 0.0);
    // Roundoff overlap, rising fast enough to leave it: the later root (the return), > 0.
    const double back = predict_gap_closing(-1e-14, 1e-3, -1.0);
    CHECK(back == Approx(2e-3).epsilon(1e-7));
    // Roundoff overlap, rising too slowly to leave it (A <= 0): the return to the same gap,
    // -2 h1 / h2 (see predict.h for why not the apex -h1 / h2), finite and positive.
    CHECK(predict_gap_closing(-1e-14, 1e-8, -1.0) == Approx(2e-8));
    // Receding from an overlap with nothing pushing back: never (it separates).
    CHECK(std::isinf(predict_gap_closing(-1e-14, 1e-3, 0.0)));
    CHECK(std::isinf(predict_gap_closing(-1e-14, 1e-3, 1.0)));
}
