// The paper's measurements against independent truth: the exact impulse distribution of an
// elastic gas (docs/physics.md §4b'), the primary impulses of a struck chain (§3.3), the S_max
// estimator on synthetic samples, and frequent/cluster labelling on hand-built sequences.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>

#include "observe/frequent.h"
#include "observe/histogram.h"
#include "observe/measurements.h"
#include "random.h"
#include "worlds.h"

using namespace impulse;
using namespace impulse::test;

TEST_CASE("elastic gas: P(I) = (I/2T) exp(-I^2/4T) and <I> = sqrt(pi T)", "[measure]") {
    SceneDef s;
    s.scene.kind = SceneKind::Box;
    s.particles.count = 2000;
    s.particles.packing_fraction = 0.2;
    s.physics.gravity = 0;
    s.physics.restitution = 1.0;
    Engine eng(s);
    eng.run(40000);
    MeasureConfig mc;
    mc.bins = Bins{false, 0, 4, 40};
    Measurements m(mc, eng.size());
    Recorder rec;
    eng.run(400000, {&m, &rec});
    const double T = eng.temperature();  // constant: elastic
    const MeasureResults r = m.results();
    // <I> = sqrt(pi m T) (m = 1); finite-N corrections at N = 2000 are ~0.03% (test_gas.cpp).
    CHECK(r.mean_impulse == Approx(std::sqrt(M_PI * T)).epsilon(3e-3));

    // Kolmogorov-Smirnov on the raw impulses against F(I) = 1 - exp(-I^2 / 4T). Consecutive
    // collisions share disks, so use every 10th collision to keep samples nearly independent;
    // 1.95 / sqrt(n) is the 0.1% critical value.
    std::vector<double> x;
    for (std::size_t k = 0; k < rec.records.size(); k += 10) x.push_back(rec.records[k].impulse);
    std::sort(x.begin(), x.end());
    double D = 0;
    const double n = static_cast<double>(x.size());
    for (std::size_t k = 0; k < x.size(); ++k) {
        const double F = 1 - std::exp(-x[k] * x[k] / (4 * T));
        const double kk = static_cast<double>(k);
        D = std::max({D, std::fabs(F - kk / n), std::fabs(F - (kk + 1) / n)});
    }
    INFO("KS D = " << D << " n = " << n);
    CHECK(D * std::sqrt(n) < 1.95);

    // The histogram pipeline (in units of <I>): density within 5 error bars of the exact one.
    const double mI = r.mean_impulse;
    int checked = 0;
    for (std::size_t k = 0; k < r.p_all.centre.size(); ++k) {
        if (r.p_all.count[k] < 200) continue;
        const double lo = r.p_all.bins.edge(static_cast<int>(k)) * mI;
        const double hi = r.p_all.bins.edge(static_cast<int>(k) + 1) * mI;
        const double exact = (std::exp(-lo * lo / (4 * T)) - std::exp(-hi * hi / (4 * T))) /
                             ((hi - lo) / mI);  // bin average of P(i)
        INFO("bin " << r.p_all.centre[k]);
        CHECK(std::fabs(r.p_all.density[k] - exact) < 5 * r.p_all.error[k] + 1e-3);
        ++checked;
    }
    CHECK(checked > 20);
    // Split parts add up to the whole.
    for (std::size_t k = 0; k < r.p_all.count.size(); ++k)
        CHECK(r.p_frequent.count[k] + r.p_rare.count[k] + r.p_mixed.count[k] == r.p_all.count[k]);

    // The small-impulse end: P(i) ~ i there (d log P / d log i = 1 - I^2 / 2T, within 0.002 of 1
    // below 3e-2 <I>), and the fraction below 1e-3 <I> is 1 - exp(-I^2/4T) = pi 1e-6 / 4 = 7.9e-7:
    // at most a handful of the 4e5 impulses; none is zero.
    INFO("small-impulse slope " << r.small_slope << " +- " << r.small_slope_error);
    CHECK(r.small_slope_error > 0);
    CHECK(r.small_slope_error < 0.2);
    CHECK(std::fabs(r.small_slope - 1) < 4 * r.small_slope_error);
    CHECK(r.fraction_below[0] < 1e-5);
    CHECK(r.fraction_below[3] == 0);
    // No walls: every collision's P(i) is the disk-disk one.
    for (std::size_t k = 0; k < r.p_all.count.size(); ++k) CHECK(r.p_every.density[k] == Approx(r.p_all.density[k]));
}

