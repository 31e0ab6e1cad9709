// Three disks in a line (McNamara & Young; docs/physics.md §3.2): below r_c = 7 - 4 sqrt(3) the
// collision sequence converges to a finite time (inelastic collapse). Gaps (1, 1), velocities
// (1, 0, -1.001), no gravity, inside an elastic smooth box so the disks keep meeting.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>

#include "collide.h"
#include "observe/energy_watchdog.h"
#include "worlds.h"

using namespace impulse;
using namespace impulse::test;

namespace {
Engine three_disks(double r, Regularise reg) {
    SceneDef s = scene_with(0.0, r, reg, 1e-4);
    return Engine(s, walled_box(-20, -5, 20, 5, 1.0, 1.0), {{0, 0}, {2, 0}, {4, 0}},
                  {{1, 0}, {0, 0}, {-1.001, 0}});
}
}  // namespace

TEST_CASE("r_c = 7 - 4 sqrt(3): the engine's three disks collapse just below it and part just above",
          "[collapse]") {
    // tr P = (1 - 6r + r^2)/4, det P = r^2 for the map of the two gaps' velocities over a pair of
    // collisions: real eigenvalues (collapse) iff r <= 7 - 4 sqrt(3) = 0.0717968. The engine,
    // without any remedy, must show it on both sides, in the disks' first meeting (up to the
    // first wall event).
    const double rc = 7 - 4 * std::sqrt(3.0);
    struct Meeting {
        int collisions = 0;
        double gap_speed = 0;  // largest |v_k+1 - v_k| after it, relative to the block's speed
    };
    auto meet = [](double r) {
        Engine eng = three_disks(r, Regularise::None);
        Meeting m;
        for (bool disk = true; disk;) {
            Recorder rec;
            eng.run(1, {&rec});
            disk = rec.records.at(0).kind == CollisionKind::Disk;
            if (!disk) break;
            ++m.collisions;
            const double block = std::fabs(eng.velocity(0).x() + eng.velocity(1).x() + eng.velocity(2).x()) / 3;
            m.gap_speed = std::max(std::fabs(eng.velocity(1).x() - eng.velocity(0).x()),
                                   std::fabs(eng.velocity(2).x() - eng.velocity(1).x())) / block;
        }
        return m;
    };
    // Below: the gaps' speeds shrink geometrically until roundoff makes them exactly 0, and the
    // three leave as one block (an accumulation of collisions, cut off by the arithmetic).
    // Above: after a finite run of collisions the gaps open, at a small but finite speed (at
    // 1.02 r_c, 7.5e-11 of the block's speed after 24 collisions; more than the 17 at r = 0.075,
    // the last test below: the count grows without bound as r comes down to r_c).
    for (double f : {0.9, 0.98}) {
        const Meeting m = meet(f * rc);
        INFO("r = " << f << " r_c: " << m.collisions << " collisions, gap speed " << m.gap_speed);
        CHECK(m.gap_speed == 0);
        CHECK(m.collisions > 30);
    }
    for (double f : {1.02, 1.1}) {
        const Meeting m = meet(f * rc);
        INFO("r = " << f << " r_c: " << m.collisions << " collisions, gap speed " << m.gap_speed);
        CHECK(m.gap_speed > 1e-12);
        CHECK(m.collisions < 30);
    }
    CHECK(meet(1.02 * rc).collisions > meet(1.1 * rc).collisions);
    CHECK(meet(1.02 * rc).collisions > 17);
}

TEST_CASE("collapse below r_c without regularisation is reported, never an infinite loop",
          "[collapse]") {
    Engine eng = three_disks(0.03, Regularise::None);
    Recorder rec;
    eng.run(40, {&rec});
    // The sequence accumulates at t* = 0.9996907 (docs/physics.md §3.2), alternating 1-2, 2-3.
    CHECK(rec.records.back().t == Approx(0.9996907).epsilon(1e-6));
    for (std::size_t k = 2; k < rec.records.size(); ++k) {
        CHECK(rec.records[k].kind == CollisionKind::Disk);
        CHECK(rec.records[k].impulse < rec.records[k - 1].impulse);
    }
    // Left alone, the collapsed block reaches a wall and collapses again there; the engine must
    // stop with a StallError rather than loop or run on with nonsense.
    CHECK_THROWS_AS(eng.run(1000000), StallError);
}

