// Two-disk collisions through the whole engine: outgoing velocities, impulse and momentum.
#include <catch2/catch.hpp>
#include <cmath>

#include "worlds.h"

using namespace impulse;
using namespace impulse::test;

namespace {
struct Outcome {
    Vec2 va, vb;
    CollisionRecord rec;
    double t;
};
Outcome collide_once(Vec2 ra, Vec2 va, Vec2 rb, Vec2 vb, double e) {
    SceneDef s = scene_with(0.0, e, Regularise::None);
    Engine eng(s, walled_box(-20, -20, 20, 20, 1, 1), {ra, rb}, {va, vb});
    Recorder rec;
    eng.run(1, {&rec});
    REQUIRE(rec.records.size() == 1);
    return {eng.velocity(0), eng.velocity(1), rec.records[0], eng.time()};
}
}  // namespace

TEST_CASE("head-on collision of two disks", "[collide]") {
    const double mu = 0.9;
    auto o = collide_once({-1, 0}, {1, 0}, {1, 0}, {-1, 0}, mu);
    CHECK(o.rec.kind == CollisionKind::Disk);
    CHECK(o.t == Approx(0.5).epsilon(1e-14));  // gap 1, closing speed 2
    CHECK(o.va.x() == Approx(-mu).epsilon(1e-14));
    CHECK(o.vb.x() == Approx(mu).epsilon(1e-14));
    CHECK(o.rec.impulse == Approx(0.5 * (1 + mu) * 2.0).epsilon(1e-14));
    CHECK(o.rec.normal_speed == Approx(2.0).epsilon(1e-14));
    CHECK((o.va + o.vb).norm() < 1e-15);
}

TEST_CASE("oblique collision keeps tangential velocity and momentum", "[collide]") {
    const double mu = 0.9;
    const Vec2 va(1, 0), vb(0, 0);
    auto o = collide_once({0, 0}, va, {3, 0.5}, vb, mu);
    const double tau = 3 - std::sqrt(0.75);
    CHECK(o.t == Approx(tau).epsilon(1e-14));
    // Normal at contact, from b to a.
    const Vec2 n = Vec2(tau - 3, -0.5).normalized();
    const Vec2 t(-n.y(), n.x());
    const double gn = (va - vb).dot(n);
    const Vec2 va_exp = va - 0.5 * (1 + mu) * gn * n;
    const Vec2 vb_exp = vb + 0.5 * (1 + mu) * gn * n;
    CHECK((o.va - va_exp).norm() < 1e-14);
    CHECK((o.vb - vb_exp).norm() < 1e-14);
    CHECK(((o.va - o.vb).dot(t)) == Approx((va - vb).dot(t)).epsilon(1e-13));
    CHECK(((o.va - o.vb).dot(n)) == Approx(-mu * gn).epsilon(1e-13));
    CHECK((o.va + o.vb - va - vb).norm() < 1e-15);
    CHECK(o.rec.impulse == Approx(0.5 * (1 + mu) * std::fabs(gn)).epsilon(1e-14));
    // Energy lost: (1 - mu^2) gn^2 / 4 (m = 1).
    const double lost = 0.5 * (va.squaredNorm() + vb.squaredNorm()) -
                        0.5 * (o.va.squaredNorm() + o.vb.squaredNorm());
    CHECK(lost == Approx(0.25 * (1 - mu * mu) * gn * gn).epsilon(1e-12));
}

TEST_CASE("disks collide across the periodic boundary", "[collide]") {
    SceneDef s = scene_with(0.0, 1.0, Regularise::None);
    // Disk 0 just inside x = 0 moving left; disk 1 just inside x = L moving right: gap 1.
    const double L = 10;
    Engine eng(s, periodic_square(L), {{1.0, 5}, {L - 1.0, 5}}, {{-1, 0}, {1, 0}});
    Recorder rec;
    eng.run(1, {&rec});
    REQUIRE(rec.records.size() == 1);
    CHECK(rec.records[0].kind == CollisionKind::Disk);
    CHECK(eng.time() == Approx(0.5).epsilon(1e-14));
    CHECK(eng.velocity(0).x() == Approx(1.0).epsilon(1e-14));
    CHECK(eng.velocity(1).x() == Approx(-1.0).epsilon(1e-14));
}