TEST_CASE("a resting chain struck by one disk: primary impulses q^k v", "[measure]") {
    const double mu = 0.9, q = 0.5 * (1 + mu), v = 1.0;
    for (int S : {3, 10, 20}) {
        // Disk 0 moves at v towards S resting disks, all gaps 0.5 d; no gravity; walls so far
        // away that every back-collision (closing speeds down to ~1e-4) happens before the
        // fastest disk reaches one.
        std::vector<Vec2> pos{{0, 0}}, vel{{v, 0}};
        for (int k = 1; k <= S; ++k) {
            pos.emplace_back(1.5 * k, 0);
            vel.emplace_back(0, 0);
        }
        SceneDef s = scene_with(0.0, mu, Regularise::None);
        Engine eng(s, walled_box(-1e5, -1.5, 1e5, 1.5, 1.0, 1.0), pos, vel);
        Recorder rec;
        std::vector<double> impulses;
        for (int n = 0; n < 100000; ++n) {
            rec.records.clear();
            eng.run(1, {&rec});
            if (rec.records.at(0).kind != CollisionKind::Disk) break;  // the chain has done
            impulses.push_back(rec.records[0].impulse);
        }
        INFO("S = " << S << ", " << impulses.size() << " collisions");
        // Every primary impulse q^k v is there, to roundoff; every other one is a small
        // secondary back-collision.
        for (int k = 1; k <= S; ++k) {
            const double want = std::pow(q, k) * v;
            const bool found = std::any_of(impulses.begin(), impulses.end(), [&](double I) {
                return std::fabs(I - want) < 1e-12 * want;
            });
            INFO("k = " << k);
            CHECK(found);
        }
        int secondary = 0;
        for (double I : impulses) {
            bool primary = false;
            for (int k = 1; k <= S; ++k) primary |= std::fabs(I - std::pow(q, k) * v) < 1e-12;
            if (!primary) {
                ++secondary;
                CHECK(I < 0.05 * v);
            }
        }
        if (S == 3) CHECK(secondary == 3);  // 0.00238, 0.00451, 0.00215 (docs/physics.md §3.3)
        if (S == 10) CHECK(impulses.size() == 55);
        if (S == 20) CHECK(impulses.size() == 210);
    }
}

TEST_CASE("S_max model: mean cluster size and the estimator", "[measure]") {
    // docs/physics.md §5: <S>(20) = 6.457; and for any S_max the closed form equals the series
    // <S> = sum exp(-S/S_max) / sum exp(-S/S_max)/S over S >= 1, summed here term by term.
    CHECK(mean_cluster_size(20) == Approx(6.457).epsilon(1e-3));
    for (double smax : {0.5, 3.0, 20.0, 80.0}) {
        double num = 0, den = 0;
        for (int S = 1; S < 100000; ++S) {
            num += std::exp(-S / smax);
            den += std::exp(-S / smax) / S;
        }
        INFO("S_max " << smax);
        CHECK(mean_cluster_size(smax) == Approx(num / den).epsilon(1e-12));
    }
    CHECK(smax_from_mean(mean_cluster_size(7.5)) == Approx(7.5).epsilon(1e-9));
    CHECK(smax_from_mean(1.0) == 0);
    // Synthetic samples from P(S) = exp(-S/S_max)/(S Z) by inverting the cumulative sum.
    for (double smax : {3.0, 20.0, 80.0}) {
        Random rng(42);
        std::vector<double> cdf;
        double z = -std::log1p(-std::exp(-1.0 / smax)), c = 0;
        for (int S = 1; S < 100000 && c < 1 - 1e-13; ++S) {
            c += std::exp(-S / smax) / (S * z);
            cdf.push_back(c);
        }
        const int n = 20000;
        double sum = 0, sum2 = 0;
        for (int k = 0; k < n; ++k) {
            const double u = rng.uniform();
            const double S = static_cast<double>(std::lower_bound(cdf.begin(), cdf.end(), u) - cdf.begin() + 1);
            sum += S;
            sum2 += S * S;
        }
        const double mean = sum / n, se = std::sqrt((sum2 / n - mean * mean) / n);
        const double est = smax_from_mean(mean);
        // Error of the estimate by mapping <S> +- 3 standard errors through the estimator.
        const double lo = smax_from_mean(mean - 3 * se), hi = smax_from_mean(mean + 3 * se);
        INFO("S_max " << smax << " estimated " << est << " in [" << lo << ", " << hi << "]");
        CHECK(smax >= lo);
        CHECK(smax <= hi);
    }
}

