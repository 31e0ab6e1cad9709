// What the engine reports to measurements. The engine appends one CollisionRecord per collision
// to a buffer (only in the loop instantiation that has observers: a run without them writes no
// records at all), and every `window` collisions hands the buffer to the observers in one call.
// That call is virtual, once per window (1000 collisions by default), never per event: the hot
// loop itself has no virtual calls and no branch per observer.
#pragma once
#include <cstdint>
#include <span>

#include "checkpoint.h"

namespace impulse {

class Engine;

enum class CollisionKind : std::uint8_t { Disk, Wall, SieveReflect, SieveExit };

struct CollisionRecord {
    double t;            // simulated time
    std::uint32_t i;     // disk
    std::uint32_t j;     // partner disk, or wall index for wall and sieve events
    CollisionKind kind;
    bool regularised;    // the collapse remedy made this collision (more) elastic
    double impulse;      // |momentum transferred|, m sqrt(g d); 0 for a disk leaving
    double normal_speed; // approach speed along the normal, sqrt(g d)
};

struct Window {
    std::int64_t first_event;  // index of the window's first collision, counted from the start
    double t_begin, t_end;     // simulated time spanned
    std::span<const CollisionRecord> records;
    const Engine& engine;      // state at t_end (positions and velocities at the current time)
};

class Observer {
public:
    virtual ~Observer() = default;
    virtual void on_window(const Window& window) = 0;
    // Checkpoints: everything the observer has accumulated (once per checkpoint, never in the
    // loop). An observer without state keeps the defaults.
    virtual void save(CheckpointWriter&) const {}
    virtual void load(CheckpointReader&) {}
};

}  // namespace impulse
