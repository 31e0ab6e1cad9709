// Blocked errors (observe/blocking.h) against closed forms: the standard error of the mean of
// independent samples, and of an AR(1) series x_k = rho x_{k-1} + e_k, whose mean has variance
// sigma_x^2 (1 + rho) / ((1 - rho) n) for n >> 1/(1 - rho). Each case is checked over many
// independent series, so the tolerance is on the average, not on one noisy estimate. The error
// reported is the largest level of the blocking curve with 8 blocks or more, an upper estimate on
// a plateau: on average between the exact error and a quarter above it (the more levels, the
// more above), never the naive error of correlated samples.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "observe/blocking.h"
#include "random.h"
#include "scene.h"

using namespace impulse;

namespace {

std::vector<double> ar1(Random& rng, std::size_t n, double rho) {
    std::vector<double> x(n);
    double v = rng.normal() / std::sqrt(1 - rho * rho);  // start in the stationary state
    for (auto& e : x) {
        v = rho * v + rng.normal();
        e = v;
    }
    return x;
}

}  // namespace

TEST_CASE("blocking: independent samples give sigma / sqrt(n) at the first level", "[blocking]") {
    Random rng(11);
    const std::size_t n = 4096;
    const std::vector<double> w(n, 1.0);
    double sum = 0;
    int plateaus = 0;
    for (int rep = 0; rep < 50; ++rep) {
        std::vector<double> x(n);
        for (auto& v : x) v = rng.normal();
        const BlockedEstimate e = blocked_mean(x, w);
        sum += e.error;
        plateaus += e.plateau;
    }
    // sigma = 1: the error of the mean of 4096 samples is 1/64.
    CHECK(sum / 50 >= 1.0 / 64);
    CHECK(sum / 50 <= 1.25 / 64);
    CHECK(plateaus >= 45);
}

TEST_CASE("blocking: in a run's 384 base blocks, independent samples give 9% above sigma / sqrt(n) on average", "[blocking]") {
    // The size the observers' blocks have (256 to 512): levels of 384 down to 12 blocks. The
    // largest of 6 noisy levels lies above the exact error by 9% on average (a Monte Carlo of the
    // rule with 400 series; 6% with only the levels of 16 blocks or more).
    Random rng(21);
    const std::size_t n = 384;
    const std::vector<double> w(n, 1.0);
    double sum = 0;
    for (int rep = 0; rep < 400; ++rep) {
        std::vector<double> x(n);
        for (auto& v : x) v = rng.normal();
        sum += blocked_mean(x, w).error;
    }
    const double mean_ratio = sum / 400 * std::sqrt(static_cast<double>(n));
    CHECK(mean_ratio == Approx(1.09).margin(0.04));
}

TEST_CASE("blocking: an AR(1) series gets the correlated error, not the naive one", "[blocking]") {
    Random rng(12);
    const double rho = 0.9;
    const std::size_t n = 1 << 16;
    const std::vector<double> w(n, 1.0);
    // sigma_x^2 = 1 / (1 - rho^2); Var(mean) = sigma_x^2 (1 + rho) / ((1 - rho) n).
    const double exact = std::sqrt(1 / (1 - rho * rho) * (1 + rho) / (1 - rho) / static_cast<double>(n));
    const double naive = std::sqrt(1 / (1 - rho * rho) / static_cast<double>(n));
    double sum = 0;
    int plateaus = 0;
    for (int rep = 0; rep < 30; ++rep) {
        const BlockedEstimate e = blocked_mean(ar1(rng, n, rho), w);
        sum += e.error;
        plateaus += e.plateau;
        CHECK(e.block_length >= 16);  // blocks longer than the correlation time (~19 samples)
    }
    INFO("exact " << exact << " naive " << naive << " blocked " << sum / 30);
    CHECK(sum / 30 >= 0.95 * exact);
    CHECK(sum / 30 <= 1.25 * exact);
    CHECK(plateaus >= 25);
}

TEST_CASE("blocking: a series too short for its correlation time says so", "[blocking]") {
    Random rng(13);
    // Correlation time ~1000 samples, 4096 samples: 16 blocks of 256 are far too short.
    const std::size_t n = 4096;
    const std::vector<double> w(n, 1.0);
    int plateaus = 0;
    for (int rep = 0; rep < 20; ++rep) plateaus += blocked_mean(ar1(rng, n, 0.999), w).plateau;
    CHECK(plateaus <= 4);
}

TEST_CASE("blocking: the jackknife carries a nonlinear estimator (a ratio of means)", "[blocking]") {
    // r = <a> / <b> with a, b independent, means 2 and 4, sigma 1: by the delta method the error
    // of r is r sqrt((1/2)^2 + (1/4)^2) / sqrt(n).
    Random rng(14);
    const std::size_t n = 8192;
    double sum = 0;
    for (int rep = 0; rep < 40; ++rep) {
        std::vector<double> s;
        for (std::size_t k = 0; k < n; ++k) {
            s.push_back(2 + rng.normal());
            s.push_back(4 + rng.normal());
        }
        const BlockedEstimate e = blocked_jackknife(s, 2, [](std::span<const double> v) { return v[0] / v[1]; });
        CHECK(e.value == Approx(0.5).epsilon(0.02));
        sum += e.error;
    }
    const double exact = 0.5 * std::sqrt(0.25 + 0.0625) / std::sqrt(static_cast<double>(n));
    CHECK(sum / 40 >= exact);
    CHECK(sum / 40 <= 1.25 * exact);
}

