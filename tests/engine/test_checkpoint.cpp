// Checkpoints restore the engine and the observers exactly: a run saved, loaded into a fresh
// engine and continued ends in the same state (hash of every position and velocity) with the
// same counts and measurements as the run that never stopped.
#include <catch2/catch.hpp>

#include "engine.h"
#include "observe/flow.h"
#include "observe/measurements.h"

using namespace impulse;

namespace {
MeasureConfig config() {
    MeasureConfig mc;
    mc.bins = Bins{false, 0.0, 8.0, 400};
    return mc;
}
}  // namespace

TEST_CASE("engine and observers saved mid-run continue bit for bit (hopper, TC, gravity, sieve)") {
    SceneDef scene;
    scene.run.seed = 7;
    Engine whole(scene);
    Measurements mw(config(), whole.size());
    FlowObserver fw(5, 10);
    whole.run(20000);
    whole.run(60000, {&mw, &fw});

    Engine first(scene);
    Measurements m1(config(), first.size());
    FlowObserver f1(5, 10);
    first.run(20000);
    first.run(30000, {&m1, &f1});
    CheckpointWriter w;
    first.save(w);
    m1.save(w);
    f1.save(w);

    Engine second(scene);  // built from the scene like a resumed run, then overwritten
    second.run(1234);      // some other state first: load must replace all of it
    Measurements m2(config(), second.size());
    FlowObserver f2(5, 10);
    CheckpointReader r(w.bytes());
    second.load(r);
    m2.load(r);
    f2.load(r);
    CHECK(r.done());
    second.run(30000, {&m2, &f2});

    CHECK(second.state_hash() == whole.state_hash());
    CHECK(second.time() == whole.time());
    CHECK(second.counts().disk == whole.counts().disk);
    CHECK(second.counts().sieve_exit == whole.counts().sieve_exit);
    CHECK(second.counts().regularised == whole.counts().regularised);
    const MeasureResults a = mw.results(), b = m2.results();
    CHECK(a.mean_impulse == b.mean_impulse);
    CHECK(a.ratio.value == b.ratio.value);
    CHECK(a.s_max == b.s_max);
    CHECK(a.p_all.density == b.p_all.density);
    CHECK(fw.flow_velocity().value == f2.flow_velocity().value);
}

TEST_CASE("a checkpoint past a clock rebase restores the offset (elastic box, long run)") {
    SceneDef scene;
    scene.scene.kind = SceneKind::Box;
    scene.particles.count = 200;
    scene.particles.packing_fraction = 0.02;  // dilute: few collisions per unit time
    scene.physics.gravity = 0;
    scene.physics.restitution = 1;
    Engine whole(scene), part(scene);
    whole.run(400000);
    part.run(250000);
    REQUIRE(part.time() > 1024);  // rebased at least once (engine time passes 1024)
    CheckpointWriter w;
    part.save(w);
    Engine resumed(scene);
    CheckpointReader r(w.bytes());
    resumed.load(r);
    resumed.run(150000);
    CHECK(resumed.state_hash() == whole.state_hash());
    CHECK(resumed.time() == whole.time());
}

TEST_CASE("a checkpoint of another scene size or a cut one is refused") {
    SceneDef scene;
    Engine e(scene);
    CheckpointWriter w;
    e.save(w);
    SceneDef other;
    other.particles.count = 400;
    Engine o(other);
    CheckpointReader r(w.bytes());
    CHECK_THROWS_WITH(o.load(r), Catch::Contains("500 disks"));
    CheckpointReader cut(w.bytes().substr(0, w.bytes().size() / 2));
    Engine e2(scene);
    CHECK_THROWS_AS(e2.load(cut), CheckpointError);
}

TEST_CASE("a damaged section label is quoted in one short printable line (a fuzzer finding)") {
    CheckpointWriter w;
    w.section(("engine.v1\n" + std::string(100000, 'x')).c_str());
    CheckpointReader r(w.bytes());
    try {
        r.section("engine.v1");
        FAIL("a wrong label was accepted");
    } catch (const CheckpointError& e) {
        const std::string m = e.what();
        CHECK(m.find('\n') == std::string::npos);
        CHECK(m.size() < 200);
        CHECK(m.find("engine.v1\\x0axxx") != std::string::npos);
        CHECK(m.find("(100010 bytes)") != std::string::npos);
    }
}
