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

TEST_CASE("a deposited pile: no overlaps, every disk inside and at rest on its supports",
          "[hopper]") {
    // Independent check of deposit_in_hopper: each disk must be in static equilibrium under
    // gravity, i.e. the upward direction lies within the cone of its contact normals (two
    // supports either side of the vertical, or one horizontal floor), and no two disks overlap.
    SceneDef s;
    const Geometry g = build_hopper(s);
    for (std::uint64_t seed : {1u, 2u, 3u}) {
        Random rng(seed);
        const Placement pl = deposit_in_hopper(g, s, rng);
        REQUIRE(pl.positions.size() == 500);
        const auto& p = pl.positions;
        double min_gap = 1e9, mean_y = 0;
        int unsupported = 0;
        for (std::size_t i = 0; i < p.size(); ++i) {
            std::vector<Vec2> normals;
            for (std::size_t j = 0; j < p.size(); ++j) {
                if (j == i) continue;
                const double dist = (p[i] - p[j]).norm();
                min_gap = std::min(min_gap, dist - 1.0);
                if (dist < 1.0 + 2e-3) normals.push_back((p[i] - p[j]) / dist);
            }
            for (const auto& w : g.walls) {
                const double dist = wall_distance(w, p[i]);
                min_gap = std::min(min_gap, 2 * (dist - 0.5));
                if (dist < 0.5 + 1e-3) normals.push_back(w.normal);
            }
            // At rest iff the upward direction is a non-negative combination of two of the
            // contact normals (a frictionless disk then has no way down).
            bool at_rest = false;
            for (std::size_t a = 0; a < normals.size() && !at_rest; ++a)
                for (std::size_t b = a; b < normals.size() && !at_rest; ++b) {
                    const Vec2 &na = normals[a], &nb = normals[b];
                    const double det = na.x() * nb.y() - na.y() * nb.x();
                    if (std::abs(det) < 1e-12) {
                        at_rest = na.y() > 1 - 1e-9;  // one normal straight up (a floor)
                        continue;
                    }
                    // up = alpha na + beta nb
                    const double alpha = -nb.x() / det, beta = na.x() / det;
                    at_rest = alpha >= -1e-12 && beta >= -1e-12;
                }
            if (!at_rest) ++unsupported;
            mean_y += p[i].y() / static_cast<double>(p.size());
        }
        // Denser than the start on a square lattice at 1.1 d (packing fraction 0.65): a random
        // deposit packs at about 0.8, so its mean height is clearly lower.
        double lattice_y = 0;
        for (const auto& r : place_in_hopper(g, s).positions) lattice_y += r.y() / 500.0;
        INFO("seed " << seed << ": smallest gap " << min_gap << ", mean height " << mean_y
                     << " (lattice " << lattice_y << "), " << unsupported << " not at rest");
        CHECK(min_gap > 5e-4);
        CHECK(min_gap < 2e-3);  // the pile is in contact (gaps of 1e-3 d), not a loose gas
        CHECK(unsupported == 0);
        CHECK(mean_y < 0.9 * lattice_y);
    }
}