TEST_CASE("disks that no longer meet stop the run with a stall error, never an endless loop",
          "[collapse]") {
    // Two disks in a periodic box moving in parallel lanes at the same velocity never collide:
    // only cell crossings are left. (Seen in a freely cooling 16-disk box, whose run asked for
    // 1e4 collisions and crossed cells for ever, deaf to SIGTERM, which acts between windows.)
    SceneDef s = scene_with(0.0, 0.9, Regularise::TC);
    s.scene.kind = SceneKind::Box;
    Engine eng(s, periodic_square(10), {{1, 1}, {1, 5}}, {{1, 0.001}, {1, 0.001}});
    const auto t0 = eng.time();
    try {
        eng.run(10);
        FAIL("ran to 10 collisions");
    } catch (const StallError& e) {
        INFO(e.what());
        CHECK(std::string(e.what()).find("no collision in the last 10000000 events") != std::string::npos);
    }
    CHECK(eng.counts().collisions() == 0);
    CHECK(eng.time() > t0);  // the clock moved: this is not the stopped-clock stall
}

TEST_CASE("collapse below r_c with the TC model: events complete, clock advances", "[collapse]") {
    for (double tc : {1e-5, 1e-4, 1e-3}) {
        SceneDef s = scene_with(0.0, 0.03, Regularise::TC, tc);
        Engine eng(s, walled_box(-20, -5, 20, 5, 1.0, 1.0), {{0, 0}, {2, 0}, {4, 0}},
                   {{1, 0}, {0, 0}, {-1.001, 0}});
        Recorder rec;
        eng.run(2000, {&rec});
        INFO("tc = " << tc);
        CHECK(eng.time() > 1.0);
        double last = 0;
        for (const auto& r : rec.records) {
            CHECK(std::isfinite(r.impulse));
            CHECK(r.t >= last);
            last = r.t;
        }
        CHECK(eng.all_inside());
        CHECK(eng.max_overlap() < 1e-9);
        CHECK(eng.measure_overlap() < 1e-9);
        CHECK(eng.counts().regularised > 0);
    }
}

TEST_CASE("above r_c the three disks separate after a finite number of collisions", "[collapse]") {
    Engine eng = three_disks(0.075, Regularise::None);
    Recorder rec;
    eng.run(17, {&rec});
    // docs/physics.md §3.2: with r = 0.075 they separate after 17 collisions; the 18th event is a wall.
    int disk = 0;
    for (const auto& r : rec.records) disk += r.kind == CollisionKind::Disk;
    CHECK(disk == 17);
    Recorder more;
    eng.run(1, {&more});
    CHECK(more.records.at(0).kind == CollisionKind::Wall);
}

TEST_CASE("energy watchdog: energy that grows in a dissipative scene, or moves in an elastic one, stops the run") {
    EnergyWatchdog lossy(100.0, true, 500.0);
    lossy.check(99.0, 10.0, 1.0, 1000);  // falling: fine, and the new level is kept
    CHECK(lossy.energy() == 99.0);
    lossy.check(99.0 + 1e-8, 10.0, 2.0, 2000);  // within 1e-9 (|E| + KE + N m g d): roundoff
    CHECK_THROWS_WITH(lossy.check(99.1, 10.0, 3.0, 3000),
                      Catch::Contains("energy grew") && Catch::Contains("event 3000") &&
                          Catch::Contains("dissipative"));
    EnergyWatchdog elastic(50.0, false, 0.0);
    elastic.check(50.0 + 1e-9, 50.0, 1.0, 10);
    CHECK_THROWS_WITH(elastic.check(49.0, 49.0, 2.0, 20), Catch::Contains("energy fell") && Catch::Contains("elastic"));
    CHECK_THROWS_WITH(elastic.check(51.0, 51.0, 2.0, 20), Catch::Contains("energy grew"));
}

