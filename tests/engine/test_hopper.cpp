// The paper's hopper: long-run invariants and determinism.
#include <catch2/catch.hpp>
#include <array>
#include <cmath>

#include "engine.h"
#include "observe/flow.h"
#include "worlds.h"

using namespace impulse;
using namespace impulse::test;

namespace {
// Counts the sieve exits and the time the observed windows span, apart from FlowObserver.
class ExitCounter final : public Observer {
public:
    void on_window(const Window& w) override {
        for (const auto& r : w.records) exits += r.kind == CollisionKind::SieveExit;
        time += w.t_end - w.t_begin;
    }
    long long exits = 0;
    double time = 0;
};
}  // namespace

TEST_CASE("the sieve reflects each arrival with probability p: the reflected fraction is binomial around p",
          "[hopper]") {
    // A draw per arrival, independent of the past, so the fraction's error is binomial whatever
    // the flow's correlations. A hopper open almost as wide as it is, with 100 disks, sends
    // most of its collisions to the sieve.
    for (double p : {0.4, 0.8}) {
        SceneDef s;
        s.hopper.opening = 18;
        s.hopper.sieve_reflect = p;
        s.particles.count = 100;
        REQUIRE_FALSE(validate(s));
        Engine eng(s);
        eng.run(300000);
        const double arrivals = static_cast<double>(eng.counts().sieve_reflect + eng.counts().sieve_exit);
        const double reflected = static_cast<double>(eng.counts().sieve_reflect) / arrivals;
        INFO("p = " << p << ": " << arrivals << " arrivals, reflected fraction " << reflected);
        REQUIRE(arrivals > 20000);
        CHECK(std::abs(reflected - p) < 4 * std::sqrt(p * (1 - p) / arrivals));
    }
}

// Right after a sieve exit the disk is re-injected at once (or waits, in no cell): with a window
// of one collision, its position at the window's end is where it was put.
class InjectionPlaces final : public Observer {
public:
    void on_window(const Window& w) override {
        for (const auto& r : w.records)
            if (r.kind == CollisionKind::SieveExit && !w.engine.parked(r.i)) {
                xs.push_back(w.engine.position(r.i).x());
                ys.push_back(w.engine.position(r.i).y());
            }
    }
    std::vector<double> xs, ys;
};

TEST_CASE("re-injected disks are placed uniformly along the injection line", "[hopper]") {
    SceneDef s;
    s.hopper.opening = 18;  // as wide open as the sieve test's: most collisions are sieve events
    s.particles.count = 100;
    s.analysis.window = 1;
    REQUIRE_FALSE(validate(s));
    Engine eng(s);
    eng.run(20000);
    InjectionPlaces places;
    eng.run(100000, {&places});
    const Geometry& g = eng.geometry();
    const double lo = g.inject_x_lo, hi = g.inject_x_hi, n = static_cast<double>(places.xs.size());
    REQUIRE(n > 2000);
    // Uniform on [lo, hi): mean (lo + hi)/2 with standard error (hi - lo)/sqrt(12 n), and every
    // quarter of the line holds a quarter of the places (binomial).
    double mean = 0;
    std::array<double, 4> quarter{};
    for (double x : places.xs) {
        CHECK(x >= lo);
        CHECK(x <= hi);
        mean += x / n;
        quarter[std::min(3, static_cast<int>(4 * (x - lo) / (hi - lo)))] += 1 / n;
    }
    INFO(n << " injections on [" << lo << ", " << hi << "]: mean x " << mean);
    CHECK(std::abs(mean - 0.5 * (lo + hi)) < 4 * (hi - lo) / std::sqrt(12 * n));
    for (double q : quarter) CHECK(std::abs(q - 0.25) < 4 * std::sqrt(0.25 * 0.75 / n));
    for (double y : places.ys) CHECK(y == g.inject_y);
}

