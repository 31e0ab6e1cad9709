// Particle state, split by how it is used. The hot part is what event prediction
// reads for every neighbour: position and velocity at the disk's own local time, and the collision
// counter that invalidates events predicted before its last collision. Everything else is cold.
// Disks advance lazily: r and v are valid at local time t, and a disk is only brought to the
// current time when an event touches it.
#pragma once
#include <cstdint>
#include <vector>

#include "vec.h"

namespace impulse {

struct alignas(16) DiskState {
    Vec2 r;                    // position at local time t
    Vec2 v;                    // velocity at local time t
    double t = 0;              // local clock
    std::uint32_t count = 0;   // events that changed this disk's trajectory
    std::int32_t cell = -1;    // current cell, -1 while parked (waiting for re-injection)
};

// The next event of one disk. A disk keeps its best collision candidate apart from its next
// cell crossing: crossing into a new cell then only checks the newly adjacent strip of cells
// against the kept candidate, instead of all nine.
enum class EventKind : std::uint8_t { None, Disk, Wall, Inject };

struct PendingEvent {
    double t_coll = kInf;             // best collision candidate (absolute engine time)
    double t_cell = kInf;             // next cell crossing
    std::uint32_t partner = 0;        // disk index, or wall index
    std::uint32_t partner_count = 0;  // partner disk's counter when predicted
    EventKind kind = EventKind::None;
    std::int8_t cell_dx = 0, cell_dy = 0;  // the face the cell crossing goes through
};

}  // namespace impulse