TEST_CASE("frequent colliders and clusters on a hand-built window", "[measure]") {
    // 8 disks; 100 collisions in a window of dt = 1 with tau_bar = 0.01: omega0 = 1/(50*0.01)
    // = 2 per unit time, so a disk is frequent with more than 2 collisions in the window.
    auto disk = [](std::uint32_t i, std::uint32_t j) {
        return CollisionRecord{0, i, j, CollisionKind::Disk, false, 1, 1};
    };
    auto wall = [](std::uint32_t i) {
        return CollisionRecord{0, i, 0, CollisionKind::Wall, false, 1, 1};
    };
    std::vector<CollisionRecord> w = {
        disk(0, 1), disk(1, 2), disk(0, 1), disk(1, 2), disk(2, 0),  // 0,1,2: 3,4,3 collisions
        disk(5, 6), disk(5, 6), disk(5, 6),                          // 5,6: 3 each
        disk(3, 4), wall(3), wall(7), wall(7),                       // 3: 2, 4: 1, 7: 2
        disk(2, 3),                                                  // 2 -> 4, 3 -> 3
    };
    const auto counts = collisions_per_disk(w, 8);
    CHECK(counts == std::vector<std::uint32_t>{3, 4, 4, 3, 1, 3, 3, 2});
    const auto f = classify_frequent(counts, 1.0, 0.01, 50);
    CHECK(f == std::vector<std::uint8_t>{1, 1, 1, 1, 0, 1, 1, 0});
    CHECK(attribute(disk(0, 1), f) == Attribution::Frequent);
    CHECK(attribute(disk(3, 4), f) == Attribution::Mixed);
    CHECK(attribute(wall(7), f) == Attribution::Rare);
    // Clusters: {0,1,2,3} (2-3 links 3 in) and {5,6}; 4 and 7 are rare.
    auto c = find_clusters(w, f);
    REQUIRE(c.size() == 2);
    CHECK(c[0] == std::vector<std::uint32_t>{0, 1, 2, 3});
    CHECK(c[1] == std::vector<std::uint32_t>{5, 6});
    // The contact-distance variant links by position instead: 0-1 and 1-2 touch (distance 1),
    // 3 is 1.2 away from 2 (beyond 1.1), 5-6 touch; 4 and 7 are rare and ignored even if close.
    std::vector<Vec2> pos = {{0, 0}, {1, 0}, {2, 0}, {3.2, 0}, {3.3, 0.5}, {10, 0}, {11, 0}, {10.5, 0.2}};
    auto cc = find_clusters_by_contact(pos, f, 1.1);
    REQUIRE(cc.size() == 3);
    CHECK(cc[0] == std::vector<std::uint32_t>{0, 1, 2});
    CHECK(cc[1] == std::vector<std::uint32_t>{3});
    CHECK(cc[2] == std::vector<std::uint32_t>{5, 6});
    // Linearity: disks on a line have aspect 0; a square has 1.
    CHECK(cluster_aspect({{0, 0}, {1, 0}, {2, 0}, {3, 0}}) == Approx(0).margin(1e-12));
    CHECK(cluster_aspect({{0, 0}, {1, 0}, {0, 1}, {1, 1}}) == Approx(1));
}

