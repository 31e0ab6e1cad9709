// Scene keys and validation: every impossible scene is rejected naming its key.
#include <catch2/catch.hpp>

#include "engine.h"
#include "scene_keys.h"

using namespace impulse;

namespace {
std::string rejected_key(const std::string& key, const std::string& value) {
    SceneDef s;
    if (auto err = set_scene_key(s, key, value)) return err->key + " (parse)";
    auto err = validate(s);
    return err ? err->key : "";
}
}  // namespace

TEST_CASE("defaults are the paper's and valid", "[scene]") {
    SceneDef s;
    CHECK_FALSE(validate(s));
    CHECK(s.particles.count == 500);
    CHECK(s.physics.restitution == 0.9);
    CHECK(s.hopper.sieve_reflect == 0.4);
    CHECK(s.run.events == 2000000);
    CHECK(s.run.discard == 150000);
}

TEST_CASE("impossible scenes are rejected with the key that is wrong", "[scene]") {
    CHECK(rejected_key("physics.restitution", "0") == "physics.restitution");
    CHECK(rejected_key("physics.restitution", "1.2") == "physics.restitution");
    CHECK(rejected_key("hopper.opening", "25") == "hopper.opening");
    CHECK(rejected_key("hopper.sieve_reflect", "-0.1") == "hopper.sieve_reflect");
    CHECK(rejected_key("physics.tc", "-1") == "physics.tc");
    CHECK(rejected_key("run.discard", "3000000") == "run.discard");
    CHECK(rejected_key("particles.count", "0") == "particles.count");
    CHECK(rejected_key("hopper.funnel_angle", "90") == "hopper.funnel_angle");
    CHECK(rejected_key("physics.restitution", "abc") == "physics.restitution (parse)");
    CHECK(rejected_key("run.events", "1.5") == "run.events (parse)");
    CHECK(rejected_key("no.such_key", "1") == "no.such_key (parse)");
    // A seed is written to scene.resolved.toml as a TOML integer, which is 64-bit signed.
    CHECK(rejected_key("run.seed", "9223372036854775807").empty());
    CHECK(rejected_key("run.seed", "9223372036854775808") == "run.seed (parse)");
    CHECK(rejected_key("run.seed", "18446744073709551615") == "run.seed (parse)");
    SceneDef box;
    box.scene.kind = SceneKind::Box;
    box.particles.packing_fraction = 0.8;
    REQUIRE(validate(box));
    CHECK(validate(box)->key == "particles.packing_fraction");
}

TEST_CASE("too many disks for the hopper is a validation failure naming the count", "[scene]") {
    SceneDef s;
    s.particles.count = 5000;
    REQUIRE_FALSE(validate(s));
    try {
        Engine eng(s);
        FAIL("expected ValidationFailure");
    } catch (const ValidationFailure& f) {
        CHECK(f.error.key == "particles.count");
    }
}

TEST_CASE("each key says the TOML type its value takes, as its field's C++ type", "[scene]") {
    CHECK(find_scene_key("hopper.opening")->type == SceneValue::Number);
    CHECK(find_scene_key("run.events")->type == SceneValue::Integer);
    CHECK(find_scene_key("run.seed")->type == SceneValue::Integer);
    CHECK(find_scene_key("output.movie")->type == SceneValue::Boolean);
    CHECK(find_scene_key("scene.kind")->type == SceneValue::String);          // a named choice
    CHECK(find_scene_key("output.video_preset")->type == SceneValue::String);
}

TEST_CASE("the resolved scene reads back as the same scene", "[scene]") {
    SceneDef s;
    s.hopper.opening = 4.25;
    s.physics.tc = 1.0 / 3.0;
    s.physics.regularise = Regularise::Cutoff;
    s.run.seed = 123456789012345ULL;
    const std::string toml = scene_to_toml(s);
    // Parse the TOML lines back through the key table (the CLI reads the file with toml++; its
    // read-back is tested in tests/cli and by the scene fuzzer).
    SceneDef t;
    std::string section;
    std::istringstream in(toml);
    for (std::string line; std::getline(in, line);) {
        if (line.empty()) continue;
        if (line.front() == '[') {
            section = line.substr(1, line.size() - 2);
            continue;
        }
        const auto eq = line.find(" = ");
        std::string value = line.substr(eq + 3, line.find("    #") - eq - 3);
        if (value.front() == '"') value = value.substr(1, value.size() - 2);
        REQUIRE_FALSE(set_scene_key(t, section + "." + line.substr(0, eq), value));
    }
    CHECK(scene_to_toml(t) == toml);
    CHECK(t.physics.tc == s.physics.tc);
    CHECK(t.run.seed == s.run.seed);
    CHECK(t.physics.regularise == Regularise::Cutoff);
}
