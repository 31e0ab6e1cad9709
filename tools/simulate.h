// One simulation run from a validated scene into an output folder: the engine, the observers the
// scene asks for, progress, and the result files (summary.json, scene.resolved.toml). Shared by
// `impulse run` and (later) `sweep` and `paper`.
#pragma once
#include <filesystem>
#include <string>

#include "scene.h"

namespace impulse::cli {

struct SimulateOptions {
    std::filesystem::path out = "out";
    bool progress = false;  // live progress line on stderr
};

// Exit code: 0 success, 1 runtime failure (summary.json still written, with "error"), 2 a scene
// the geometry cannot hold (nothing written).
int simulate(const SceneDef& scene, const SimulateOptions& options);

}  // namespace impulse::cli