TEST_CASE("frequent by rate or by count: the two rules differ only in windows of unusual length",
          "[measure]") {
    // The same 13 collisions among 8 disks (counts 3,4,4,3,1,3,3,2) in a long window (dt = 10)
    // and then a short one (dt = 0.01); factor 5. tau_bar = elapsed time / collisions so far.
    // Window 1: tau_bar = 10/13, omega0 = 13/50 per unit time: by rate n_i > 2.6, the same as
    // by count (n_i > 13/5 = 2.6): 6 of 8 frequent. Window 2: tau_bar = 10.01/26: by rate
    // n_i > 0.01 * 26 / (5 * 10.01) = 0.0052, so all 8 are frequent; by count still n_i > 2.6.
    std::vector<CollisionRecord> rec;
    auto disk = [&](std::uint32_t i, std::uint32_t j) { rec.push_back({0, i, j, CollisionKind::Disk, false, 1, 1}); };
    auto wall = [&](std::uint32_t i) { rec.push_back({0, i, 0, CollisionKind::Wall, false, 1, 1}); };
    disk(0, 1), disk(1, 2), disk(0, 1), disk(1, 2), disk(2, 0), disk(5, 6), disk(5, 6), disk(5, 6);
    disk(3, 4), wall(3), wall(7), wall(7), disk(2, 3);
    SceneDef s;
    s.scene.kind = SceneKind::Box;
    s.particles.count = 8;
    s.particles.packing_fraction = 0.1;
    const Engine eng(s);
    for (bool by_count : {false, true}) {
        MeasureConfig mc;
        mc.frequent_factor = 5;
        mc.frequent_by_count = by_count;
        Measurements m(mc, 8);
        m.on_window(Window{0, 0.0, 10.0, rec, eng});
        m.on_window(Window{13, 10.0, 10.01, rec, eng});
        INFO((by_count ? "by count" : "by rate"));
        CHECK(m.results().frequent_fraction == Approx(by_count ? 0.75 : 0.875));
    }
}

TEST_CASE("fine histogram: below(x) counts the values under x, zeros included, whatever the order of the x",
          "[measure]") {
    // 3 zeros and 1000 values 1 + (k + 1/2) / 1000: below 1.25 and 1.5 (fine-bin edges, so no
    // bin is split) lie 253 and 503 of them; below 1.7777, 781 (the nearest value is 2e-4 away,
    // more than a fine bin, 2^-13 here, so at most one bin's share is split: within 1); x <= 0
    // has nothing below it, and everything lies below 3 and infinity.
    FineHistogram h(13, {Bins{false, 0, 4, 4}}, 4);
    h.place(1.0);
    for (int k = 0; k < 3; ++k) h.add(0.0);
    for (int k = 0; k < 1000; ++k) h.add(1 + (k + 0.5) / 1000);
    CHECK(h.total() == 1003);
    const std::vector<double> xs{-1, 0, 1.25, 1.5, 1.7777, 3, kInf};
    const std::vector<double> f = h.below(xs);
    CHECK(f[0] == 0);
    CHECK(f[1] == 0);
    CHECK(f[2] == 253);
    CHECK(f[3] == 503);
    CHECK(f[4] == Approx(781).margin(1));
    CHECK(f[5] == 1003);
    CHECK(f[6] == 1003);
    const std::vector<double> reversed(xs.rbegin(), xs.rend());
    const std::vector<double> g = h.below(reversed);
    for (std::size_t k = 0; k < xs.size(); ++k) CHECK(g[xs.size() - 1 - k] == f[k]);
    // sum_log over [1.25, 1.5): the 250 values' logs, each at its fine bin's log-centre, so each
    // within half a bin's relative width (2^-14) of its own log.
    double exact = 0;
    for (int k = 250; k < 500; ++k) exact += std::log(1 + (k + 0.5) / 1000);
    CHECK(h.sum_log(1.25, 1.5) == Approx(exact).margin(250 * std::ldexp(1.0, -14)));
    CHECK(h.sum_log(1.5, 1.25) == 0);
}

