#include "observe/histogram.h"

#include <algorithm>
#include <cmath>

namespace impulse {

double Bins::edge(int k) const {
    const double f = static_cast<double>(k) / count;
    return log ? lo * std::pow(hi / lo, f) : lo + (hi - lo) * f;
}

namespace {
int bin_of(const Bins& b, double x) {
    if (!(x >= b.lo) || !(x < b.hi)) return -1;
    const double f = b.log ? std::log(x / b.lo) / std::log(b.hi / b.lo) : (x - b.lo) / (b.hi - b.lo);
    return std::min(b.count - 1, static_cast<int>(f * b.count));
}

double stderr_of(const std::vector<double>& v) {
    if (v.size() < 2) return 0;
    double m = 0;
    for (double x : v) m += x;
    m /= static_cast<double>(v.size());
    double s = 0;
    for (double x : v) s += (x - m) * (x - m);
    return std::sqrt(s / static_cast<double>(v.size() - 1) / static_cast<double>(v.size()));
}
}  // namespace

Histogram histogram(const std::vector<double>& x, const Bins& bins, double norm, int batches) {
    Histogram h;
    h.bins = bins;
    h.samples = static_cast<std::int64_t>(x.size());
    const int n = bins.count;
    h.centre.resize(n);
    h.count.assign(n, 0);
    h.density.assign(n, 0);
    h.error.assign(n, 0);
    for (int k = 0; k < n; ++k)
        h.centre[k] = bins.log ? std::sqrt(bins.edge(k) * bins.edge(k + 1))
                               : 0.5 * (bins.edge(k) + bins.edge(k + 1));
    std::vector<std::vector<double>> per_batch(n, std::vector<double>(batches, 0));
    const std::size_t m = x.size();
    for (std::size_t s = 0; s < m; ++s) {
        const int k = bin_of(bins, x[s]);
        if (k < 0) continue;
        h.count[k] += 1;
        per_batch[k][std::min<std::size_t>(batches - 1, s * batches / std::max<std::size_t>(m, 1))] += 1;
    }
    if (norm <= 0) return h;
    for (int k = 0; k < n; ++k) {
        const double w = bins.edge(k + 1) - bins.edge(k);
        h.density[k] = h.count[k] / (norm * w);
        if (m >= static_cast<std::size_t>(2 * batches)) {
            // Each batch's density, normalised by its share of `norm`.
            std::vector<double> d(batches);
            for (int b = 0; b < batches; ++b) d[b] = per_batch[k][b] * batches / (norm * w);
            h.error[k] = stderr_of(d);
        }
    }
    return h;
}

Ratio ratio_peak_min(const std::vector<double>& i, double i_min) {
    Ratio r;
    const int batches = 20;
    const double lo = i_min * 2.0 / 3.0, hi = i_min * 4.0 / 3.0;
    const double width = 0.02;
    const int nbins = 400;  // up to i = 8
    auto ratio_of = [&](std::size_t a, std::size_t b, double& ip, double& pp, double& pm) {
        std::vector<double> bins(nbins, 0);
        double in_min = 0;
        for (std::size_t s = a; s < b; ++s) {
            const double v = i[s];
            if (v >= lo && v < hi) in_min += 1;
            const int k = static_cast<int>(v / width);
            if (v >= 0 && k < nbins) bins[k] += 1;
        }
        const double n = static_cast<double>(b - a);
        pm = in_min / (n * (hi - lo));
        pp = 0;
        ip = 0;
        for (int k = 0; k < nbins; ++k) {
            if ((k + 1) * width <= i_min) continue;
            const double p = bins[k] / (n * width);
            if (p > pp) {
                pp = p;
                ip = (k + 0.5) * width;
            }
        }
        return pm > 0 ? pp / pm : 0.0;
    };
    if (i.empty()) return r;
    r.value = ratio_of(0, i.size(), r.i_peak, r.p_peak, r.p_min);
    if (i.size() >= static_cast<std::size_t>(100 * batches)) {
        std::vector<double> v;
        for (int b = 0; b < batches; ++b) {
            double ip, pp, pm;
            const double x = ratio_of(i.size() * b / batches, i.size() * (b + 1) / batches, ip, pp, pm);
            if (x > 0) v.push_back(x);
        }
        r.error = stderr_of(v);
    }
    return r;
}

}  // namespace impulse
