// impulse_engine_driver: the engine alone, no files, for instruction counts under callgrind
// (stable on a shared machine where wall time is not) and for checking that two builds of the
// engine run the same event sequence.
//   impulse_engine_driver hopper|box [--n N] [--discard D] [--events E] [--observe 1]
// Builds the scene (hopper: the paper's default; box: elastic disks, packing fraction 0.5, N
// disks), runs D collisions, then E collisions inside `measured_run`, and prints the event
// counts and the state hash. --observe 1 attaches the observers of `impulse bench events`'
// hopper case (flow velocity, impulse record without clusters) to the measured collisions, and
// times their end-of-run results apart (the P(v) fit is the application's, not run here). Under
// callgrind:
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
#include <memory>
#include <vector>

#include "engine.h"
#include "hopper_observers.h"

// Outside any namespace and never inlined, so that callgrind's --toggle-collect can name it.
extern "C" __attribute__((noinline)) void measured_run(impulse::Engine* e, std::int64_t events,
                                                       const std::vector<impulse::Observer*>* observers) {
    if (observers)
        e->run(events, *observers);
    else
        e->run(events);
}

// FNV-1a over the bytes of every number the impulse record reports, so that two builds (or two
// ways of computing the end-of-run results) can be compared bit for bit with one line.
struct ResultsHash {
    std::uint64_t h = 1469598103934665603ull;
    void bytes(const void* p, std::size_t n) {
        const auto* c = static_cast<const unsigned char*>(p);
        for (std::size_t k = 0; k < n; ++k) h = (h ^ c[k]) * 1099511628211ull;
    }
    void num(double x) { bytes(&x, sizeof x); }
    void num(std::int64_t x) { bytes(&x, sizeof x); }
    void vec(const std::vector<double>& v) {
        for (double x : v) num(x);
    }
    void hist(const impulse::Histogram& x) {
        vec(x.centre);
        vec(x.count);
        vec(x.density);
        vec(x.error);
        num(x.samples);
    }
    void ratio(const impulse::Ratio& r) {
        for (double x : {r.value, r.error, r.i_peak, r.p_peak, r.p_min}) num(x);
        num(r.error_block);
        num(static_cast<std::int64_t>(r.error_plateau));
    }
    void estimate(const impulse::BlockedEstimate& e) {
        for (double x : {e.value, e.error}) num(x);
        for (std::int64_t x : {e.block_length, e.blocks, static_cast<std::int64_t>(e.plateau)}) num(x);
    }
    void halves(const impulse::HalfComparison& c) {
        estimate(c.first);
        estimate(c.second);
        num(c.z);
    }
};

static std::uint64_t results_hash(const impulse::MeasureResults& r) {
    ResultsHash h;
    h.num(r.disk_collisions);
    h.num(r.zero_impulses);
    h.num(r.mean_impulse);
    h.num(r.mean_impulse_error);
    for (const auto* x : {&r.p_all, &r.p_frequent, &r.p_rare, &r.p_mixed, &r.p_wall, &r.p_every, &r.speed_all,
                          &r.speed_rare_on_frequent})
        h.hist(*x);
    for (const auto* x : {&r.ratio, &r.ratio_frequent, &r.ratio_rare}) h.ratio(*x);
    for (const auto* x : {&r.mean_impulse_halves, &r.ratio_halves, &r.s_max_halves}) h.halves(*x);
    for (double x : r.fraction_below) h.num(x);
    for (double x : {r.small_slope, r.small_slope_error, r.mean_wall_impulse, r.tau_bar, r.frequent_fraction,
                     r.mean_cluster, r.s_max, r.s_max_error, r.cluster_aspect, r.mean_speed})
        h.num(x);
    for (std::int64_t x : r.cluster_count) h.num(x);
    h.num(r.aspect_clusters);
    h.num(static_cast<std::int64_t>(r.s_max_error_plateau));
    // The P(v) fit is the application's (not run here): its fields stay at their defaults.
    for (double x : {r.fit_v0, r.fit_s, r.fit_v_star}) h.num(x);
    h.num(static_cast<std::int64_t>(r.fit_on_rare_on_frequent));
    return h.h;
}

static double thread_cpu_seconds() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

int main(int argc, char** argv) {
    using namespace impulse;
    if (argc < 2 || (std::strcmp(argv[1], "hopper") != 0 && std::strcmp(argv[1], "box") != 0)) {
        std::fprintf(stderr, "usage: %s hopper|box [--n N] [--discard D] [--events E] [--observe 1]\n", argv[0]);
        return 2;
    }
    const bool box = std::strcmp(argv[1], "box") == 0;
    std::int64_t n = 4096, discard = box ? 100000 : 150000, events = 200000, observe = 0;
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
        else if (std::strcmp(argv[a], "--observe") == 0) observe = v;
        else {
            std::fprintf(stderr, "unknown option %s\n", argv[a]);
            return 2;
        }
    }
    if (box && observe) {
        std::fprintf(stderr, "--observe: the hopper's observers only (the flow band lies above its funnel)\n");
        return 2;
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
    std::unique_ptr<HopperObservers> hopper;
    std::vector<Observer*> observers;
    if (observe) {  // as bench events' hopper case sets them up
        hopper = std::make_unique<HopperObservers>(e, events);
        observers = {&hopper->flow, &hopper->impulses};
    }
    // Wall time, and this thread's CPU time, which a loaded machine stretches far less (it still
    // shares the caches with whatever else runs).
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = thread_cpu_seconds();
    measured_run(&e, events, observe ? &observers : nullptr);
    const double cpu = thread_cpu_seconds() - c0;
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (hopper) {
        const auto r0 = std::chrono::steady_clock::now();
        const MeasureResults m = hopper->impulses.results();
        std::printf("results %.1f ms, <I> %.17g, results hash %016llx\n",
                    1e3 * std::chrono::duration<double>(std::chrono::steady_clock::now() - r0).count(),
                    m.mean_impulse, static_cast<unsigned long long>(results_hash(m)));
    }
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
