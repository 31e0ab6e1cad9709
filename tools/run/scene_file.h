// Reading a scene: a TOML 1.0 file parsed by toml++ (Debian's libtomlplusplus), its values
// checked against the TOML type each key takes and applied in file order through the engine's
// key table (engine/scene_keys.h), then --set overrides, then validation. Errors come back as one
// line: invalid TOML as FILE:LINE:COLUMN and toml++'s reason; a bad key or value as FILE:LINE, the
// key and the reason; a bad --set as --set, the key and the reason.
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
    std::string note;   // a default adapted to the scene (a short run's discard), for one stderr line
};

SceneResult load_scene(const SceneSource& source);

// The same for scene text already in memory (`name` stands for the file in messages); the
// fuzz target (tests/fuzz) drives this.
SceneResult load_scene_text(const std::string& text, const std::string& name,
                            const std::vector<std::string>& sets = {});

// `text` without its comment lines (those whose first non-blank character is '#'): how a
// resumed run compares a folder's scene.resolved.toml with its scene, provenance aside.
std::string without_comment_lines(const std::string& text);

}  // namespace impulse::cli
