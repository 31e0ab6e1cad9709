#include "bench/bench_measure.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <thread>

#include "analysis/speed_fit.h"
#include "engine.h"
#include "run/simulate.h"

namespace impulse::cli {

Measured measure(const SceneDef& s, std::int64_t events, std::int64_t discard, MeasureOptions o) {
    const auto t0 = std::chrono::steady_clock::now();
    Engine e(s);
    // The scene's discard: `discard` collisions, then window by window until its time and
    // replacement criteria are met as well (as `impulse run` does).
    e.run(discard);
    for (std::int64_t done = discard;
         !discard_complete(s.run, disks_leave(s), done, e.time(), e.counts().sieve_exit, e.size()); done += s.analysis.window)
        e.run(s.analysis.window);
    MeasureConfig mc = measure_config(s);
    mc.impulses = true;
    mc.clusters = o.clusters;
    mc.expected_collisions = events;
    Measurements m(mc, e.size());
    std::vector<Observer*> observers{&m};
    std::unique_ptr<FlowObserver> flow;
    if (o.flow) {
        const double top = e.geometry().funnel_top;
        flow = std::make_unique<FlowObserver>(top + s.analysis.flow_window_bottom,
                                              top + s.analysis.flow_window_top);
        observers.push_back(flow.get());
    }
    const double t_start = e.time();
    const std::int64_t reg0 = e.counts().regularised;
    e.run(events, observers);
    Measured r;
    r.m = m.results();
    analysis::fit_speed_model(r.m);
    if (flow) r.flow = flow->flow_velocity();
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    r.sim_time = e.time() - t_start;
    r.collisions = events;
    r.regularised =
        static_cast<double>(e.counts().regularised - reg0) / static_cast<double>(events);
    return r;
}

SeedStats seed_stats(const std::vector<double>& v) {
    SeedStats s;
    s.n = static_cast<int>(v.size());
    if (v.empty()) {
        s.mean = s.sd = s.se = std::nan("");
        return s;
    }
    for (double x : v) s.mean += x;
    s.mean /= s.n;
    if (s.n < 2) {
        s.sd = s.se = std::nan("");
        return s;
    }
    double ss = 0;
    for (double x : v) ss += (x - s.mean) * (x - s.mean);
    s.sd = std::sqrt(ss / (s.n - 1));
    s.se = s.sd / std::sqrt(static_cast<double>(s.n));
    return s;
}

void run_jobs(std::size_t count, int threads, const std::function<void(std::size_t)>& job) {
    const int t =
        threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    std::atomic<std::size_t> next{0};
    auto worker = [&] {
        for (std::size_t k; (k = next++) < count;) job(k);
    };
    std::vector<std::thread> pool;
    for (int k = 0; k < std::min<int>(t, static_cast<int>(count)); ++k) pool.emplace_back(worker);
    for (auto& th : pool) th.join();
}

}  // namespace impulse::cli