TEST_CASE("hopper, 1e6 collisions: no overlap, nothing leaks, every disk back or waiting, it flows",
          "[hopper]") {
    SceneDef s;  // the paper's defaults
    REQUIRE_FALSE(validate(s));
    Engine eng(s);
    REQUIRE(eng.size() == 500);
    eng.run(150000);
    const Geometry& g = eng.geometry();
    FlowObserver flow(g.funnel_top + s.analysis.flow_window_bottom,
                      g.funnel_top + s.analysis.flow_window_top);
    ExitCounter count;
    const double t0 = eng.time();
    eng.run(850000, {&flow, &count});
    CHECK(eng.counts().collisions() == 1000000);
    CHECK(eng.size() == 500);
    CHECK(eng.max_overlap() < 1e-9);
    CHECK(eng.measure_overlap() < 1e-9);
    CHECK(eng.all_inside(1e-9));
    CHECK(eng.counts().sieve_exit > 0);
    // Every disk that left is back in the hopper or waiting for room on the injection line.
    long long waiting = 0;
    for (std::size_t i = 0; i < eng.size(); ++i) waiting += eng.parked(i);
    CHECK(eng.counts().injection == eng.counts().sieve_exit - waiting);
    CHECK(waiting < 10);  // with the exit velocity the line is rarely full
    const BlockedEstimate v = flow.flow_velocity();
    INFO("flow velocity " << v.value << " +- " << v.error << ", discharge "
                          << flow.discharge_rate());
    CHECK(v.value > 0);
    CHECK(v.value > 3 * v.error);
    // The reference: the 9 d opening's v_f = 1.0 sqrt(g d) (engine/scene.h; 0.976 +- 0.021 over
    // the 1.85e6 measured collisions of the default run, docs/statistics.md). Runs like this one
    // (8.5e5 measured) scatter by more than their own error bar: over seeds 1 to 16 the mean is
    // 0.983 and the standard deviation 0.048, against a mean reported error of 0.022 (seed 13:
    // 1.108; `impulse sweep --vary run.seed=1,...,16 --events 1000000 --set run.discard=150000
    // --set run.discard_replacements=0 --set output.movie=false`). A margin of 0.16 is 3.3 of
    // those standard deviations, so another trajectory of the same physics passes, and a v_f
    // off by 20% (0.2) fails.
    CHECK(v.value == Approx(0.98).margin(std::max(0.16, 4 * v.error)));
    CHECK(v.error < 0.05);
    // Q is the disks that left over the measured time: counted here record by record.
    REQUIRE(count.exits > 100);
    CHECK(flow.measured_time() == Approx(eng.time() - t0).epsilon(1e-12));
    CHECK(flow.discharge_rate() == Approx(static_cast<double>(count.exits) / count.time).epsilon(1e-12));
}

TEST_CASE("flow velocity and discharge rate: known answers on hand-built windows",
          "[hopper][flow]") {
    // Band [0, 10). State A: two disks in the band moving down at 1 and 3, one above it and one
    // below it moving up fast (outside the band: ignored), one on the band's top edge (y = 10:
    // outside, the band is half-open), one on its bottom edge (y = 0: inside, down at 5).
    // State B: one disk in the band moving down at 4. State C: the band is empty.
    // Windows: A for dt = 1, B for dt = 3, C for dt = 2 (no sample: the band is empty),
    // with 5, 3 and 4 sieve exits. v_f = (1 * mean(1, 3, 5) + 3 * 4) / (1 + 3) = 3.75 (without
    // the edge disk 3.5, with the top one 4, unweighted 3.5);
    // Q = (5 + 3 + 4) / (1 + 3 + 2) = 2.
    const SceneDef s = scene_with(0.0, 1.0, Regularise::None);
    const Geometry box = walled_box(-20, -40, 20, 40, 1.0, 1.0);
    const Engine a(s, box, {{0, 5}, {2, 8}, {4, 20}, {6, -5}, {8, 10}, {-2, 0}},
                   {{0, -1}, {0, -3}, {0, 9}, {0, 9}, {0, -7}, {0, -5}});
    const Engine b(s, box, {{0, 5}, {4, 20}}, {{0, -4}, {0, 5}});
    const Engine c(s, box, {{0, 15}, {4, -20}}, {{0, -4}, {0, 5}});
    auto records = [](int exits, int others) {
        std::vector<CollisionRecord> r;
        for (int k = 0; k < exits; ++k) r.push_back({0, 0, 0, CollisionKind::SieveExit, false, 0, 1});
        for (int k = 0; k < others; ++k) r.push_back({0, 0, 1, CollisionKind::Disk, false, 1, 1});
        return r;
    };
    const auto ra = records(5, 20), rb = records(3, 7), rc = records(4, 1);
    FlowObserver flow(0.0, 10.0);
    flow.on_window(Window{0, 0.0, 1.0, ra, a});
    flow.on_window(Window{25, 1.0, 4.0, rb, b});
    flow.on_window(Window{35, 4.0, 6.0, rc, c});
    CHECK(flow.flow_velocity().value == Approx(3.75).epsilon(1e-14));
    CHECK(flow.measured_time() == Approx(6.0).epsilon(1e-14));
    CHECK(flow.discharge_rate() == Approx(2.0).epsilon(1e-14));
}

