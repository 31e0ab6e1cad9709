// impulse_engine_driver: the engine alone, no observers, no files, for instruction counts under
// callgrind (stable on a shared machine where wall time is not) and for checking that two builds
// of the engine run the same event sequence.
//   impulse_engine_driver hopper|box [--n N] [--discard D] [--events E]
// Builds the scene (hopper: the paper's default; box: elastic disks, packing fraction 0.5, N
// disks), runs D collisions, then E collisions inside `measured_run`, and prints the event
// counts and the state hash. Under callgrind:
//   valgrind --tool=callgrind --toggle-collect=measured_run build/tools/impulse_engine_driver hopper
// counts only the E measured collisions; instructions per collision = Ir / E.
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <string>
#include <time.h>

#include "engine.h"

// Outside any namespace and never inlined, so that callgrind's --toggle-collect can name it.
extern "C" __attribute__((noinline)) void measured_run(impulse::Engine* e, std::int64_t events) {
    e->run(events);
}

static double thread_cpu_seconds() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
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
        // strtod, so that 1e6 means a million; anything left over after the number is refused.
        char* end = nullptr;
        const double parsed = std::strtod(argv[a + 1], &end);
        if (end == argv[a + 1] || *end != '\0' || !(parsed >= 0 && parsed <= 9e18) || parsed != std::floor(parsed)) {
            std::fprintf(stderr, "%s: not a whole number: %s\n", argv[a], argv[a + 1]);
            return 2;
        }
        const auto v = static_cast<std::int64_t>(parsed);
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
    // Wall time, and this thread's CPU time, which a loaded machine stretches far less (it still
    // shares the caches with whatever else runs).
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = thread_cpu_seconds();
    measured_run(&e, events);
    const double cpu = thread_cpu_seconds() - c0;
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const EventCounts& c = e.counts();
    std::printf("collisions %lld disk %lld wall %lld sieve %lld cell %lld stale %lld graze %lld\n",
                static_cast<long long>(c.collisions()), static_cast<long long>(c.disk),
                static_cast<long long>(c.wall), static_cast<long long>(c.sieve_reflect + c.sieve_exit),
                static_cast<long long>(c.cell), static_cast<long long>(c.stale), static_cast<long long>(c.graze));
    std::printf("rate %.0f collisions/s wall, %.0f collisions/s cpu (measured run)\n",
                static_cast<double>(events) / secs, static_cast<double>(events) / cpu);
    std::printf("time %.17g hash %016llx\n", e.time(), static_cast<unsigned long long>(e.state_hash()));
    return 0;
}
