// impulse_engine_driver: the engine alone, no observers, no files, for instruction counts under
// callgrind (stable on a shared machine where wall time is not) and for checking that two builds
// of the engine run the same event sequence.
//   impulse_engine_driver hopper|box [--n N] [--discard D] [--events E]
// Builds the scene (hopper: the paper's default; box: elastic disks, packing fraction 0.5, N
// disks), runs D collisions, then E collisions inside `measured_run`, and prints the event
// counts and the state hash. Under callgrind:
//   valgrind --tool=callgrind --toggle-collect=measured_run build/tools/impulse_engine_driver hopper
// counts only the E measured collisions; instructions per collision = Ir / E.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "engine.h"

// Outside any namespace and never inlined, so that callgrind's --toggle-collect can name it.
extern "C" __attribute__((noinline)) void measured_run(impulse::Engine* e, std::int64_t events) {
    e->run(events);
}

int main(int argc, char** argv) {
    using namespace impulse;
    if (argc < 2 || (std::strcmp(argv[1], "hopper") != 0 && std::strcmp(argv[1], "box") != 0)) {
        std::fprintf(stderr, "usage: %s hopper|box [--n N] [--discard D] [--events E]\n", argv[0]);
        return 2;
    }
    const bool box = std::strcmp(argv[1], "box") == 0;
    std::int64_t n = 4096, discard = box ? 100000 : 150000, events = 200000;
    for (int a = 2; a + 1 < argc; a += 2) {
        const std::int64_t v = std::strtoll(argv[a + 1], nullptr, 10);
        if (std::strcmp(argv[a], "--n") == 0) n = v;
        else if (std::strcmp(argv[a], "--discard") == 0) discard = v;
        else if (std::strcmp(argv[a], "--events") == 0) events = v;
        else {
            std::fprintf(stderr, "unknown option %s\n", argv[a]);
            return 2;
        }
    }
    SceneDef s;  // the paper's hopper, as `impulse bench events` runs it
    if (box) {   // as `impulse bench events` runs its boxes
        s.scene.kind = SceneKind::Box;
        s.particles.count = n;
        s.particles.packing_fraction = 0.5;
        s.physics.gravity = 0;
        s.physics.restitution = 1.0;
    }
    Engine e(s);
    e.run(discard);
    measured_run(&e, events);
    const EventCounts& c = e.counts();
    std::printf("collisions %lld disk %lld wall %lld sieve %lld cell %lld stale %lld graze %lld\n",
                static_cast<long long>(c.collisions()), static_cast<long long>(c.disk),
                static_cast<long long>(c.wall), static_cast<long long>(c.sieve_reflect + c.sieve_exit),
                static_cast<long long>(c.cell), static_cast<long long>(c.stale), static_cast<long long>(c.graze));
    std::printf("time %.17g hash %016llx\n", e.time(), static_cast<unsigned long long>(e.state_hash()));
    return 0;
}