TEST_CASE("ratio P(I_peak)/P(I_min) on a known distribution", "[measure]") {
    // i uniform on [0, 2): P = 1/2 everywhere, so the ratio is 1; i = sqrt(u) * 2 has
    // P(i) = i / 2 on [0, 2): P(0.0075) = 0.00375 and the peak is at the top bin, 0.995 ->
    // ratio ~ 0.995 / 0.00375 = 265.
    // Each within a few of its own (independent-sample) errors, about 0.04 for the flat ratio,
    // so a ratio 20% off fails. The flat ratio is biased upwards: its peak is the densest of
    // some hundred equally likely bins, the largest of their counting noise (here 1.11, 2.7
    // errors up), so it is allowed 5 errors above 1 and 2 below. The ramp's I_min bin holds
    // few samples (P is small there), so it gets 4e6 of them.
    Random rng(5);
    std::vector<double> flat, ramp;
    for (int k = 0; k < 400000; ++k) flat.push_back(2 * rng.uniform());
    for (int k = 0; k < 4000000; ++k) ramp.push_back(2 * std::sqrt(rng.uniform()));
    const Ratio a = ratio_peak_min(flat, 0.0075);
    INFO("flat: " << a.value << " +- " << a.error);
    CHECK(a.error > 0);
    CHECK(a.error < 0.1);
    CHECK(a.value > 1.0 - 2 * a.error);
    CHECK(a.value < 1.0 + 5 * a.error);
    const Ratio b = ratio_peak_min(ramp, 0.0075);
    INFO("ramp: " << b.value << " +- " << b.error << ", P(I_min) " << b.p_min);
    CHECK(b.i_peak == Approx(1.99).margin(0.05));
    CHECK(b.error > 0);
    CHECK(b.error < 0.2 * b.value);
    CHECK(std::abs(b.value - 0.995 / 0.00375) < 4 * b.error);
    CHECK(b.value == Approx(0.995 / 0.00375).epsilon(0.3));  // 2.4 of its errors: as tight as before, now 10x the samples
    CHECK(b.p_min == Approx(0.00375).epsilon(0.3));
}

TEST_CASE("ratio P(I_peak)/P(I_min) on samples from a known P(i): a 5% bias fails", "[measure]") {
    // P(i) = 0.98 * (uniform on [0, 2)) + 0.02 * (uniform on [1.002, 1.018)): the spike lies
    // inside the peak-search bin [1.00, 1.02), whose density is 0.49 + 0.02 / 0.02 = 1.49, every
    // other bin's 0.49; P(I_min) on [0.005, 0.01) is 0.49. Ratio = 1.49 / 0.49 = 3.0408.
    // 8e6 samples: about 19600 in the I_min bin and 238000 in the peak bin, a relative error of
    // 0.74%; the tolerance of 2.5% is 3.4 of it, and a 5% bias is 6.8 of it. Seed fixed.
    Random rng(2026);
    const int n = 8000000;
    std::vector<double> x;
    x.reserve(n);
    for (int k = 0; k < n; ++k) {
        const bool spike = rng.uniform() < 0.02;
        x.push_back(spike ? 1.002 + 0.016 * rng.uniform() : 2 * rng.uniform());
    }
    const Ratio r = ratio_peak_min(x, 0.0075);
    const double exact = 1.49 / 0.49;
    CHECK(r.i_peak == Approx(1.01).epsilon(1e-12));
    CHECK(r.p_min == Approx(0.49).epsilon(0.025));
    CHECK(r.p_peak == Approx(1.49).epsilon(0.01));
    CHECK(r.value == Approx(exact).epsilon(0.025));
    // Independent samples: the blocked error is the counting error of the two bins.
    const double counting = exact * std::sqrt(1 / (n * 0.005 * 0.49) + 1 / (n * 0.02 * 1.49));
    INFO("ratio " << r.value << " +- " << r.error << ", counting error " << counting);
    CHECK(r.error > 0.7 * counting);
    CHECK(r.error < 1.5 * counting);
}

TEST_CASE("ratio: the I_min bin runs from 2/3 to 4/3 of i_min: samples just inside it count, just outside do not",
          "[measure]") {
    // 1000 samples in the peak bin [1.00, 1.02), 10 each at 0.00501 and 0.00999 (inside
    // [0.005, 0.01)), 10 each at 0.00499 and 0.01001 (outside). N = 1040: P(I_min) = 20 / (N *
    // 0.005), P(I_peak) = 1000 / (N * 0.02), ratio = 50 * 0.25 = 12.5 exactly.
    std::vector<double> x(1000, 1.01);
    for (double v : {0.00501, 0.00999, 0.00499, 0.01001}) x.insert(x.end(), 10, v);
    const Ratio r = ratio_peak_min(x, 0.0075);
    CHECK(r.p_min == Approx(20.0 / (1040 * 0.005)).epsilon(1e-12));
    CHECK(r.p_peak == Approx(1000.0 / (1040 * 0.02)).epsilon(1e-12));
    CHECK(r.i_peak == Approx(1.01).epsilon(1e-12));
    CHECK(r.value == Approx(12.5).epsilon(1e-12));
}

