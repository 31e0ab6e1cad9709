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
    const std::vector<double> ones(batches_, 1.0);
    for (int k = 0; k < n; ++k) {
        const double w = bins_.edge(k + 1) - bins_.edge(k);
        h.density[k] = count_[k] / (norm * w);
        if (seen_ >= 2 * batches_ && count_[k] > 0) {
            // Each base block's density, normalised by its share of `norm`; blocked over blocks.
            for (int b = 0; b < batches_; ++b)
                d[b] = per_batch_[static_cast<std::size_t>(k) * batches_ + b] * batches_ / (norm * w);
            h.error[k] = blocked_mean(d, ones).error;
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
      expected_(std::max<std::int64_t>(expected, 1)), sums_(kBlocks * kWidthSums, 0) {}

RatioBuilder::RatioBuilder(double i_min, std::vector<double> rows)
    : i_min_(i_min), lo_(i_min * 2.0 / 3.0), hi_(i_min * 4.0 / 3.0), expected_(1),
      blocks_(rows.size() / kWidthSums), sums_(std::move(rows)) {
    double n = 0;
    for (std::size_t b = 0; b < blocks_; ++b) n += sums_[b * kWidthSums];
    seen_ = static_cast<std::int64_t>(n);
    expected_ = std::max<std::int64_t>(seen_, 1);
}

void RatioBuilder::add(double v) {
    const std::int64_t b = std::min<std::int64_t>(kBlocks - 1, seen_ * kBlocks / expected_);
    ++seen_;
    double* row = &sums_[static_cast<std::size_t>(b) * kWidthSums];
    row[0] += 1;
    if (v >= lo_ && v < hi_) row[1] += 1;
    const int k = static_cast<int>(v / kWidth);
    if (v >= 0 && k < kBins) row[2 + k] += 1;
}

int RatioBuilder::peak_bin(std::span<const double> s) const {
    int peak = -1;
    for (int k = 0; k < kBins; ++k) {
        if ((k + 1) * kWidth <= i_min_) continue;
        if (s[2 + k] > 0 && (peak < 0 || s[2 + k] > s[2 + peak])) peak = k;
    }
    return peak;
}

double RatioBuilder::ratio_at(std::span<const double> s, int peak) const {
    if (!(s[0] > 0) || !(s[1] > 0) || peak < 0) return std::nan("");
    const double pm = s[1] / (s[0] * (hi_ - lo_));
    return s[2 + peak] / (s[0] * kWidth) / pm;
}

Ratio RatioBuilder::finish() const {
    Ratio r;
    if (seen_ == 0) return r;
    std::vector<double> total(kWidthSums, 0);
    for (std::size_t b = 0; b < blocks_; ++b)
        for (std::size_t c = 0; c < kWidthSums; ++c) total[c] += sums_[b * kWidthSums + c];
    const int peak = peak_bin(total);
    r.p_min = total[1] / (total[0] * (hi_ - lo_));
    if (peak >= 0) {
        r.i_peak = (peak + 0.5) * kWidth;
        r.p_peak = total[2 + peak] / (total[0] * kWidth);
    }
    if (!(r.p_min > 0) || peak < 0) return r;
    r.value = r.p_peak / r.p_min;
    if (seen_ >= 100 * 16) {  // enough for 16 blocks of 100 samples
        const BlockedEstimate e = blocked_jackknife(
            sums_, kWidthSums, [&](std::span<const double> s) { return ratio_at(s, peak); });
        r.error = e.error;
        r.error_block = e.block_length * std::max<std::int64_t>(1, seen_ / static_cast<std::int64_t>(std::max<std::size_t>(blocks_, 1)));
        r.error_plateau = e.plateau;
    }
    return r;
}

HalfComparison RatioBuilder::halves() const {
    HalfComparison h;
    const std::size_t mid = blocks_ / 2;
    const std::span<const double> all(sums_);
    // Each half finds its own peak bin: the halves are compared as two independent runs would be.
    auto half = [&](std::span<const double> part) {
        std::vector<double> total(kWidthSums, 0);
        const std::size_t n = part.size() / kWidthSums;
        for (std::size_t b = 0; b < n; ++b)
            for (std::size_t c = 0; c < kWidthSums; ++c) total[c] += part[b * kWidthSums + c];
        const int peak = peak_bin(total);
        return blocked_jackknife(part, kWidthSums, [&](std::span<const double> s) { return ratio_at(s, peak); });
    };
    if (seen_ < 100 * 32) return h;
    h.first = half(all.subspan(0, mid * kWidthSums));
    h.second = half(all.subspan(mid * kWidthSums, (blocks_ - mid) * kWidthSums));
    const double e = std::hypot(h.first.error, h.second.error);
    h.z = e > 0 && std::isfinite(h.first.value) && std::isfinite(h.second.value)
              ? (h.second.value - h.first.value) / e
              : 0;
    return h;
}

Ratio ratio_peak_min(const std::vector<double>& i, double i_min) {
    RatioBuilder b(i_min, static_cast<std::int64_t>(i.size()));
    for (double v : i) b.add(v);
    return b.finish();
}

}  // namespace impulse

namespace impulse {

FineHistogram::FineHistogram(int floor_bits, std::vector<Bins> resolve, int per_bin)
    : floor_bits_(floor_bits), per_bin_(per_bin), resolve_(std::move(resolve)),
      coarse_(std::size_t{1} << (11 + kCoarseBits), 0.0) {}

void FineHistogram::place(double scale) {
    scale_ = scale > 0 && std::isfinite(scale) ? scale : 1.0;
    const auto e = static_cast<std::int64_t>(std::bit_cast<std::uint64_t>(scale_) >> 52);
    lo_exp_ = static_cast<std::uint64_t>(std::clamp<std::int64_t>(e - kBelow, 1, 2046 - kWindow));
    std::uint32_t offset = 0;
    for (int r = 0; r < kWindow; ++r) {
        // The octave [a, 2a) in units of the scale: bins per octave that give every reported bin
        // (within 10% of the scale) per_bin fine ones.
        const double a = std::ldexp(1.0, static_cast<int>(static_cast<std::int64_t>(lo_exp_) + r - 1023)) / scale_;
        double need = 0;
        for (const Bins& b : resolve_) {
            if (!(a < 1.1 * b.hi && 2 * a > b.lo / 1.1)) continue;
            need = std::max(need, b.log ? per_bin_ * b.count * std::log(2.0) / std::log(b.hi / b.lo)
                                        : a * per_bin_ * b.count / (b.hi - b.lo));
        }
        int bits = floor_bits_;
        while (bits < kMaxBits && std::ldexp(1.0, bits) < need) ++bits;
        bits_[r] = static_cast<std::uint8_t>(bits);
        shift_[r] = static_cast<std::uint8_t>(52 - bits);
        offset_[r] = offset;
        offset += std::uint32_t{1} << bits;
    }
    offset_[kWindow] = offset;
    fine_.assign(offset, 0);
}

template <class F>
void FineHistogram::sweep(F&& f, std::uint64_t e_lo, std::uint64_t e_hi) const {
    const auto value = [](std::uint64_t bits) { return std::bit_cast<double>(bits); };
    for (std::uint64_t e = e_lo; e <= e_hi; ++e) {
        const bool fine = is_fine(e);
        const std::uint64_t n = bins_in(e);
        for (std::uint64_t m = 0; m < n; ++m) {
            const double c = fine ? static_cast<double>(fine_[offset_[e - lo_exp_] + m]) : coarse_[(e << kCoarseBits) + m];
            if (c == 0) continue;
            f(value(bin_lo(e, m)), value(bin_hi(e, m)), c);
        }
    }
}

double FineHistogram::count_range(std::uint64_t e, std::uint64_t m0, std::uint64_t m1) const {
    if (is_fine(e)) {
        const std::uint32_t* c = fine_.data() + offset_[e - lo_exp_];
        std::uint64_t sum = 0;  // vectorised (engine/CMakeLists.txt gives this file the flags)
        for (std::uint64_t m = m0; m < m1; ++m) sum += c[m];
        return static_cast<double>(sum);
    }
    double sum = 0;
    for (std::uint64_t m = m0; m < m1; ++m) sum += coarse_[(e << kCoarseBits) + m];
    return sum;
}

// Every count is a whole number (add() adds 1; a checkpoint stores the counts as they are) and
// every sum of them stays below 2^53, so adding the bins a run at a time (count_range) gives
// the very double that adding them one by one in ascending order gives: the result is the same
// bit for bit as the sweep over the non-empty bins that this replaced, which branched on every
// bin of the histogram, up to its top, on each call. Measurements::results() makes 23 such
// calls (and 3 of sum_log); `impulse bench events` prints the time of the hopper case's whole
// end-of-run work (28 ms after 1e6 collisions; README, Performance). The callers' lists are ascending
// (the walk then goes forward only); a value below the one before starts the walk again.
std::vector<double> FineHistogram::below(const std::vector<double>& xs) const {
    std::vector<double> out(xs.size(), 0.0);
    double acc = zeros_;
    std::uint64_t e = 0, m = 0;  // acc holds the zeros and every bin before bin m of exponent e
    double last = 0;
    constexpr std::uint64_t kTop = 2047;  // infinity: above every bin
    for (std::size_t q = 0; q < xs.size(); ++q) {
        const double x = xs[q];
        if (!(x > 0)) continue;  // nothing is below 0
        if (x < last) acc = zeros_, e = 0, m = 0;  // out of order: walk again from the start
        last = x;
        const std::uint64_t b = std::bit_cast<std::uint64_t>(x);
        const std::uint64_t ex = b >> 52;
        for (; e < std::min(ex, kTop); ++e, m = 0) acc += count_range(e, m, bins_in(e));
        if (ex >= kTop) {
            out[q] = acc;
            continue;
        }
        const std::uint64_t mx = (b & kMantissa) >> (52 - bits_of(ex));
        acc += count_range(ex, m, mx);
        m = mx;
        const double c = count_range(ex, mx, mx + 1);
        const double lo = std::bit_cast<double>(bin_lo(ex, mx)), hi = std::bit_cast<double>(bin_hi(ex, mx));
        out[q] = c != 0 && x > lo ? acc + c * (x - lo) / (hi - lo) : acc;
    }
    return out;
}

// Only the exponents that [a, b) overlaps: a bin outside adds nothing, so the sum (in the same
// ascending order) is the same. An empty or NaN range gives 0 (callers pass 1e-3 <I> and
// 3e-2 <I> with <I> > 0).
double FineHistogram::sum_log(double a, double b) const {
    if (!(b > a) || !(b > 0)) return 0;
    const std::uint64_t e_lo = a > 0 ? std::bit_cast<std::uint64_t>(a) >> 52 : 0;
    const std::uint64_t e_hi = std::min<std::uint64_t>(std::bit_cast<std::uint64_t>(b) >> 52, 2046);
    double s = 0;
    sweep(
        [&](double lo, double hi, double c) {
            const double l = std::max(lo, a), h = std::min(hi, b);
            if (!(h > l)) return;
            s += c * (h - l) / (hi - lo) * 0.5 * (std::log(l) + std::log(h));
        },
        e_lo, e_hi);
    return s;
}

// Whole numbers again: the fine counts summed as integers give the same double as one by one.
double FineHistogram::total() const {
    std::uint64_t fine = 0;
    for (std::uint32_t c : fine_) fine += c;
    double t = zeros_ + static_cast<double>(fine);
    for (double c : coarse_) t += c;
    return t;
}

}  // namespace impulse
