// A snapshot: the state the renderer and trajectory writers see, decoupled from engine internals.
#pragma once
#include <cstdint>
#include <limits>
#include <vector>

#include "vec.h"

namespace impulse {

enum class DiskClass : std::uint8_t { Rare = 0, Frequent = 1, Parked = 2 };

struct Snapshot {
    double t = 0;
    std::int64_t event = 0;
    double radius = 0.5;
    std::vector<Vec2> positions;
    std::vector<Vec2> velocities;
    std::vector<DiskClass> classes;  // filled by the frequent-collider observer when present
    std::vector<float> last_impulse; // each disk's latest disk-disk impulse; only when asked for
    double flow_velocity = std::numeric_limits<double>::quiet_NaN();  // v_f so far (a hopper's flow observer), for the frame's label
};

}  // namespace impulse