namespace {

// Disk-disk collisions fed to m in windows of 1000, one per impulse and approach speed given,
// 1e-3 time units apart, among 1000 disks of a box (the windows' engine, whose disks no
// measurement here reads).
void feed_disk_collisions(Measurements& m, const std::vector<double>& impulse, const std::vector<double>& speed) {
    REQUIRE(impulse.size() == speed.size());
    REQUIRE(impulse.size() % 1000 == 0);
    SceneDef scene;
    scene.scene.kind = SceneKind::Box;
    scene.particles.count = 1000;
    scene.physics.gravity = 0;
    const Engine eng(scene);
    std::vector<CollisionRecord> records(1000);
    double t = 0;
    for (std::size_t k = 0; k < impulse.size(); k += records.size()) {
        for (std::size_t r = 0; r < records.size(); ++r)
            records[r] = {t += 1e-3, static_cast<std::uint32_t>(r), static_cast<std::uint32_t>((r * 7 + 1) % 1000),
                          CollisionKind::Disk, false, impulse[k + r], speed[k + r]};
        m.on_window({static_cast<std::int64_t>(k), t - 1, t, records, eng});
    }
}

}  // namespace

TEST_CASE("streamed ratio: the I_min bin runs from 2/3 to 4/3 of i_min, past the warm-up, and its error is the "
          "counting error", "[measure]") {
    // As the test above, but with enough collisions (105000 > Measurements::kWarmup) that the
    // ratio comes from the fine histograms (the value) and the base blocks (its error). In units
    // of <I>: 100000 samples at 1.01 (the peak bin [1.00, 1.02)), 1000 each at 0.0052 and 0.0098
    // (inside [0.005, 0.01)), 1000 each at 0.0048 and 0.0102 (outside) and 1000 at 3.97, which
    // makes <I> exactly 1. Ratio = (100000 / 0.02) / (2000 / 0.005) = 12.5, and for independent
    // samples its relative error is sqrt(1/100000 + 1/2000) (the two counts' counting errors).
    // The samples sit 2% (upper edge) and 4% (lower edge) from the bin's edges, far more than the
    // provisional units of the blocks (the warm-up's mean, 0.03% off here) or a fine bin; moving
    // the lower edge by 4% or the upper by 2% moves samples in or out.
    std::vector<double> x(100000, 1.01);
    for (double v : {0.0052, 0.0098, 0.0048, 0.0102, 3.97}) x.insert(x.end(), 1000, v);
    Random rng(5);
    for (std::size_t k = x.size() - 1; k > 0; --k)  // Fisher-Yates: the blocks see a stationary mix
        std::swap(x[k], x[static_cast<std::size_t>(rng.uniform() * static_cast<double>(k + 1))]);
    MeasureConfig mc;
    mc.clusters = false;
    Measurements m(mc, 1000);
    feed_disk_collisions(m, x, std::vector<double>(x.size(), 1.0));
    const MeasureResults res = m.results();
    REQUIRE(res.disk_collisions == static_cast<std::int64_t>(x.size()));
    REQUIRE(res.disk_collisions > Measurements::kWarmup);
    REQUIRE(res.mean_impulse == Approx(1).epsilon(1e-9));  // up to the rounding of the sum
    CHECK(res.ratio.i_peak == Approx(1.01).epsilon(1e-12));
    CHECK(res.ratio.p_min == Approx(2000.0 / (105000 * 0.005)).epsilon(1e-9));
    CHECK(res.ratio.value == Approx(12.5).epsilon(1e-9));
    const double counting = 12.5 * std::sqrt(1.0 / 100000 + 1.0 / 2000);
    INFO("blocked error " << res.ratio.error << ", counting error " << counting);
    CHECK(res.ratio.error / counting >= 0.8);
    CHECK(res.ratio.error / counting <= 1.25);
}

