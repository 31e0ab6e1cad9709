// Reading a scene: a TOML file parsed by CLI11's config reader (CLI::ConfigTOML) into
// "section.key" items, each applied through the engine's key table (engine/scene_keys.h), then
// --set overrides, then validation. Errors come back as one line naming the file and line (when
// the key came from a file) or the --set, the key, and the reason.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "scene.h"

namespace impulse::cli {

struct SceneSource {
    std::string file;                // empty: the embedded default (the paper's hopper)
    std::vector<std::string> sets;   // "section.key=value", applied in order after the file
};

struct SceneResult {
    SceneDef scene;
    std::string error;  // empty on success
};

SceneResult load_scene(const SceneSource& source);

// The same for scene text already in memory (`name` stands for the file in messages); the
// fuzz target (tests/fuzz) drives this.
SceneResult load_scene_text(const std::string& text, const std::string& name,
                            const std::vector<std::string>& sets = {});

}  // namespace impulse::cli
