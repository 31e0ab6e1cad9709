// The pieces of a run's outputs: the summary's parts, the measurement files, the frame style.
#pragma once
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "engine.h"
#include "frame_sink.h"
#include "observe/flow.h"
#include "observe/measurements.h"
#include "run/output.h"
#include "scene.h"
#include "scene_keys.h"

namespace impulse::cli {

Json counts_json(const EventCounts& c);

// 64-bit hash as 16 hex digits: JSON numbers above 2^53 do not survive most readers.
std::string hex64(std::uint64_t h);

// CSV of one or more histograms sharing bins: a header row, then one row per bin.
std::string histogram_csv(const std::string& x_name, const std::vector<std::string>& names,
                          const std::vector<const Histogram*>& h);

// impulse.csv, impulse_wall.csv, velocity.csv, clusters.csv and the summary keys.
// A file that cannot be written (a full disk) does not stop the others: the first failure goes
// into `error`.
void write_measurements(const MeasureResults& m, const SceneDef& scene,
                        const std::filesystem::path& out, Json& s, std::string& error);

// The run's own stationarity check: first against second half of the measured run (below).
extern const double kStationarityZ;
extern const std::int64_t kStationarityWindows;
Json stationarity_json(const FlowObserver* flow, const MeasureResults* m, std::string& unsteady);

render::FrameStyle frame_style(const OutputDef& o);
render::SceneView scene_view(const SceneDef& scene, const Geometry& g);
std::string plot_title(const SceneDef& scene);

}  // namespace impulse::cli