TEST_CASE("frequent colliders at the default factor 50: a disk with 22 of 1000 collisions is frequent, 18 is not",
          "[measure]") {
    // One window of K = 1000 collisions lasting dt = 1: tau_bar = 1e-3, omega0 = 1/(50 tau_bar)
    // = 20 per unit time, so a disk is frequent with more than 20 collisions (K/50); factor 40
    // would need more than 25 (K/40), factor 60 more than 16.7. Disk 0: 22 wall collisions,
    // disk 1: 18; the other 960 collisions are pairs among disks 2..499 (about 4 each).
    // Exactly one of 500 disks is frequent. The default comes from the scene as a run takes it
    // (SceneDef) and from the measurement's own configuration.
    const int N = 500;
    std::vector<CollisionRecord> rec;
    for (int k = 0; k < 22; ++k) rec.push_back({0, 0, 0, CollisionKind::Wall, false, 1, 1});
    for (int k = 0; k < 18; ++k) rec.push_back({0, 1, 0, CollisionKind::Wall, false, 1, 1});
    for (std::uint32_t k = 0; rec.size() < 1000; ++k) {
        const std::uint32_t i = 2 + k % (N - 2), j = 2 + (k + 1) % (N - 2);
        rec.push_back({0, i, j, CollisionKind::Disk, false, 1, 1});
    }
    const auto counts = collisions_per_disk(rec, N);
    REQUIRE(counts[0] == 22);
    REQUIRE(counts[1] == 18);
    REQUIRE(*std::max_element(counts.begin() + 2, counts.end()) <= 5);
    SceneDef s;
    s.scene.kind = SceneKind::Box;
    s.particles.count = N;
    s.particles.packing_fraction = 0.1;
    const Engine eng(s);
    CHECK(SceneDef{}.analysis.frequent_factor == 50);
    for (double factor : {MeasureConfig{}.frequent_factor, SceneDef{}.analysis.frequent_factor}) {
        MeasureConfig mc;
        mc.frequent_factor = factor;
        Measurements m(mc, N);
        m.on_window(Window{0, 0.0, 1.0, rec, eng});
        INFO("factor " << factor);
        CHECK(m.results().tau_bar == Approx(1e-3).epsilon(1e-12));
        CHECK(m.results().frequent_fraction == Approx(1.0 / N).epsilon(1e-12));
    }
    // The same window by count (n_i > K / factor) gives the same disk.
    MeasureConfig by_count;
    by_count.frequent_by_count = true;
    Measurements m(by_count, N);
    m.on_window(Window{0, 0.0, 1.0, rec, eng});
    CHECK(m.results().frequent_fraction == Approx(1.0 / N).epsilon(1e-12));
}

