// Measurement runs for the benchmarks that judge statistics (accuracy, convergence, errors): one
// in-memory hopper run with the impulse observer (and optionally clusters and the flow velocity),
// the seed statistics of repeated runs, and a small pool of threads that runs independent jobs.
#pragma once
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "observe/flow.h"
#include "observe/measurements.h"
#include "scene.h"

namespace impulse::cli {

struct MeasureOptions {
    bool clusters = false;  // cluster sizes and S_max (costs time)
    bool flow = false;      // the flow velocity v_f over the scene's flow window
};

struct Measured {
    MeasureResults m;
    BlockedEstimate flow; // v_f and its blocked error (zero unless asked for)
    double seconds = 0;   // wall time of the whole run: building, discarded and measured collisions
    double sim_time = 0;  // simulated time of the measured collisions
    double regularised = 0;  // fraction of the measured collisions the collapse remedy made elastic
    std::int64_t collisions = 0;
    double collisions_per_unit_time() const {
        return sim_time > 0 ? static_cast<double>(collisions) / sim_time : 0;
    }
};

// Builds an Engine of `scene`, runs `discard` collisions unobserved and then `events` observed
// ones. Throws what Engine throws (StallError on an unregularised collapse).
Measured measure(const SceneDef& scene, std::int64_t events, std::int64_t discard,
                 MeasureOptions options = {});

// Mean, sample standard deviation and standard error of the mean (sd / sqrt(n)) of repeated
// runs; sd and se are NaN for fewer than two values, everything NaN for none.
struct SeedStats {
    int n = 0;
    double mean = 0, sd = 0, se = 0;
};
SeedStats seed_stats(const std::vector<double>& values);

// Calls job(k) for every k in [0, count) on `threads` threads (0: the hardware threads). Jobs
// must not share mutable state; an exception escaping a job ends the program, so catch inside.
void run_jobs(std::size_t count, int threads, const std::function<void(std::size_t)>& job);


}  // namespace impulse::cli
