// Shared by the render tests: one GL context and canvas for the whole test binary (contexts are
// per thread; Catch runs the tests on one thread), and a synthetic run's results whose shapes
// are closed forms.
#pragma once
#include <cmath>
#include <cstdint>

#include "canvas.h"
#include "gl_context.h"
#include "observe/measurements.h"

namespace impulse::test {

inline render::Canvas& shared_canvas() {
    static render::GlContext gl;
    static render::Canvas c;
    return c;
}

// P(I) of the paper's shape (rise, exponential tail) split into frequent and rare parts, and
// P(S) ~ exp(-S/S_max)/S with S_max = 12.
inline MeasureResults synthetic_results() {
    MeasureResults m;
    for (double x = 0.025; x < 8; x += 0.05) {
        const double all = 1.6 * (x + 0.08) * std::exp(-1.3 * x);
        const double freq = 0.3 * std::exp(-2.2 * x) * (x + 0.02) / (x + 0.05);
        for (Histogram* h : {&m.p_all, &m.p_frequent, &m.p_rare}) h->centre.push_back(x);
        m.p_all.density.push_back(all);
        m.p_frequent.density.push_back(freq);
        m.p_rare.density.push_back(all - freq);
    }
    m.mean_impulse = 0.4;
    m.ratio = {12.5, 1.1, 0.3};
    m.cluster_count.assign(80, 0);
    for (int s = 1; s < 80; ++s)
        m.cluster_count[s] = static_cast<std::int64_t>(std::lround(5000 * std::exp(-s / 12.0) / s));
    m.s_max = 12;
    m.s_max_error = 0.8;
    m.mean_cluster = 4.1;
    m.frequent_fraction = 0.05;
    return m;
}

}  // namespace impulse::test
