#include "analysis/speed_fit.h"

#include "analysis/model.h"

namespace impulse::analysis {

void fit_speed_model(MeasureResults& m) {
    const Histogram& h = m.fit_on_rare_on_frequent ? m.speed_rare_on_frequent : m.speed_all;
    // The engine makes both speed histograms together, or neither (their bins then empty).
    if (h.centre.empty()) return;
    const SpeedDistribution fit = fit_speed_distribution(h.centre, h.count);
    m.fit_v0 = fit.v0;
    m.fit_s = fit.s;
    m.fit_v_star = fit.v_star;
}

}  // namespace impulse::analysis