TEST_CASE("streamed statistics against the exact per-sample computation and the closed form (exponential impulses)",
          "[measure]") {
    // 2e6 disk-disk impulses, exponential with mean 1/2, one in 997 exactly 0, fed in windows of
    // 1000 past the warm-up (Measurements::kWarmup), so that everything comes from the fine
    // histograms and the base blocks. Exact: counts, <I>, zero impulses. Rebinned: a fine bin
    // (relative width <= 2^-13) that a reported edge splits is shared in proportion, so a bin's
    // count can be off by at most the samples within 2^-13 (relative) of its two edges: that,
    // counted on the samples themselves, is the tolerance.
    MeasureConfig mc;
    mc.clusters = false;
    mc.bins = Bins{false, 0, 8, 400};
    Measurements m(mc, 1000);
    Random rng(11);
    const std::int64_t n = 2000000;
    std::vector<double> impulse, speed;
    impulse.reserve(n);
    speed.reserve(n);
    std::int64_t zeros = 0;
    double sum = 0;
    for (std::int64_t e = 0; e < n; ++e) {
        const double I = e % 997 == 0 ? 0.0 : -0.5 * std::log(1 - rng.uniform());
        zeros += I == 0;
        sum += I;
        impulse.push_back(I);
        speed.push_back(2 * rng.uniform());
    }
    feed_disk_collisions(m, impulse, speed);
    const MeasureResults res = m.results();
    CHECK(res.disk_collisions == n);
    CHECK(res.zero_impulses == zeros);
    CHECK(res.mean_impulse == Approx(sum / static_cast<double>(n)).epsilon(1e-13));
    CHECK(res.mean_impulse == Approx(0.5 * (1 - static_cast<double>(zeros) / n)).epsilon(4 * 1.0 / std::sqrt(n)));
    CHECK(res.mean_impulse_error == Approx(res.mean_impulse / std::sqrt(static_cast<double>(n))).epsilon(0.3));
    CHECK(res.fraction_below[3] == Approx(static_cast<double>(zeros) / n).epsilon(1e-12));

    // The exact computation: every sample in units of <I>, as when all were kept.
    const double mean = res.mean_impulse;
    std::vector<double> i;
    for (double I : impulse)
        if (I / mean >= 1e-12) i.push_back(I / mean);
    const double nonzero = static_cast<double>(i.size());
    const Histogram exact = histogram(i, mc.bins, nonzero);
    const double edge_window = std::ldexp(1.0, -13);
    std::vector<double> sorted = i;
    std::sort(sorted.begin(), sorted.end());
    auto near = [&](double x) {  // samples within edge_window (relative) of x
        return static_cast<double>(std::upper_bound(sorted.begin(), sorted.end(), x * (1 + edge_window)) -
                                   std::lower_bound(sorted.begin(), sorted.end(), x * (1 - edge_window)));
    };
    double worst = 0, worst_closed = 0, error_ratio_sum = 0;
    int error_bins = 0;
    for (int k = 0; k < mc.bins.count; ++k) {
        const double a = mc.bins.edge(k), b = mc.bins.edge(k + 1), w = b - a;
        const double tol = (near(a) + near(b)) / (nonzero * w) + 1e-12;
        CHECK(std::fabs(res.p_all.density[k] - exact.density[k]) <= tol);
        worst = std::max(worst, std::fabs(res.p_all.count[k] - exact.count[k]));
        // Against the closed form: P(i) = e^-i, bin-averaged, within 5 counting errors.
        const double closed = (std::exp(-a) - std::exp(-b)) / w;
        if (exact.count[k] >= 100) {
            const double sigma = std::sqrt(exact.count[k]) / (nonzero * w);
            CHECK(std::fabs(res.p_all.density[k] - closed) < 5 * sigma + 2e-3 * closed);
            worst_closed = std::max(worst_closed, std::fabs(res.p_all.density[k] - closed) / sigma);
            // Independent samples: the blocked error is the counting error, from above (the largest
            // level of the blocking curve, observe/blocking.h): within its own spread per bin, and
            // on average over the bins between the counting error and a quarter above it.
            if (exact.count[k] >= 1000) {
                CHECK(res.p_all.error[k] / sigma >= 0.6);
                CHECK(res.p_all.error[k] / sigma <= 1.8);
                error_ratio_sum += res.p_all.error[k] / sigma;
                ++error_bins;
            }
        }
    }
    INFO("largest count difference " << worst << ", largest |P - closed form| / sigma " << worst_closed);
    CHECK(worst <= 20);
    REQUIRE(error_bins >= 10);
    INFO("mean blocked error / counting error over " << error_bins << " bins: " << error_ratio_sum / error_bins);
    CHECK(error_ratio_sum / error_bins >= 0.95);
    CHECK(error_ratio_sum / error_bins <= 1.25);
    // The ratio: P(I_peak) at [0, 0.02) (the largest density above I_min), P(I_min) on [0.005, 0.01).
    const Ratio r = ratio_peak_min(i, mc.i_min);
    const double tol = r.value * ((near(0.005) + near(0.01)) / (r.p_min * nonzero * 0.005) +
                                  (near(0.02) + near(1e-12)) / (r.p_peak * nonzero * 0.02));
    CHECK(res.ratio.value == Approx(r.value).margin(tol + 1e-12));
    CHECK(res.ratio.i_peak == r.i_peak);
    const double closed = ((1 - std::exp(-0.02)) / 0.02) / ((std::exp(-0.005) - std::exp(-0.01)) / 0.005);
    CHECK(res.ratio.value == Approx(closed).epsilon(0.05));
    CHECK(res.ratio.error == Approx(r.error).epsilon(0.35));
    // Speeds uniform on [0, 2): mean 1, P(v) = 1/2 below 2.
    CHECK(res.mean_speed == Approx(1).epsilon(0.003));
    for (int k = 0; k < 45; ++k) CHECK(res.speed_all.density[k] == Approx(0.5).epsilon(0.05));
}
