// The P(I) model against docs/physics.md §5's illustrative table (v0 = 1, s = 0.4, v* = 1.6,
// mu = 0.9) and its own consistency (normalisation, mean).
#include <catch2/catch.hpp>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "analysis/model.h"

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

TEST_CASE("model ratio P(I_peak)/P(I_min) reproduces the table of docs/physics.md §5", "[model]") {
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

// ---- Tabulated (measured) speed distributions.

namespace {
// Rayleigh P(v) = v exp(-v^2/2): vanishes linearly at 0 like a flux-weighted speed density.
double rayleigh(double v) { return v > 0 ? v * std::exp(-0.5 * v * v) : 0.0; }
// Its exact histogram: expected counts of n samples in `bins` bins of width w from 0.
void rayleigh_histogram(double n, int bins, double w, std::vector<double>& centre, std::vector<double>& count) {
    for (int k = 0; k < bins; ++k) {
        const double a = k * w, b = a + w;
        centre.push_back(a + 0.5 * w);
        count.push_back(n * (std::exp(-0.5 * a * a) - std::exp(-0.5 * b * b)));
    }
}
}  // namespace

TEST_CASE("tabulated P(v) from a histogram: normalised, linear through the origin, exact mean", "[model]") {
    std::vector<double> centre, count;
    rayleigh_histogram(1e6, 200, 0.04, centre, count);
    const TabulatedSpeed t = TabulatedSpeed::from_histogram(centre, count);
    double sum = 0, mean = 0;
    const double h = 1e-5;
    for (double v = 0.5 * h; v < 9; v += h) {
        sum += t.density(v) * h;
        mean += v * t.density(v) * h;
    }
    CHECK(sum == Approx(1).epsilon(1e-6));
    CHECK(t.mean() == Approx(mean).epsilon(1e-6));
    CHECK(t.mean() == Approx(std::sqrt(M_PI / 2)).epsilon(1e-3));  // Rayleigh's
    // 0 at v = 0 and linear up to the first centre: P(v)/v constant there.
    CHECK(t.density(0) == 0);
    const double slope = t.density(centre[0]) / centre[0];
    for (double f : {0.01, 0.25, 0.5, 0.99}) CHECK(t.density(f * centre[0]) / (f * centre[0]) == Approx(slope).epsilon(1e-9));
    CHECK(slope == Approx(1).epsilon(0.01));  // Rayleigh: P(v) ~ v near 0
    // At the centres, the bins' densities (up to the 1e-3 renormalisation).
    for (int k : {0, 10, 50, 100}) CHECK(t.density(centre[k]) == Approx(count[k] / (1e6 * 0.04)).epsilon(2e-3));
    CHECK(t.density(-1) == 0);
    CHECK(t.density(t.v_max() + 1e-9) == 0);
    // Bad histograms are refused.
    CHECK_THROWS_AS(TabulatedSpeed::from_histogram({0.5}, {1}), std::invalid_argument);
    CHECK_THROWS_AS(TabulatedSpeed::from_histogram({0.5, 1.5, 3.5}, {1, 1, 1}), std::invalid_argument);
    CHECK_THROWS_AS(TabulatedSpeed::from_histogram({0.5, 1.5}, {0, 0}), std::invalid_argument);
    CHECK_THROWS_AS(TabulatedSpeed::from_histogram({-0.5, 0.5}, {1, 1}), std::invalid_argument);
}

TEST_CASE("the parametric P(v) sampled into a table gives the parametric model's ratios", "[model]") {
    // An independent check of the table path: the table on a 2e4-interval grid reproduces the
    // closed-form P_v's ratios within 0.01% (they differ by 3e-6: the grid's interpolation).
    const SpeedDistribution p;
    const TabulatedSpeed t = TabulatedSpeed::sample([&](double v) { return p.density(v); },
                                                    p.v_star + 60 * p.lambda(), 20000);
    CHECK(t.mean() == Approx(p.mean()).epsilon(1e-6));
    for (double smax : {1.0, 5.0, 10.0, 20.0}) {
        for (ModelVariant v : {ModelVariant::A, ModelVariant::B, ModelVariant::C}) {
            INFO("S_max = " << smax << ", variant " << static_cast<int>(v));
            const auto a = ImpulseModel(p, 0.9, smax, v).ratio();
            const auto b = ImpulseModel(t, 0.9, smax, v).ratio();
            REQUIRE(a.has_value() == b.has_value());
            if (a) CHECK(*b == Approx(*a).epsilon(1e-4));
        }
    }
}

TEST_CASE("a measured Rayleigh P(v) with S_max = 0.2: P(i) is the single-disk closed form", "[model]") {
    // S_max = 0.2: P(S = 2)/P(S = 1) = exp(-5)/2, so nearly every hit is on one disk and
    // P(I) = P_v(I/q)/q with <I> = q <v>, <v> = sqrt(pi/2): P(i) = c x exp(-x^2/2) with
    // c = x/i = sqrt(pi/2). The clusters of two and more (weight ~exp(-5)) and the table's
    // interpolation move it by less than 0.1% for i <= 2.5 (measured: 1e-4; 8e-4 at i = 3.5).
    std::vector<double> centre, count;
    rayleigh_histogram(1e7, 400, 0.02, centre, count);
    const TabulatedSpeed t = TabulatedSpeed::from_histogram(centre, count);
    const double c = std::sqrt(M_PI / 2);
    for (ModelVariant v : {ModelVariant::A, ModelVariant::B, ModelVariant::C}) {
        const ImpulseModel m(t, 0.9, 0.2, v);
        CHECK(m.mean_impulse() == Approx(0.95 * c).epsilon(1e-3));
        for (double i : {0.02, 0.1, 0.3, 0.7, 1.0, 1.5, 2.0, 2.5}) {
            INFO("variant " << static_cast<int>(v) << ", i = " << i);
            const double x = c * i;
            CHECK(m.density(i) == Approx(c * x * std::exp(-0.5 * x * x)).epsilon(1e-3));
        }
        // The model's ratio is the closed form's, P(i_peak)/P(i_min) with i_peak = 1/c.
        const double closed = std::exp(-0.5) / (c * 0.0075 * std::exp(-0.5 * c * c * 0.0075 * 0.0075));
        const auto r = m.ratio();
        REQUIRE(r);
        CHECK(*r == Approx(closed).epsilon(1e-3));
    }
}

TEST_CASE("chi^2 of a P(v) against a histogram: about 1 per dof for the truth, large for a wrong form", "[model]") {
    const SpeedDistribution truth{0.8, 0.3, 1.2};
    std::vector<double> centre, count;
    unsigned long long state = 11;
    for (double v = 0.01; v < 6; v += 0.02) {
        const double mean = 2e5 * 0.02 * truth.density(v);
        state = state * 6364136223846793005ULL + 1442695040888963407ULL;
        const double u = static_cast<double>(state >> 11) * 0x1.0p-53 - 0.5;
        centre.push_back(v);
        count.push_back(std::max(0.0, std::round(mean + u * std::sqrt(12 * mean))));  // variance = mean
    }
    const FitQuality good = chi2_against_histogram(truth, centre, count, 0);
    CHECK(good.dof > 50);
    CHECK(good.per_dof() == Approx(1).margin(0.3));
    const FitQuality bad = chi2_against_histogram(SpeedDistribution{0.9, 0.3, 1.2}, centre, count, 0);
    CHECK(bad.per_dof() > 10);
}

TEST_CASE("flux-weighted parametric P(v): normalised, 0 at v = 0, C1 at v*, Rayleigh as a case", "[model]") {
    for (const SpeedDistribution p : {SpeedDistribution{0.3, 0.2, 0.5, true}, SpeedDistribution{-0.3, 0.4, 0.3, true}}) {
        INFO("v0 = " << p.v0);
        double sum = 0, mean = 0;
        const double h = 1e-4;
        for (double v = 0.5 * h; v < 30; v += h) {
            sum += p.density(v) * h;
            mean += v * p.density(v) * h;
        }
        CHECK(sum == Approx(1).epsilon(1e-6));
        CHECK(p.mean() == Approx(mean).epsilon(1e-6));
        CHECK(p.density(0) == 0);
        CHECK(p.density(1e-6) / 1e-6 == Approx(p.density(2e-6) / 2e-6).epsilon(1e-4));  // linear at 0
        const double e = 1e-7, vs = p.v_star;
        const double left = (std::log(p.density(vs - e)) - std::log(p.density(vs - 2 * e))) / e;
        const double right = (std::log(p.density(vs + 2 * e)) - std::log(p.density(vs + e))) / e;
        CHECK(left == Approx(right).epsilon(1e-4));
    }
    // v0 = 0, s = 1 with the tail far out: Rayleigh, including its mean (the range the mean
    // integrates over follows the core, not the tail, when v* lies far beyond it).
    const SpeedDistribution r{0, 1, 1e6, true};
    for (double v : {0.1, 0.5, 1.0, 2.0, 3.0}) CHECK(r.density(v) == Approx(rayleigh(v)).epsilon(1e-9));
    CHECK(r.mean() == Approx(std::sqrt(M_PI / 2)).epsilon(1e-6));
    CHECK(ImpulseModel(r, 0.9, 0.2, ModelVariant::B).mean_impulse() == Approx(0.95 * std::sqrt(M_PI / 2)).epsilon(1e-3));
}

TEST_CASE("the flux-weighted fit recovers known parameters, with chi^2/dof about 1", "[model]") {
    const SpeedDistribution truth{-0.2, 0.35, 0.4, true};
    std::vector<double> centre, count;
    unsigned long long state = 5;
    for (int k = 0; k < 300; ++k) {
        const double v = 0.01 + 0.02 * k;
        const double mean = 2e5 * 0.02 * truth.density(v);
        state = state * 6364136223846793005ULL + 1442695040888963407ULL;
        const double u = static_cast<double>(state >> 11) * 0x1.0p-53 - 0.5;
        centre.push_back(v);
        count.push_back(std::max(0.0, std::round(mean + u * std::sqrt(12 * mean))));
    }
    const SpeedDistribution fit = fit_speed_distribution(centre, count, true);
    CHECK(fit.flux);
    CHECK(fit.v0 == Approx(truth.v0).margin(0.05));
    CHECK(fit.s == Approx(truth.s).margin(0.02));
    CHECK(fit.v_star == Approx(truth.v_star).margin(0.05));
    CHECK(chi2_against_histogram(fit, centre, count, 3).per_dof() == Approx(1).margin(0.3));
    // The Gaussian-core form cannot follow a density vanishing at 0.
    const SpeedDistribution plain = fit_speed_distribution(centre, count);
    CHECK(chi2_against_histogram(plain, centre, count, 3).per_dof() > 3);
}
