// Stress: each hard case for many collisions with every invariant checked between chunks of 1e5
// (the engine's own watchdogs — overlap > 1e-6 d, leaving the grid, non-finite impulse, stalled
// clock — throw inside the loop). [stress]: 1e6 collisions a case, in every CI build.
// [stress-long]: 1e7 a case, in the release build only (ctest -L stress-long).
#include <catch2/catch.hpp>

#include <cmath>

#include "check.h"
#include "engine.h"

using namespace impulse;

namespace {

struct Case {
    const char* name;
    SceneDef scene;
};

std::vector<Case> hard_cases() {
    std::vector<Case> c;
    SceneDef s;
    s.hopper.opening = 2.5;  // dense and jammed: arches form over the opening
    c.push_back({"narrow opening 2.5 d (jamming)", s});
    s = SceneDef{};
    s.physics.restitution = 0.5;  // collapse-prone: TC regularisation carries it
    // At mu = 0.5 the default t_c = 1e-6 (chosen for mu = 0.9) lets a disk come to rest on a
    // funnel wall below the clock's resolution (the clock froze after 1.49e6 collisions: a
    // resting state on walls is not implemented); t_c = 1e-4 keeps it bouncing.
    s.physics.tc = 1e-4;
    c.push_back({"low restitution mu = 0.5, t_c = 1e-4", s});
    s = SceneDef{};
    s.hopper.funnel_angle = 30;  // shallow funnel, closed sieve: the pile comes to rest on it
    s.hopper.opening = 1;
    s.hopper.sieve_reflect = 1;
    s.physics.regularise = Regularise::Cutoff;
    c.push_back({"disks resting on 30 degree funnel walls (cutoff)", s});
    s = SceneDef{};
    s.hopper.sieve_reflect = 0;  // every disk reaching the sieve leaves and is re-injected
    c.push_back({"zero sieve reflection", s});
    s = SceneDef{};
    s.hopper.sieve_reflect = 1;  // nothing leaves: energy only falls
    c.push_back({"full sieve reflection", s});
    return c;
}

void stress(std::int64_t collisions) {
    for (const Case& c : hard_cases()) {
        INFO(c.name);
        Engine e(c.scene);
        const bool closed = c.scene.hopper.sieve_reflect >= 1;
        double t = e.time(), energy = e.kinetic_energy() + e.potential_energy();
        for (std::int64_t done = 0; done < collisions; done += 100000) {
            REQUIRE_NOTHROW(e.run(100000));
            REQUIRE(e.measure_overlap() <= 1e-9);
            REQUIRE(e.all_inside(1e-9));
            REQUIRE(e.time() > t);  // simulated time advances over every chunk
            t = e.time();
            const double now = e.kinetic_energy() + e.potential_energy();
            REQUIRE(std::isfinite(now));
            if (closed) {  // nothing injected: dissipation only lowers the energy
                REQUIRE(now <= energy + 1e-9 * (std::fabs(energy) + 500));
                energy = now;
            }
        }
        CHECK(e.counts().collisions() >= collisions);
        CHECK(e.max_overlap() < 1e-9);
    }
}

}  // namespace

TEST_CASE("stress: the hard cases for 1e6 collisions each with no invariant broken", "[stress]") { stress(1000000); }

TEST_CASE("stress: the hard cases for 1e7 collisions each with no invariant broken", "[stress-long]") {
    stress(10000000);
}

TEST_CASE("stress: a disk come to rest on a wall below the clock's resolution stops the run, naming the wall",
          "[stress]") {
    // mu = 0.5 with t_c = 1e-6: disk 54 ends up pressed onto the right funnel wall with a normal
    // speed of ~6e-17 and an overlap of -2e-16; its next wall contact is 1e-16 away, below the
    // clock's resolution at t = 5.4. The run must stop with a stall error that says so, not hang.
    // Which disk and when depends on the trajectory: 5 of seeds 1 to 6 stall within 2e6
    // collisions, so the first seed that stalls is taken (seed 1 with this binary), and a run
    // that does not stall must have finished cleanly.
    bool stalled = false;
    for (std::uint64_t seed = 1; seed <= 6 && !stalled; ++seed) {
        SceneDef s;
        s.physics.restitution = 0.5;
        s.physics.tc = 1e-6;
        s.run.seed = seed;
        Engine e(s);
        try {
            e.run(2000000);
            CHECK(e.max_overlap() < 1e-9);
        } catch (const StallError& x) {
            const std::string m = x.what();
            INFO("seed " << seed << ": " << m);
            CHECK(m.find("simulated time stopped advancing") != std::string::npos);
            CHECK(m.find("has come to rest on wall") != std::string::npos);
            stalled = true;
        }
    }
    CHECK(stalled);
}