TEST_CASE("stationarity: halves agree for a stationary series and not across a step", "[blocking]") {
    Random rng(15);
    const std::size_t n = 8192;
    std::vector<double> steady, step;
    for (std::size_t k = 0; k < n; ++k) {
        const double x = rng.normal();
        steady.insert(steady.end(), {x, 1.0});
        step.insert(step.end(), {x + (k < n / 2 ? 0.0 : 0.2), 1.0});
    }
    const auto mean = [](std::span<const double> v) { return v[0] / v[1]; };
    const HalfComparison a = compare_halves(steady, 2, mean), b = compare_halves(step, 2, mean);
    CHECK(std::fabs(a.z) < 3);
    // 0.2 against an error of the difference of sqrt(2 / 4096) = 0.022: z ~ 9.
    CHECK(b.z > 6);
    CHECK(b.second.value - b.first.value == Approx(0.2).margin(0.07));
}

TEST_CASE("the discard ends when every criterion is met", "[blocking]") {
    RunDef r;
    r.discard = 1000;
    r.discard_time = 5;
    r.discard_replacements = 1.5;
    CHECK_FALSE(discard_complete(r, true, 999, 10, 1000, 500));
    CHECK_FALSE(discard_complete(r, true, 2000, 4.9, 1000, 500));
    CHECK_FALSE(discard_complete(r, true, 2000, 10, 749, 500));
    CHECK(discard_complete(r, true, 1000, 5, 750, 500));
    CHECK(discard_complete(r, false, 1000, 5, 0, 500));  // nothing leaves: replacements do not apply
}

TEST_CASE("blocking: a DoublingSeries is the series itself up to 512 samples, then blocks of 2^k with the same error") {
    // An AR(1) series of 4096 samples: as a DoublingSeries it ends as 256 blocks of 16, so its
    // levels are blocked_mean's from 16 samples up, the same partitions: the error agrees where
    // the plateau lies at 16 or more (the correlation time here is about 19 samples).
    Random rng(3);
    std::vector<double> x, w;
    impulse::DoublingSeries d, e;
    double y = 0;
    for (int k = 0; k < 4096; ++k) {
        y = 0.9 * y + rng.normal();
        x.push_back(y);
        w.push_back(1.0);
        d.add(y, 1.0);
        if (k < 500) e.add(y, 1.0);
    }
    const BlockedEstimate whole = blocked_mean(x, w), blocked = d.mean();
    CHECK(blocked.value == Approx(whole.value).epsilon(1e-12));
    CHECK(blocked.block_length % 16 == 0);
    CHECK(whole.block_length >= 16);
    if (whole.block_length >= 16) {
        CHECK(blocked.error == Approx(whole.error).epsilon(1e-9));
        CHECK(blocked.block_length == whole.block_length);
    }
    const std::vector<double> x500(x.begin(), x.begin() + 500), w500(500, 1.0);
    const BlockedEstimate a = blocked_mean(x500, w500), b = e.mean();
    CHECK(a.error == b.error);
    CHECK(a.value == b.value);
    CHECK(a.block_length == b.block_length);
}

TEST_CASE("blocking: a histogram bin's error from prefix sums is blocked_jackknife's ratio error, also when the last block takes the remainder",
          "[blocking]") {
    // The written-out form the streamed histograms use (one call per bin) against the general
    // jackknife on the same rows of (bin count, collisions), as whole numbers like real counts.
    // Row counts that are not powers of two make the last block of most levels longer.
    Random rng(7);
    const auto ratio = [](std::span<const double> s) { return s[1] > 0 ? s[0] / s[1] : std::nan(""); };
    for (std::size_t n : {8u, 13u, 300u, 384u, 511u, 512u}) {
        std::vector<double> sums(2 * n), pc(n + 1, 0.0), pm(n + 1, 0.0), theta;
        for (std::size_t b = 0; b < n; ++b) {
            const double m = std::floor(100 + 900 * rng.uniform());
            const double c = rng.uniform() < 0.1 ? 0.0 : std::floor(m * (0.02 + 0.2 * rng.uniform()));
            sums[2 * b] = c;
            sums[2 * b + 1] = m;
            pc[b + 1] = pc[b] + c;
            pm[b + 1] = pm[b] + m;
        }
        const BlockedEstimate e = blocked_jackknife(sums, 2, ratio);
        REQUIRE(e.value > 0);
        REQUIRE(e.error > 0);
        INFO("rows " << n << ", chosen level: blocks of " << e.block_length);
        CHECK(blocked_ratio_relative_error(pc.data(), pm.data(), n, theta) == Approx(e.error / e.value).epsilon(1e-12));
    }
    // Nothing in the bin, or no collisions: no error (the caller falls back to counting).
    std::vector<double> zero(9, 0.0), theta;
    CHECK(blocked_ratio_relative_error(zero.data(), zero.data(), 8, theta) == 0);
}
