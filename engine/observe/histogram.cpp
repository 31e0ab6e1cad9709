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

HistogramBuilder::HistogramBuilder(const Bins& bins, std::int64_t expected, int batches)
    : bins_(bins), expected_(std::max<std::int64_t>(expected, 1)), batches_(batches),
      count_(bins.count, 0), per_batch_(static_cast<std::size_t>(bins.count) * batches, 0) {}

void HistogramBuilder::add(double x) {
    const std::int64_t b = std::min<std::int64_t>(batches_ - 1, seen_ * batches_ / expected_);
    ++seen_;
    const int k = bin_of(bins_, x);
    if (k < 0) return;
    count_[k] += 1;
    per_batch_[static_cast<std::size_t>(k) * batches_ + b] += 1;
}

Histogram HistogramBuilder::finish(double norm) const {
    Histogram h;
    h.bins = bins_;
    h.samples = seen_;
    const int n = bins_.count;
    h.centre.resize(n);
    h.count = count_;
    h.density.assign(n, 0);
    h.error.assign(n, 0);
    for (int k = 0; k < n; ++k)
        h.centre[k] = bins_.log ? std::sqrt(bins_.edge(k) * bins_.edge(k + 1))
                                : 0.5 * (bins_.edge(k) + bins_.edge(k + 1));
    if (norm <= 0) return h;
    std::vector<double> d(batches_);
    for (int k = 0; k < n; ++k) {
        const double w = bins_.edge(k + 1) - bins_.edge(k);
        h.density[k] = count_[k] / (norm * w);
        if (seen_ >= 2 * batches_) {
            // Each batch's density, normalised by its share of `norm`.
            for (int b = 0; b < batches_; ++b)
                d[b] = per_batch_[static_cast<std::size_t>(k) * batches_ + b] * batches_ / (norm * w);
            h.error[k] = stderr_of(d);
        }
    }
    return h;
}

Histogram histogram(const std::vector<double>& x, const Bins& bins, double norm, int batches) {
    HistogramBuilder b(bins, static_cast<std::int64_t>(x.size()), batches);
    for (double v : x) b.add(v);
    return b.finish(norm);
}

RatioBuilder::RatioBuilder(double i_min, std::int64_t expected)
    : i_min_(i_min), lo_(i_min * 2.0 / 3.0), hi_(i_min * 4.0 / 3.0),
      expected_(std::max<std::int64_t>(expected, 1)),
      bins_(static_cast<std::size_t>(kBatches + 1) * kBins, 0), in_min_(kBatches + 1, 0),
      batch_n_(kBatches + 1, 0) {}

void RatioBuilder::add(double v) {
    const std::int64_t b = std::min<std::int64_t>(kBatches - 1, seen_ * kBatches / expected_);
    ++seen_;
    for (std::int64_t slot : {b, static_cast<std::int64_t>(kBatches)}) {
        batch_n_[slot] += 1;
        if (v >= lo_ && v < hi_) in_min_[slot] += 1;
        const int k = static_cast<int>(v / kWidth);
        if (v >= 0 && k < kBins) bins_[static_cast<std::size_t>(slot) * kBins + k] += 1;
    }
}

Ratio RatioBuilder::finish() const {
    auto ratio_of = [&](int slot, double& ip, double& pp, double& pm) {
        const double n = batch_n_[slot];
        pm = n > 0 ? in_min_[slot] / (n * (hi_ - lo_)) : 0;
        pp = 0;
        ip = 0;
        for (int k = 0; k < kBins; ++k) {
            if ((k + 1) * kWidth <= i_min_) continue;
            const double p = n > 0 ? bins_[static_cast<std::size_t>(slot) * kBins + k] / (n * kWidth) : 0;
            if (p > pp) {
                pp = p;
                ip = (k + 0.5) * kWidth;
            }
        }
        return pm > 0 ? pp / pm : 0.0;
    };
    Ratio r;
    if (seen_ == 0) return r;
    r.value = ratio_of(kBatches, r.i_peak, r.p_peak, r.p_min);
    if (seen_ >= 100 * kBatches) {
        std::vector<double> v;
        for (int b = 0; b < kBatches; ++b) {
            double ip, pp, pm;
            const double x = ratio_of(b, ip, pp, pm);
            if (x > 0) v.push_back(x);
        }
        r.error = stderr_of(v);
    }
    return r;
}

Ratio ratio_peak_min(const std::vector<double>& i, double i_min) {
    RatioBuilder b(i_min, static_cast<std::int64_t>(i.size()));
    for (double v : i) b.add(v);
    return b.finish();
}

}  // namespace impulse
