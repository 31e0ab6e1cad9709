// The paper's hopper: long-run invariants and determinism.
#include <catch2/catch.hpp>

#include "engine.h"
#include "observe/flow.h"

using namespace impulse;

TEST_CASE("hopper, 1e6 collisions: no overlap, nothing leaks, count constant, it flows",
          "[hopper]") {
    SceneDef s;  // the paper's defaults
    REQUIRE_FALSE(validate(s));
    Engine eng(s);
    REQUIRE(eng.size() == 500);
    eng.run(150000);
    const Geometry& g = eng.geometry();
    FlowObserver flow(g.funnel_top + s.analysis.flow_window_bottom,
                      g.funnel_top + s.analysis.flow_window_top);
    eng.run(850000, {&flow});
    CHECK(eng.counts().collisions() == 1000000);
    CHECK(eng.size() == 500);
    CHECK(eng.max_overlap() < 1e-9);
    CHECK(eng.measure_overlap() < 1e-9);
    CHECK(eng.all_inside(1e-9));
    CHECK(eng.counts().sieve_exit > 0);
    CHECK(eng.counts().injection + eng.counts().inject_retry >= eng.counts().sieve_exit);
    const BlockedEstimate v = flow.flow_velocity();
    INFO("flow velocity " << v.value << " +- " << v.error << ", discharge "
                          << flow.discharge_rate());
    CHECK(v.value > 0);
    CHECK(v.value > 3 * v.error);
    CHECK(flow.discharge_rate() > 0);
}

TEST_CASE("determinism: the same seed gives the same final state, another seed does not",
          "[hopper]") {
    SceneDef s;
    auto final_hash = [](SceneDef sc) {
        Engine eng(sc);
        eng.run(100000);
        return eng.state_hash();
    };
    const auto a = final_hash(s), b = final_hash(s);
    CHECK(a == b);
    s.run.seed = 2;
    CHECK(final_hash(s) != a);
}

TEST_CASE("re-injection waits when the top is full, and the disk count never changes",
          "[hopper]") {
    // The injection line is covered by a row of touching disks at rest; one disk sits on the
    // open sieve (p = 0: it must leave). Its re-injection has to wait until the row has fallen
    // clear, about sqrt(2) time units later, retrying every 0.1.
    SceneDef s;
    s.hopper.sieve_reflect = 0.0;
    Geometry g = build_hopper(s);
    std::vector<Vec2> pos{{0.0, 0.5 + 1e-3}}, vel{{0.0, -1.0}};
    for (double x = g.inject_x_lo; x <= g.inject_x_hi + 1e-12; x += 1.0) {
        pos.emplace_back(x, g.inject_y);
        vel.emplace_back(0.0, 0.0);
    }
    Engine eng(s, g, pos, vel);
    eng.run(1);  // the exit
    CHECK(eng.counts().sieve_exit == 1);
    CHECK(eng.parked(0));
    CHECK(eng.counts().inject_retry >= 1);
    eng.run(200);
    CHECK(eng.counts().injection >= 1);
    CHECK(eng.counts().inject_retry >= 10);  // ~1.4 / 0.1 retries while the row was in the way
    CHECK(eng.size() == pos.size());
    CHECK(eng.measure_overlap() < 1e-9);
    CHECK(eng.all_inside());
}
