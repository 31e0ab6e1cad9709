// analysis::fit_speed_model: the P(v) fit the engine no longer does, on the histogram the engine
// chose, against known parameters.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "analysis/model.h"
#include "analysis/speed_fit.h"

using namespace impulse;

namespace {
// Expected counts of n samples of `truth` in 0.02-wide bins, rounded with a fixed generator's
// uniform noise of the Poisson variance.
Histogram histogram_of(const SpeedDistribution& truth, double n, unsigned long long seed) {
    Histogram h;
    for (double v = 0.01; v < 6; v += 0.02) {
        const double mean = n * 0.02 * truth.density(v);
        seed = seed * 6364136223846793005ULL + 1442695040888963407ULL;
        const double u = static_cast<double>(seed >> 11) * 0x1.0p-53 - 0.5;
        h.centre.push_back(v);
        h.count.push_back(std::max(0.0, std::round(mean + u * std::sqrt(12 * mean))));
    }
    return h;
}
}  // namespace

TEST_CASE("fit_speed_model fits the histogram the engine chose, and leaves unmeasured results at 0", "[model]") {
    const SpeedDistribution all{0.8, 0.3, 1.2}, rare{1.4, 0.5, 2.2};
    MeasureResults m;
    m.speed_all = histogram_of(all, 2e5, 7);
    m.speed_rare_on_frequent = histogram_of(rare, 2e5, 11);
    for (const bool on_rare : {false, true}) {
        m.fit_on_rare_on_frequent = on_rare;
        analysis::fit_speed_model(m);
        const SpeedDistribution& truth = on_rare ? rare : all;
        CHECK(m.fit_v0 == Approx(truth.v0).margin(0.03));
        CHECK(m.fit_s == Approx(truth.s).margin(0.03));
        CHECK(m.fit_v_star == Approx(truth.v_star).margin(0.08));
    }
    MeasureResults none;  // no collisions measured: no histogram, no fit
    analysis::fit_speed_model(none);
    CHECK(none.fit_v0 == 0);
    CHECK(none.fit_s == 0);
    CHECK(none.fit_v_star == 0);
}
