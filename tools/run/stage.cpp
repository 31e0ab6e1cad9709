#include "run/stages.h"

#include <cstdio>

namespace impulse::cli {

Json counts_json(const EventCounts& c) {
    Json v;
    v.add("cell", c.cell)
        .add("stale", c.stale)
        .add("graze", c.graze)
        .add("injection", c.injection)
        .add("inject_retry", c.inject_retry);
    Json j;
    j.add("disk", c.disk)
        .add("wall", c.wall)
        .add("sieve_reflect", c.sieve_reflect)
        .add("sieve_exit", c.sieve_exit)
        .add("virtual", v);
    return j;
}

// 64-bit hash as 16 hex digits: JSON numbers above 2^53 do not survive most readers.
std::string hex64(std::uint64_t h) {
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
    return buf;
}

}  // namespace impulse::cli
