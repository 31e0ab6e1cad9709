// Elastic hard disks in a periodic box: conservation, and the equation of state from the
// collision virial against the virial series (docs/physics.md §4a).
#include <catch2/catch.hpp>
#include <cmath>

#include "engine.h"
#include "observe/virial.h"

using namespace impulse;

namespace {
SceneDef elastic_box(int n, double eta, std::uint64_t seed) {
    SceneDef s;
    s.scene.kind = SceneKind::Box;
    s.particles.count = n;
    s.particles.packing_fraction = eta;
    s.particles.temperature = 1.0;
    s.physics.gravity = 0;
    s.physics.restitution = 1.0;
    s.run.seed = seed;
    return s;
}
}  // namespace

TEST_CASE("elastic gas conserves energy to 1e-10 and momentum over 1e6 collisions", "[gas]") {
    SceneDef s = elastic_box(500, 0.3, 7);
    REQUIRE_FALSE(validate(s));
    Engine eng(s);
    const double e0 = eng.kinetic_energy();
    CHECK(eng.temperature() == Approx(1.0).epsilon(1e-12));
    CHECK(eng.momentum().norm() < 1e-12);
    eng.run(1000000);
    CHECK(eng.counts().disk == 1000000);
    CHECK(std::fabs(eng.kinetic_energy() - e0) / e0 < 1e-10);
    CHECK(eng.momentum().norm() < 1e-10);
    CHECK(eng.measure_overlap() < 1e-9);
    CHECK(eng.all_inside());
}

TEST_CASE("compressibility from the collision virial matches the virial series", "[gas]") {
    // Z_ref from B2..B10 (Clisby & McCoy), docs/physics.md §4a table.
    // err_max: about three times the blocked error these runs report (6.7e-4 and 2.1e-3), so an
    // error estimate inflated severalfold, which would also widen the Z check, fails.
    struct Point { double eta, z_ref, ref_err, err_max; };
    // N = 2000: at N = 500 the microcanonical O(1/N) corrections are visible (Z - 1 is 0.6% low
    // at eta = 0.2: 1.5670 +- 0.0006), at 2000 and 8000 they are within the statistics
    // (1.5704 +- 0.0003, 1.5706 +- 0.0004; `impulse run media/scenes/elastic-box.toml`).
    for (Point p : {Point{0.2, 1.570366, 2e-6, 0.002}, Point{0.4, 2.8294, 1e-3, 0.006}}) {
        SceneDef s = elastic_box(2000, p.eta, 11);
        Engine eng(s);
        eng.run(40000);  // equilibrate from the lattice (40 collisions per disk)
        VirialObserver virial;
        eng.run(1000000, {&virial});
        const BlockedEstimate z = virial.compressibility();
        INFO("eta = " << p.eta << " Z = " << z.value << " +- " << z.error);
        // Tolerance: 4 standard errors (batch means) plus the reference's own error plus a
        // finite-size allowance of 0.1% of Z - 1 for N = 2000.
        const double tol = 4 * z.error + p.ref_err + 0.001 * (p.z_ref - 1);
        CHECK(z.error > 0);
        CHECK(z.error < p.err_max);
        CHECK(std::fabs(z.value - p.z_ref) < tol);
        // The mean impulse at any density: colliding pairs' normal speeds w are the Gaussian of a
        // relative velocity (variance 2T/m a component) weighted by the flux w, and an elastic
        // impulse of equal masses is m w, so <I> = sqrt(pi m T) (with m = 1). 1e6 collisions with a
        // spread of sqrt((4 - pi) T) give a standard error of about 5e-4 of <I> (measured: 6e-4
        // and 3e-4 off); 3e-3 is six of them, and an impulse 1% off fails.
        const double T = virial.temperature();
        CHECK(virial.mean_impulse() == Approx(std::sqrt(M_PI * T)).epsilon(3e-3));
    }
}

TEST_CASE("homogeneous cooling follows Haff's law T = exp(-(1 - mu^2) C / 2)", "[gas]") {
    // docs/physics.md §4c: N = 200 (below the clustering instability), eta = 0.1, mu = 0.9, T0 = 1.
    // After C collisions per disk: Haff 0.3862 at C = 10 and 0.1496 at C = 20; an independent
    // event-driven check (8 runs) gave 0.3946 and 0.1546. Mean of 8 seeds within 5%.
    double t10 = 0, t20 = 0;
    const int seeds = 8;
    for (int seed = 1; seed <= seeds; ++seed) {
        SceneDef s = elastic_box(200, 0.1, static_cast<std::uint64_t>(seed));
        s.physics.restitution = 0.9;
        s.physics.regularise = Regularise::TC;
        Engine eng(s);
        eng.run(1000);  // C = 2 * collisions / N = 10
        t10 += eng.temperature() / seeds;
        eng.run(1000);
        t20 += eng.temperature() / seeds;
        CHECK(eng.momentum().norm() < 1e-10);
    }
    CHECK(t10 == Approx(std::exp(-(1 - 0.81) * 10 / 2)).epsilon(0.05));
    CHECK(t20 == Approx(std::exp(-(1 - 0.81) * 20 / 2)).epsilon(0.05));
}
