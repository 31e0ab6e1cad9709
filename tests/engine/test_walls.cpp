// Disks and walls under gravity: the bouncing ball (docs/physics.md §3.1) on a floor and on an
// incline, and a disk dropped into a V corner (§3.6).
#include <catch2/catch.hpp>
#include <cmath>

#include "worlds.h"

using namespace impulse;
using namespace impulse::test;

namespace {
// Closed form for a ball dropped from rest at gap h above a floor, normal gravity g, e.
double impact_time(int k, double h, double g, double e) {
    return std::sqrt(2 * h / g) * (1 + 2 * e * (1 - std::pow(e, k)) / (1 - e));
}
double impact_speed(int k, double h, double g, double e) {
    return std::pow(e, k) * std::sqrt(2 * g * h);
}

class EnergyTrace final : public Observer {
public:
    void on_window(const Window& w) override {
        energy.push_back(w.engine.kinetic_energy() + w.engine.potential_energy());
        time.push_back(w.t_end);
    }
    std::vector<double> energy, time;
};
}  // namespace

TEST_CASE("bouncing ball: impact times, speeds and impulses of the first 50 bounces", "[walls]") {
    const double e = 0.9, h = 1.0;
    SceneDef s = scene_with(1.0, 0.9, Regularise::None);
    Engine eng(s, walled_box(-5, 0, 5, 40, e, 1.0), {{0.0, 0.5 + h}}, {{0, 0}});
    Recorder rec;
    eng.run(50, {&rec});
    REQUIRE(rec.records.size() == 50);
    for (int k = 0; k < 50; ++k) {
        const auto& r = rec.records[k];
        INFO("bounce " << k);
        CHECK(r.kind == CollisionKind::Wall);
        CHECK(r.t == Approx(impact_time(k, h, 1, e)).epsilon(1e-12));
        CHECK(r.normal_speed == Approx(impact_speed(k, h, 1, e)).epsilon(1e-10));
        CHECK(r.impulse == Approx((1 + e) * impact_speed(k, h, 1, e)).epsilon(1e-10));
    }
}

TEST_CASE("bouncing ball: unregularised Zeno is reported as a stall", "[walls]") {
    SceneDef s = scene_with(1.0, 0.9, Regularise::None);
    Engine eng(s, walled_box(-5, 0, 5, 40, 0.9, 1.0), {{0.0, 1.5}}, {{0, 0}});
    // T_inf = 26.870058: the clock freezes short of it after ~330 bounces; the engine must stop
    // with a StallError, not loop for ever.
    CHECK_THROWS_AS(eng.run(10000000), StallError);
    CHECK(eng.time() < 26.870058);
    CHECK(eng.time() > 26.87);
}

TEST_CASE("bouncing ball: with the TC model the clock runs past T_inf", "[walls]") {
    const double e = 0.9;
    SceneDef s = scene_with(1.0, 0.9, Regularise::TC, 1e-5);
    Engine eng(s, walled_box(-5, 0, 5, 40, e, 1.0), {{0.0, 1.5}}, {{0, 0}});
    const double t_inf = std::sqrt(2.0) * (1 + e) / (1 - e);
    REQUIRE(t_inf == Approx(26.870058).epsilon(1e-7));
    eng.run(400000);
    CHECK(eng.time() > t_inf + 1);
    // Micro-bounces with flight time ~tc: the ball rests on the floor.
    CHECK(eng.position(0).y() == Approx(0.5).margin(1e-6));
    CHECK(eng.max_overlap() < 1e-12);
    // Elastic micro-bounces at ~1/tc events per unit time after ~120 dissipative ones.
    CHECK(eng.counts().regularised > 300000);
}

TEST_CASE("bouncing ball on an incline: normal motion is the ball with g cos(alpha)", "[walls]") {
    const double alpha = 30 * M_PI / 180, c = std::cos(alpha), sn = std::sin(alpha), e = 0.9;
    // Parallelogram: incline A->B, up, sloping ceiling, down.
    const Vec2 A(0, 0), B(300 * c, 300 * sn), C(300 * c, 300 * sn + 20), D(0, 20);
    SceneDef s = scene_with(1.0, 0.9, Regularise::None);
    const Vec2 n(-sn, c), t(c, sn);
    const double h = 1.0;
    const Vec2 r0 = A + 290.0 * t + (0.5 + h) * n;
    Engine eng(s, polygon({A, B, C, D}, e, 1.0), {r0}, {{0, 0}});
    Recorder rec;
    eng.run(30, {&rec});
    REQUIRE(rec.records.size() == 30);
    for (int k = 0; k < 30; ++k) {
        INFO("bounce " << k);
        CHECK(rec.records[k].j == 0);  // the incline
        CHECK(rec.records[k].t == Approx(impact_time(k, h, c, e)).epsilon(1e-11));
        CHECK(rec.records[k].normal_speed == Approx(impact_speed(k, h, c, e)).epsilon(1e-9));
    }
    // Smooth wall: the slide is free acceleration g sin(alpha) along the incline.
    const double T = eng.time();
    const double slid = (eng.position(0) - r0).dot(-t);
    CHECK(slid == Approx(0.5 * sn * T * T).epsilon(1e-9));
}

