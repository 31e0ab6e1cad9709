// The P(I) model against PHYSICS.md §5's illustrative table (v0 = 1, s = 0.4, v* = 1.6,
// mu = 0.9) and its own consistency (normalisation, mean).
#include <catch2/catch.hpp>
#include <cmath>

#include "model.h"

using namespace impulse;

TEST_CASE("speed distribution: normalised, C1 at v*", "[model]") {
    SpeedDistribution p;
    double sum = 0;
    const double h = 1e-4;
    for (double v = 0.5 * h; v < 30; v += h) sum += p.density(v) * h;
    CHECK(sum == Approx(1).epsilon(1e-6));
    const double e = 1e-7, vs = p.v_star;
    const double left = (std::log(p.density(vs - e)) - std::log(p.density(vs - 2 * e))) / e;
    const double right = (std::log(p.density(vs + 2 * e)) - std::log(p.density(vs + e))) / e;
    CHECK(left == Approx(right).epsilon(1e-4));
}

TEST_CASE("model P(i) is a normalised density with mean 1", "[model]") {
    for (ModelVariant v : {ModelVariant::A, ModelVariant::B, ModelVariant::C}) {
        ImpulseModel m(SpeedDistribution{}, 0.9, 10, v);
        double sum = 0, mean = 0;
        const double h = 1e-3;
        for (double i = 0.5 * h; i < 12; i += h) {
            sum += m.density(i) * h;
            mean += i * m.density(i) * h;
        }
        INFO("variant " << static_cast<int>(v));
        CHECK(sum == Approx(1).epsilon(2e-3));
        CHECK(mean == Approx(1).epsilon(2e-3));
    }
}

TEST_CASE("model ratio P(I_peak)/P(I_min) reproduces the table of PHYSICS.md §5", "[model]") {
    struct Row {
        double smax;
        double a, b;  // 0: none (monotone)
    };
    for (Row r : {Row{1, 21.60, 21.65}, Row{5, 19.42, 20.98}, Row{10, 14.48, 19.62},
                  Row{20, 2.70, 13.34}, Row{50, 0, 2.18}, Row{100, 0, 0.70}}) {
        INFO("S_max = " << r.smax);
        const auto ra = ImpulseModel(SpeedDistribution{}, 0.9, r.smax, ModelVariant::A).ratio();
        const auto rb = ImpulseModel(SpeedDistribution{}, 0.9, r.smax, ModelVariant::B).ratio();
        // The bin-averaged P(I_min) of the simulation gives the same to 3% (model.h).
        const auto rb_bin =
            ImpulseModel(SpeedDistribution{}, 0.9, r.smax, ModelVariant::B).ratio(0.0075, true);
        REQUIRE(rb_bin);
        CHECK(*rb_bin == Approx(r.b).epsilon(0.03));
        if (r.a > 0) {
            REQUIRE(ra);
            CHECK(*ra == Approx(r.a).epsilon(5e-3).margin(0.005));
        } else {
            CHECK_FALSE(ra);
        }
        REQUIRE(rb);
        CHECK(*rb == Approx(r.b).epsilon(5e-3).margin(0.005));  // the table has 2 decimals
    }
}

TEST_CASE("the speed-distribution fit recovers known parameters", "[model]") {
    // Expected counts of 2e5 samples in 0.02-wide bins, Poisson-rounded by a fixed generator.
    const SpeedDistribution truth{0.8, 0.3, 1.2};
    std::vector<double> centre, count;
    unsigned long long state = 7;
    for (double v = 0.01; v < 6; v += 0.02) {
        const double mean = 2e5 * 0.02 * truth.density(v);
        state = state * 6364136223846793005ULL + 1442695040888963407ULL;
        const double u = static_cast<double>(state >> 11) * 0x1.0p-53 - 0.5;
        centre.push_back(v);
        count.push_back(std::max(0.0, std::round(mean + u * std::sqrt(12 * mean))));
    }
    const SpeedDistribution fit = fit_speed_distribution(centre, count);
    CHECK(fit.v0 == Approx(truth.v0).margin(0.02));
    CHECK(fit.s == Approx(truth.s).margin(0.02));
    CHECK(fit.v_star == Approx(truth.v_star).margin(0.05));
}
