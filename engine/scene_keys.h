// The table of scene keys: one entry per key, with its unit and help text, a parser and a
// formatter. It is the single source for reading a scene (tools/scene_file), for --set overrides,
// for `impulse run --help`, for README's key list and for writing scene.resolved.toml, so the
// four can never disagree. Text in, text out: no file access here.
#pragma once
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "scene.h"

namespace impulse {

// What a key's value is in a TOML scene: the reader checks the TOML type against it (a string
// where a number belongs is refused naming the key). Number takes a TOML integer or float,
// Integer a TOML integer (or a float with an integral value, so 2e6 may stand for 2000000).
enum class SceneValue { Number, Integer, Boolean, String };

struct SceneKey {
    std::string name;  // "section.key", as in the TOML file and in --set
    std::string unit;  // "d", "sqrt(g d)", "-", ...
    std::string help;
    // Parses `text` into the scene; returns the reason on failure (malformed value).
    std::function<std::optional<std::string>(SceneDef&, const std::string&)> set;
    // The value as TOML text (strings quoted), exact: doubles round-trip.
    std::function<std::string(const SceneDef&)> get;
    SceneValue type = SceneValue::String;
};

const std::vector<SceneKey>& scene_keys();
const SceneKey* find_scene_key(const std::string& name);

// The reason given for a name that is not a key: "unknown key; did you mean hopper.opening?"
// when one key is within a few typing slips of it, else a pointer to the list.
// With `among` given, only those keys are suggested (the live session's steerable ones), and
// without a near one the message lists them.
std::string unknown_key_reason(const std::string& name, const std::vector<std::string>& among = {});

// Levenshtein distance (insert, delete, substitute, each 1), for "did you mean" answers.
std::size_t edit_distance(const std::string& a, const std::string& b);

// Sets one key from text; unknown keys and malformed values are ValidationErrors naming the key.
std::optional<ValidationError> set_scene_key(SceneDef& scene, const std::string& name,
                                             const std::string& text);

// A complete TOML scene with every key as used, one section per group; reading it back gives
// the same SceneDef (tested).
std::string scene_to_toml(const SceneDef& scene);

// Shortest decimal text that reads back as the same double.
std::string format_double(double x);

// What an error line quotes of a value or a name: at most `max` characters (a 10 MB value must
// not make a 10 MB error line), and how long it was when cut.
std::string quoted_part(std::string_view text, std::size_t max = 100);

}  // namespace impulse