TEST_CASE("disk in a V corner: energy falls monotonically and the clock advances", "[walls]") {
    // Half-angle 45 degrees from the vertical; walls inelastic in both directions. Dropped on the
    // axis, the disk touches both walls at the same instant.
    const Vec2 A(0, 0), B(10, 10), C(10, 20), D(-10, 20), E(-10, 10);
    const double rest = 0.5 / std::sin(M_PI / 4);  // R / sin(theta) = 0.7071 above the apex
    for (Regularise reg : {Regularise::TC, Regularise::Cutoff}) {
        SceneDef s = scene_with(1.0, 0.9, reg, 1e-4);
        s.analysis.window = 1;  // an energy sample after every collision
        Engine eng(s, polygon({A, B, C, D, E}, 0.8, 0.9), {{0.0, 3.0}}, {{0, 0}});
        EnergyTrace trace;
        eng.run(20000, {&trace});
        INFO("regularise " << static_cast<int>(reg));
        REQUIRE(trace.energy.size() == 20000);
        for (std::size_t k = 1; k < trace.energy.size(); ++k) {
            if (!(trace.energy[k] <= trace.energy[k - 1] + 1e-12)) {
                FAIL("energy rose at collision " << k << ": " << trace.energy[k - 1] << " -> "
                                                 << trace.energy[k]);
            }
        }
        CHECK(eng.time() > 10.0);
        CHECK(eng.max_overlap() < 1e-12);
        if (reg == Regularise::Cutoff) {
            // Elastic below 1e-4: the disk comes to rest at the exact position.
            CHECK(eng.position(0).y() == Approx(rest).margin(1e-9));
            CHECK(std::fabs(eng.position(0).x()) < 1e-9);
        } else {
            // TC with tc = 1e-4: normal micro-bounces are elastic and the disk creeps down one
            // wall at the speed tangential friction allows; it is within 1e-2 of rest by now.
            CHECK(eng.position(0).y() == Approx(rest).margin(1e-2));
            CHECK(trace.energy.back() - rest < 1e-2);
        }
    }
}

TEST_CASE("a disk comes to rest in the hopper's 120-degree corner between funnel and sieve", "[walls]") {
    // The paper's hopper with one disk, a sieve that reflects everything, inelastic walls, and
    // gravity tilted 5 degrees to the right, so the disk ends in the right-hand corner: at
    // rest it touches the sieve and the funnel wall, its centre on the corner's bisector at
    // R / sin(60 deg) from the vertex, i.e. (vertex.x - R / tan(60 deg), vertex.y + R).
    SceneDef s;
    s.particles.count = 1;
    s.hopper.sieve_reflect = 1;
    s.hopper.sieve_restitution = 0.8;
    s.physics.wall_restitution = 0.8;
    s.physics.gravity_direction = -85;
    s.physics.regularise = Regularise::Cutoff;  // elastic below 1e-4: a rest state, not a stall
    s.analysis.window = 1;
    REQUIRE_FALSE(validate(s));
    Engine eng(s);
    EnergyTrace trace;
    eng.run(60000, {&trace});  // it reaches the corner after about 40000 (t = 30.46)
    const double t_rest = eng.time();
    eng.run(2000);
    CHECK(eng.time() > t_rest);  // at rest it micro-bounces, and the clock still advances
    const Wall* sieve = nullptr;
    for (const Wall& w : eng.geometry().walls)
        if (w.kind == WallKind::Sieve) sieve = &w;
    REQUIRE(sieve);
    const Vec2 vertex = sieve->p0.x() > sieve->p1.x() ? sieve->p0 : sieve->p1;  // the right-hand end
    const Vec2 rest(vertex.x() - 0.5 / std::tan(M_PI / 3), vertex.y() + 0.5);
    INFO("at " << eng.position(0).transpose() << ", rest " << rest.transpose() << ", t = " << eng.time());
    CHECK((eng.position(0) - rest).norm() < 1e-6);
    CHECK(eng.max_overlap() < 1e-12);
    CHECK(eng.all_inside());
    for (std::size_t k = 1; k < trace.energy.size(); ++k)
        if (!(trace.energy[k] <= trace.energy[k - 1] + 1e-12)) FAIL("energy rose at collision " << k);
}

TEST_CASE("near-parallel approach to a funnel wall from a roundoff overlap: no tunnelling",
          "[walls]") {
    // A disk resting against the 60-degree funnel wall of the paper's hopper, overlapping it by
    // 1e-14 d, moving away from it at 1e-9 and sliding down along it: h0 < 0, h1 > 0, h2 < 0.
    SceneDef s;
    Geometry g = build_hopper(s);
    const Wall& w = g.walls[1];  // right funnel wall
    const Vec2 r = w.p0 + 0.5 * w.length * w.tangent + (0.5 - 1e-14) * w.normal;
    const Vec2 v = 1e-9 * w.normal - 0.1 * w.tangent;
    for (Regularise reg : {Regularise::TC, Regularise::Cutoff, Regularise::None}) {
        s.physics.regularise = reg;
        Engine eng(s, g, {r}, {v});
        INFO("regularise " << static_cast<int>(reg));
        try {
            eng.run(2000);
        } catch (const StallError&) {
            // Unregularised, the disk may come to rest on the funnel by Zeno: reported, fine.
            CHECK(reg == Regularise::None);
        }
        CHECK(eng.all_inside(1e-12));
        CHECK(eng.max_overlap() < 1e-12);
        CHECK(eng.measure_overlap() < 1e-12);
    }
}