TEST_CASE("flow velocity of disks crossing the band at a set speed without gravity",
          "[hopper][flow]") {
    // Five columns of disks 3 d apart moving straight down at speed v through the band
    // [0, 10) of a tall walled box, without gravity: they never meet, so every disk in the band
    // moves at -v. The collisions that make the windows are a sixth disk bouncing between the
    // side walls far below (it never reaches the band, and the columns never reach it).
    // Windows of one collision each; the band is empty in some. v_f = v exactly, Q = 0.
    for (double v : {0.5, 2.0}) {
        SceneDef s = scene_with(0.0, 1.0, Regularise::None);
        s.analysis.window = 1;
        std::vector<Vec2> pos{{-9, -190}}, vel{{5, 0}};
        for (int k = 0; k < 5; ++k) {
            pos.emplace_back(-6 + 3 * k, 15 + 15 * k);
            vel.emplace_back(0, -v);
        }
        Engine eng(s, walled_box(-10, -200, 10, 100, 1.0, 1.0), pos, vel);
        FlowObserver flow(0.0, 10.0);
        const double t_end = 120 / v;  // the last column reaches y = 75 - 120 = -45 at most
        std::int64_t collisions = 0;
        while (eng.time() < t_end) {
            eng.run(1, {&flow});
            ++collisions;
        }
        INFO("v = " << v << ", " << collisions << " collisions to t = " << eng.time());
        REQUIRE(collisions > 10);
        CHECK(eng.counts().collisions() == eng.counts().wall);
        CHECK(flow.flow_velocity().value == Approx(v).epsilon(1e-12));
        CHECK(flow.discharge_rate() == 0);
        CHECK(flow.measured_time() == Approx(eng.time()).epsilon(1e-12));
    }
}

TEST_CASE("determinism: the same seed gives the same final state, another seed does not",
          "[hopper]") {
    SceneDef s;
    auto final_hash = [](SceneDef sc) {
        Engine eng(sc);
        eng.run(100000);
        return eng.state_hash();
    };
    const auto a = final_hash(s), b = final_hash(s);
    CHECK(a == b);
    s.run.seed = 2;
    CHECK(final_hash(s) != a);
}

TEST_CASE("re-injection waits when the top is full, and the disk count never changes",
          "[hopper]") {
    // The injection line is covered by a row of touching disks at rest; one disk sits on the
    // open sieve (p = 0: it must leave). Its re-injection has to wait until the row has fallen
    // clear, about sqrt(2) time units later, retrying every 0.1.
    SceneDef s;
    s.hopper.sieve_reflect = 0.0;
    Geometry g = build_hopper(s);
    std::vector<Vec2> pos{{0.0, 0.5 + 1e-3}}, vel{{0.0, -1.0}};
    for (double x = g.inject_x_lo; x <= g.inject_x_hi + 1e-12; x += 1.0) {
        pos.emplace_back(x, g.inject_y);
        vel.emplace_back(0.0, 0.0);
    }
    Engine eng(s, g, pos, vel);
    eng.run(1);  // the exit
    CHECK(eng.counts().sieve_exit == 1);
    CHECK(eng.parked(0));
    CHECK(eng.counts().inject_retry >= 1);
    eng.run(200);
    CHECK(eng.counts().injection >= 1);
    CHECK(eng.counts().inject_retry >= 10);  // ~1.4 / 0.1 retries while the row was in the way
    CHECK(eng.size() == pos.size());
    CHECK(eng.measure_overlap() < 1e-9);
    CHECK(eng.all_inside());
}