TEST_CASE("grazing contacts: an impact parameter a hair under d collides with the closed-form tiny impulse, "
          "a hair over d passes", "[collide]") {
    // Disk a moves along x at speed 1 past disk b at rest, offset by b in y. At contact the
    // normal makes sin(theta) = b/d with the motion, so the normal speed is cos(theta) =
    // sqrt(1 - (b/d)^2) and the impulse (1 + mu)/2 of it; for b = d (1 - 1e-12) that is 1.41e-6.
    const double mu = 0.9;
    for (double gap : {1e-12, 1e-9, 1e-6}) {
        const double b = 1 - gap;
        const auto o = collide_once({-3, 0}, {1, 0}, {0, b}, {0, 0}, mu);
        INFO("impact parameter 1 - " << gap);
        REQUIRE(o.rec.kind == CollisionKind::Disk);
        const double cos_theta = std::sqrt(1 - b * b);
        CHECK(o.rec.normal_speed == Approx(cos_theta).epsilon(1e-6));
        CHECK(o.rec.impulse == Approx(0.5 * (1 + mu) * cos_theta).epsilon(1e-6));
        CHECK((o.va + o.vb - Vec2(1, 0)).norm() < 1e-15);  // momentum
        CHECK(o.t == Approx(3 - cos_theta).epsilon(1e-12));
    }
    // Just over a diameter the disks never touch: the first event is a wall, far later.
    SceneDef s = scene_with(0.0, mu, Regularise::None);
    Engine eng(s, walled_box(-20, -20, 20, 20, 1, 1), {{-3, 0}, {0, 1 + 1e-12}}, {{1, 0}, {0, 0}});
    Recorder rec;
    eng.run(1, {&rec});
    REQUIRE(rec.records.size() == 1);
    CHECK(rec.records[0].kind == CollisionKind::Wall);
    CHECK(eng.max_overlap() < 1e-12);
}

TEST_CASE("disks collide across a corner of the periodic box (both axes wrapped at once)", "[collide]") {
    SceneDef s = scene_with(0.0, 1.0, Regularise::None);
    // Disk 0 near the corner (0, 0) moving down-left, disk 1 near (L, L) moving up-right: they
    // meet through the corner, with both coordinates wrapped.
    const double L = 10, c = 0.6;
    Engine eng(s, periodic_square(L), {{c, c}, {L - c, L - c}}, {{-1, -1}, {1, 1}});
    Recorder rec;
    eng.run(1, {&rec});
    REQUIRE(rec.records.size() == 1);
    CHECK(rec.records[0].kind == CollisionKind::Disk);
    // Centre distance through the corner: sqrt(2) * 2c; contact at distance 1, closing 2 sqrt(2).
    CHECK(eng.time() == Approx((std::sqrt(2.0) * 2 * c - 1) / (2 * std::sqrt(2.0))).epsilon(1e-13));
    // Head-on and elastic: the velocities are exchanged.
    CHECK((eng.velocity(0) - Vec2(1, 1)).norm() < 1e-13);
    CHECK((eng.velocity(1) - Vec2(-1, -1)).norm() < 1e-13);
}

TEST_CASE("disk-wall collision: v' = -e v_n n + beta v_t t, |J| = m |v' - v| (closed form)", "[collide]") {
    // A disk 0.5 d above the floor of a box whose walls have e = 0.8, beta = 0.9, moving at
    // (3, -4) without gravity: it meets the floor at t = 0.5 / 4 and leaves at (0.9 * 3, 0.8 * 4)
    // = (2.7, 3.2); J = (-0.3, 7.2), |J| = sqrt(0.09 + 51.84) = 7.2062473.
    SceneDef s = scene_with(0.0, 1.0, Regularise::None);
    Engine eng(s, walled_box(-20, -20, 20, 20, 0.8, 0.9), {{0, -19}}, {{3, -4}});
    Recorder rec;
    eng.run(1, {&rec});
    REQUIRE(rec.records.size() == 1);
    CHECK(rec.records[0].kind == CollisionKind::Wall);
    CHECK(eng.time() == Approx(0.125).epsilon(1e-14));
    CHECK(eng.velocity(0).x() == Approx(2.7).epsilon(1e-14));
    CHECK(eng.velocity(0).y() == Approx(3.2).epsilon(1e-14));
    CHECK(rec.records[0].impulse == Approx(std::sqrt(0.09 + 51.84)).epsilon(1e-14));
    CHECK(rec.records[0].normal_speed == Approx(4.0).epsilon(1e-14));
}
