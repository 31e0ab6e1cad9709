// One simulation run from a validated scene into an output folder: the engine and the pipeline
// of stages the scene asks for (run/stage.h: observers, frames, trajectory, plots, summary),
// progress, checkpoints, and the result files (summary.json, scene.resolved.toml). Shared by
// `impulse run` and `sweep` (so `paper` and the bench tables).
#pragma once
#include <cstdint>
#include <filesystem>
#include <string>

#include "observe/measurements.h"
#include "run/run_state.h"
#include "scene.h"

namespace impulse::cli {

struct SimulateOptions {
    std::filesystem::path out = "out";
    // A note on the scene for stderr (a shortened discard), printed once the output folder is
    // made, so that a bad --out is one line, not the note and then the error.
    std::string note;
    bool progress = false;  // live progress line on stderr
    // Write out/checkpoint.bin every this many collisions (rounded up to whole chunks of 100
    // windows); 0: never. With it the movie is written in parts (movie.partNNN.mp4, one per
    // checkpoint interval) and joined into movie.mp4 at the end.
    std::int64_t checkpoint_every = 0;
    // Continue from this checkpoint's bytes (out/checkpoint.bin of a run of the same scene).
    std::string resume;
    // `resume` holds out/final.bin, the final state of a finished run of this scene with fewer
    // run.events: the run is extended to the scene's run.events (`impulse run --continue`).
    bool extend = false;
    // A run that finishes keeps its final state as out/final.bin (with run.id) for
    // `impulse run --continue`; `impulse run` sets it, a sweep's points keep none.
    bool keep_final_state = false;
};

// A checkpoint holds the disks (about 100 bytes each), the fixed-size statistics (about 20 MB)
// and a line per movie part, so 4 GiB is room for some 4e7 disks: a larger file is not one.
inline constexpr std::uintmax_t kMaxCheckpointBytes = std::uintmax_t{4} << 30;

// Reads DIR/checkpoint.bin (or DIR/`file`: final.bin): the scene it embeds (as TOML) and the
// whole file. Returns an error message, empty on success.
std::string read_checkpoint(const std::filesystem::path& dir, std::string& scene_toml, std::string& bytes,
                            const char* file = "checkpoint.bin");

// Exit code: 0 success, 1 runtime failure (summary.json still written, with "error"), 2 bad input:
// a scene the geometry cannot hold, options that do not go together, or a checkpoint that is
// damaged or not of the run in its folder (all checked before the folder is created or touched).
int simulate(const SceneDef& scene, const SimulateOptions& options);

}  // namespace impulse::cli