TEST_CASE("a deposited pile: no overlaps, every disk inside and at rest on its supports",
          "[hopper]") {
    // Independent check of deposit_in_hopper: each disk must be in static equilibrium under
    // gravity, i.e. the upward direction lies within the cone of its contact normals (two
    // supports either side of the vertical, or one horizontal floor), and no two disks overlap.
    SceneDef s;
    const Geometry g = build_hopper(s);
    for (std::uint64_t seed : {1u, 2u, 3u}) {
        Random rng(seed);
        const Placement pl = deposit_in_hopper(g, s, rng);
        REQUIRE(pl.positions.size() == 500);
        const auto& p = pl.positions;
        double min_gap = 1e9, mean_y = 0;
        int unsupported = 0;
        for (std::size_t i = 0; i < p.size(); ++i) {
            std::vector<Vec2> normals;
            for (std::size_t j = 0; j < p.size(); ++j) {
                if (j == i) continue;
                const double dist = (p[i] - p[j]).norm();
                min_gap = std::min(min_gap, dist - 1.0);
                if (dist < 1.0 + 2e-3) normals.push_back((p[i] - p[j]) / dist);
            }
            for (const auto& w : g.walls) {
                const double dist = wall_distance(w, p[i]);
                min_gap = std::min(min_gap, 2 * (dist - 0.5));
                if (dist < 0.5 + 1e-3) normals.push_back(w.normal);
            }
            // At rest iff the upward direction is a non-negative combination of two of the
            // contact normals (a frictionless disk then has no way down).
            bool at_rest = false;
            for (std::size_t a = 0; a < normals.size() && !at_rest; ++a)
                for (std::size_t b = a; b < normals.size() && !at_rest; ++b) {
                    const Vec2 &na = normals[a], &nb = normals[b];
                    const double det = na.x() * nb.y() - na.y() * nb.x();
                    if (std::abs(det) < 1e-12) {
                        at_rest = na.y() > 1 - 1e-9;  // one normal straight up (a floor)
                        continue;
                    }
                    // up = alpha na + beta nb
                    const double alpha = -nb.x() / det, beta = na.x() / det;
                    at_rest = alpha >= -1e-12 && beta >= -1e-12;
                }
            if (!at_rest) ++unsupported;
            mean_y += p[i].y() / static_cast<double>(p.size());
        }
        // Denser than the start on a square lattice at 1.1 d (packing fraction 0.65): a random
        // deposit packs at about 0.8, so its mean height is clearly lower.
        double lattice_y = 0;
        for (const auto& r : place_in_hopper(g, s).positions) lattice_y += r.y() / 500.0;
        INFO("seed " << seed << ": smallest gap " << min_gap << ", mean height " << mean_y
                     << " (lattice " << lattice_y << "), " << unsupported << " not at rest");
        CHECK(min_gap > 5e-4);
        CHECK(min_gap < 2e-3);  // the pile is in contact (gaps of 1e-3 d), not a loose gas
        CHECK(unsupported == 0);
        CHECK(mean_y < 0.9 * lattice_y);
    }
}

namespace {
// Every window as it arrived: its numbering, its span and its records.
class WindowLog final : public Observer {
public:
    struct Seen {
        std::int64_t first_event;
        double t_begin, t_end;
        std::vector<CollisionRecord> records;
    };
    void on_window(const Window& w) override {
        seen.push_back({w.first_event, w.t_begin, w.t_end, {w.records.begin(), w.records.end()}});
    }
    std::vector<Seen> seen;
};
}  // namespace

TEST_CASE("windows: analysis.window collisions each, numbered from the start, a run's rest in a last short one",
          "[hopper]") {
    SceneDef s;
    s.analysis.window = 7;
    Engine eng(s);
    eng.run(1000);
    WindowLog log;
    const std::int64_t start = eng.counts().collisions();
    eng.run(30, {&log});  // 4 full windows and one of 2
    eng.run(12, {&log});  // a full one and one of 5: a run's windows do not straddle runs
    const std::vector<std::size_t> sizes{7, 7, 7, 7, 2, 7, 5};
    REQUIRE(log.seen.size() == sizes.size());
    std::int64_t next = start;
    double t = -1;
    for (std::size_t k = 0; k < sizes.size(); ++k) {
        const auto& w = log.seen[k];
        CHECK(w.records.size() == sizes[k]);
        CHECK(w.first_event == next);  // consecutive: no record lost or counted twice
        next += static_cast<std::int64_t>(w.records.size());
        CHECK(w.t_begin <= w.t_end);
        for (const auto& r : w.records) {
            CHECK(r.t >= t);  // in time order across windows
            CHECK(r.t >= w.t_begin);
            CHECK(r.t <= w.t_end);
            t = r.t;
        }
    }
    CHECK(next == eng.counts().collisions());
    CHECK(next - start == 42);
}