// The remedies' rules for a disk pair, against the closed form of head-on collisions of equal
// masses in a line (a moving disk at v hitting one at rest: v(1 - e)/2 and v(1 + e)/2 after).
// Disk 0 (v = 1) hits disk 1 at t = 0.5 (neither has collided: inelastic, e = 0.5, so disk 1
// leaves at 0.75), and disk 1 then hits disk 2 after a gap of g, i.e. g / 0.75 later.
namespace {
struct PairOutcome {
    double v2;         // disk 2's speed after the second collision
    bool regularised;  // the second collision's record says the remedy made it elastic
};
// `at`: the middle disk's place (the first collision comes at t = at - 1). `reversed`: the same
// line numbered from the other end (the moving disk is 2, the last one struck 0). Either way
// the event is the recent disk's own (it predicted it after its collision), so the engine
// applies the rule with the recent partner first; the rule itself is tested for both above.
PairOutcome second_collision(Regularise reg, double parameter, double gap, double at = 1.5,
                             bool reversed = false) {
    SceneDef s = scene_with(0.0, 0.5, reg, parameter);
    s.physics.v_cutoff = parameter;
    std::vector<Vec2> r = {{0, 0}, {at, 0}, {at + 1 + gap, 0}}, v = {{1, 0}, {0, 0}, {0, 0}};
    if (reversed) {
        std::reverse(r.begin(), r.end());
        std::reverse(v.begin(), v.end());
    }
    Engine eng(s, walled_box(-20, -5, at + 20, 5, 1.0, 1.0), r, v);
    Recorder rec;
    eng.run(2, {&rec});
    REQUIRE(rec.records.size() == 2);
    REQUIRE(rec.records[0].kind == CollisionKind::Disk);
    REQUIRE(rec.records[1].kind == CollisionKind::Disk);
    CHECK(!rec.records[0].regularised);
    CHECK(eng.velocity(reversed ? 2 : 0).x() == Approx(0.25).epsilon(1e-12));
    return {eng.velocity(reversed ? 0 : 2).x(), rec.records[1].regularised};
}
}  // namespace

TEST_CASE("TC's rule: elastic when either partner's last collision is less than t_c ago, whichever it is",
          "[collapse]") {
    // In the engine the disk whose event it is has usually collided last itself, so the rule's
    // other half is checked here, on the rule, for both partners.
    const double tc = 1e-3, now = 10;
    CHECK(tc_elastic(now, now - 1e-4, -kInf, tc));
    CHECK(tc_elastic(now, -kInf, now - 1e-4, tc));
    CHECK(tc_elastic(now, now - 1e-4, now - 1e-4, tc));
    CHECK_FALSE(tc_elastic(now, now - 2e-3, -kInf, tc));
    CHECK_FALSE(tc_elastic(now, -kInf, now - 2e-3, tc));
    CHECK_FALSE(tc_elastic(now, now - 2e-3, now - 2e-3, tc));
    CHECK_FALSE(tc_elastic(now, -kInf, -kInf, tc));
}

TEST_CASE("TC: a pair is made elastic when either partner collided within t_c, and only then", "[collapse]") {
    // Disk 1 collided 1e-4 / 0.75 before it meets disk 2, which has never collided: inside
    // t_c = 1e-3 the collision is elastic (disk 2 takes all of 0.75), whichever partner is recent.
    for (bool reversed : {false, true}) {
        INFO("reversed numbering: " << reversed);
        const PairOutcome in = second_collision(Regularise::TC, 1e-3, 1e-4, 1.5, reversed);
        CHECK(in.regularised);
        CHECK(in.v2 == Approx(0.75).epsilon(1e-12));
    }
    // Outside t_c (gap 0.01: 0.0133 later) it is inelastic: 0.75 (1 + 0.5) / 2.
    const PairOutcome out = second_collision(Regularise::TC, 1e-3, 1e-2);
    CHECK(!out.regularised);
    CHECK(out.v2 == Approx(0.5625).epsilon(1e-12));
}

TEST_CASE("cutoff: a pair approaching slower than v_cutoff collides elastically, a faster one does not",
          "[collapse]") {
    // The second collision's approach speed is 0.75: elastic with a cutoff above it, not below.
    const PairOutcome slow = second_collision(Regularise::Cutoff, 0.8, 1e-2);
    CHECK(slow.regularised);
    CHECK(slow.v2 == Approx(0.75).epsilon(1e-12));
    const PairOutcome fast = second_collision(Regularise::Cutoff, 0.7, 1e-2);
    CHECK(!fast.regularised);
    CHECK(fast.v2 == Approx(0.5625).epsilon(1e-12));
}

TEST_CASE("TC across a clock rebase: the last-collision clocks move with the clock", "[collapse]") {
    // The first collision at t = 1029 passes the rebase threshold (1024), so every clock is
    // shifted back before the second. Its t_c window must be measured from the shifted
    // last-collision time: 0.0133 after it, outside t_c = 1e-3, so inelastic; and inside at 1e-4.
    const PairOutcome out = second_collision(Regularise::TC, 1e-3, 1e-2, 1030);
    CHECK(!out.regularised);
    CHECK(out.v2 == Approx(0.5625).epsilon(1e-9));
    const PairOutcome in = second_collision(Regularise::TC, 1e-3, 1e-4, 1030);
    CHECK(in.regularised);
    CHECK(in.v2 == Approx(0.75).epsilon(1e-9));
}
