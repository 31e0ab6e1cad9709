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

// A disk that left through the sieve and found no room on the injection line waits, in no cell,
// for its next try: a checkpoint taken then must load and continue as if never stopped. Disks
// re-injected at rest crowd the injection line, so many wait at any moment.
TEST_CASE("a checkpoint taken while disks wait for re-injection loads and continues bit for bit") {
    SceneDef scene;
    scene.run.seed = 3;
    scene.hopper.inject_velocity = InjectVelocity::Rest;
    Engine whole(scene);
    whole.run(60000);

    Engine first(scene);
    first.run(30000);
    int waiting = 0;
    for (std::size_t i = 0; i < first.size(); ++i) waiting += first.parked(i);
    REQUIRE(waiting > 0);  // the case this test is about
    CheckpointWriter w;
    first.save(w);

    Engine second(scene);
    CheckpointReader r(w.bytes());
    second.load(r);
    CHECK(r.done());
    int waiting_loaded = 0;
    for (std::size_t i = 0; i < second.size(); ++i) waiting_loaded += second.parked(i);
    CHECK(waiting_loaded == waiting);
    second.run(30000);
    CHECK(second.state_hash() == whole.state_hash());
    CHECK(second.counts().injection == whole.counts().injection);
    CHECK(second.counts().inject_retry == whole.counts().inject_retry);
}

TEST_CASE("measurements saved while streaming (past the warm-up and a merge of blocks) continue bit for bit") {
    // 4e5 collisions measured: the warm-up of 65536 disk-disk collisions ends, the base blocks
    // (256 collisions long at first) merge once, and the checkpoint falls between the two.
    SceneDef scene;
    scene.run.seed = 3;
    Engine whole(scene);
    Measurements mw(config(), whole.size());
    whole.run(20000);
    whole.run(400000, {&mw});
    Engine first(scene);
    Measurements m1(config(), first.size());
    first.run(20000);
    first.run(100000, {&m1});
    CheckpointWriter w;
    first.save(w);
    m1.save(w);
    Engine second(scene);
    Measurements m2(config(), second.size());
    CheckpointReader r(w.bytes());
    second.load(r);
    m2.load(r);
    CHECK(r.done());
    second.run(300000, {&m2});
    const MeasureResults a = mw.results(), b = m2.results();
    CHECK(a.disk_collisions > 2 * Measurements::kWarmup);
    CHECK(a.mean_impulse == b.mean_impulse);
    CHECK(a.mean_impulse_error == b.mean_impulse_error);
    CHECK(a.zero_impulses == b.zero_impulses);
    CHECK(a.ratio.value == b.ratio.value);
    CHECK(a.ratio.error == b.ratio.error);
    CHECK(a.ratio_halves.z == b.ratio_halves.z);
    CHECK(a.small_slope == b.small_slope);
    CHECK(a.s_max == b.s_max);
    CHECK(a.s_max_error == b.s_max_error);
    CHECK(a.p_all.density == b.p_all.density);
    CHECK(a.p_all.error == b.p_all.error);
    CHECK(a.p_wall.density == b.p_wall.density);
    CHECK(a.speed_all.error == b.speed_all.error);
    CHECK(a.fit_v_star == b.fit_v_star);
}

TEST_CASE("the measurements' checkpoint does not grow with the run: 2e6 collisions within 10% of 2e5") {
    SceneDef scene;
    auto size_after = [&](std::int64_t n) {
        Engine e(scene);
        Measurements m(config(), e.size());
        e.run(20000);
        e.run(n, {&m});
        CheckpointWriter w;
        m.save(w);
        return static_cast<double>(w.bytes().size());
    };
    const double small = size_after(200000), large = size_after(2000000);
    INFO("checkpoint of the measurements: " << small << " bytes at 2e5 collisions, " << large << " at 2e6");
    CHECK(large <= 1.1 * small);
    CHECK(large >= small / 1.1);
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
