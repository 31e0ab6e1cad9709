#include "observe/blocking.h"

#include <cmath>

#include "checkpoint.h"

namespace impulse {

namespace {



// Jackknife error with blocks of `length` base samples (the remainder joins the last block);
// NaN when a replica is not finite (e.g. a ratio whose denominator vanished without a block).
double jackknife_error(std::span<const double> sums, std::size_t width, std::size_t n,
                       std::size_t length, const Estimator& est, const std::vector<double>& total) {
    const std::size_t blocks = n / length;
    std::vector<double> replica(width), theta(blocks);
    for (std::size_t b = 0; b < blocks; ++b) {
        const std::size_t lo = b * length, hi = b + 1 == blocks ? n : lo + length;
        replica = total;
        for (std::size_t k = lo; k < hi; ++k)
            for (std::size_t c = 0; c < width; ++c) replica[c] -= sums[k * width + c];
        theta[b] = est(replica);
        if (!std::isfinite(theta[b])) return std::nan("");
    }
    double mean = 0;
    for (double t : theta) mean += t;
    mean /= static_cast<double>(blocks);
    double ss = 0;
    for (double t : theta) ss += (t - mean) * (t - mean);
    return std::sqrt(ss * static_cast<double>(blocks - 1) / static_cast<double>(blocks));
}

}  // namespace

BlockChoice choose_level(std::span<const BlockLevel> levels) {
    BlockChoice c;
    if (levels.empty()) return c;
    // The uncertainty of a level's error estimate (Flyvbjerg & Petersen eq. 28).
    auto spread = [](const BlockLevel& l) { return l.error / std::sqrt(2.0 * static_cast<double>(l.blocks - 1)); };
    // Whether it levelled off is judged on the levels with kPlateauBlocks blocks or more: those of
    // 8 to 15 blocks scatter so much that a curve still rising would often pass as flat.
    std::size_t judged = 0;
    while (judged < levels.size() && levels[judged].blocks >= kPlateauBlocks) ++judged;
    for (std::size_t l = 0; l + 1 < judged && !c.plateau; ++l) {
        bool flat = true;
        for (std::size_t m = l + 1; m < judged && flat; ++m)
            flat = levels[m].error <= levels[l].error + spread(levels[m]);
        c.plateau = flat;
    }
    for (std::size_t l = 1; l < levels.size(); ++l)
        if (levels[l].error > levels[c.index].error) c.index = l;
    return c;
}

BlockedEstimate blocked_jackknife(std::span<const double> sums, std::size_t width,
                                  const Estimator& est, int min_blocks) {
    BlockedEstimate r;
    if (width == 0) return r;
    const std::size_t n = sums.size() / width;
    std::vector<double> total(width, 0);
    for (std::size_t k = 0; k < n; ++k)
        for (std::size_t c = 0; c < width; ++c) total[c] += sums[k * width + c];
    r.value = n > 0 ? est(total) : 0;
    std::vector<BlockLevel> levels;
    const auto min_b = static_cast<std::size_t>(std::max(min_blocks, 2));
    for (std::size_t length = 1; n / length >= min_b; length *= 2) {
        const double e = jackknife_error(sums, width, n, length, est, total);
        if (std::isfinite(e))
            levels.push_back({e, static_cast<std::int64_t>(length), static_cast<std::int64_t>(n / length)});
    }
    if (levels.empty()) return r;
    const BlockChoice c = choose_level(levels);
    r.plateau = c.plateau;
    const std::size_t chosen = c.index;
    r.error = levels[chosen].error;
    r.block_length = levels[chosen].length;
    r.blocks = levels[chosen].blocks;
    return r;
}

double blocked_ratio_relative_error(const double* pc, const double* pm, std::size_t n, std::vector<double>& theta) {
    const double c = pc[n], m = pm[n];
    if (!(m > 0) || !(c > 0)) return 0;
    const double value = c / m;
    BlockLevel levels[64];
    std::size_t nl = 0;
    for (std::size_t length = 1; n / length >= static_cast<std::size_t>(kMinBlocks); length *= 2) {
        const std::size_t blocks = n / length;
        theta.resize(blocks);
        bool finite = true;
        for (std::size_t b = 0; b < blocks && finite; ++b) {
            const std::size_t lo = b * length, hi = b + 1 == blocks ? n : lo + length;
            const double rc = c - (pc[hi] - pc[lo]), rm = m - (pm[hi] - pm[lo]);
            theta[b] = rm > 0 ? rc / rm : std::nan("");
            finite = std::isfinite(theta[b]);
        }
        if (!finite) continue;
        double mean = 0;
        for (double t : theta) mean += t;
        mean /= static_cast<double>(blocks);
        double ss = 0;
        for (double t : theta) ss += (t - mean) * (t - mean);
        levels[nl++] = {std::sqrt(ss * static_cast<double>(blocks - 1) / static_cast<double>(blocks)),
                        static_cast<std::int64_t>(length), static_cast<std::int64_t>(blocks)};
    }
    if (nl == 0) return 0;
    // The level blocked_jackknife would choose (observe/blocking.h).
    const std::size_t chosen = choose_level(std::span<const BlockLevel>(levels, nl)).index;
    return levels[chosen].error / value;
}

BlockedEstimate blocked_mean(std::span<const double> x, std::span<const double> w, int min_blocks) {
    std::vector<double> sums;
    sums.reserve(2 * x.size());
    for (std::size_t k = 0; k < x.size(); ++k) {
        sums.push_back(w[k] * x[k]);
        sums.push_back(w[k]);
    }
    return blocked_jackknife(sums, 2, [](std::span<const double> s) { return s[1] > 0 ? s[0] / s[1] : std::nan(""); },
                             min_blocks);
}

HalfComparison compare_halves(std::span<const double> sums, std::size_t width, const Estimator& est,
                              int min_blocks) {
    HalfComparison h;
    const std::size_t n = width > 0 ? sums.size() / width : 0;
    const std::size_t mid = n / 2;
    h.first = blocked_jackknife(sums.subspan(0, mid * width), width, est, min_blocks);
    h.second = blocked_jackknife(sums.subspan(mid * width), width, est, min_blocks);
    const double e = std::hypot(h.first.error, h.second.error);
    h.z = e > 0 ? (h.second.value - h.first.value) / e : 0;
    return h;
}

}  // namespace impulse

namespace impulse {

void DoublingSeries::add(double wx, double w) {
    sums_[2 * rows_] += wx;
    sums_[2 * rows_ + 1] += w;
    if (++in_row_ < per_row_) return;
    in_row_ = 0;
    if (++rows_ < 2 * kBlocks) return;
    for (std::size_t k = 0; k < 2 * kBlocks; ++k) sums_[k] = sums_[2 * k - k % 2] + sums_[2 * k - k % 2 + 2];
    std::fill(sums_.begin() + static_cast<std::ptrdiff_t>(2 * kBlocks), sums_.end(), 0.0);
    rows_ = kBlocks;
    per_row_ *= 2;
}

namespace {
double ratio_of(std::span<const double> s) { return s[1] > 0 ? s[0] / s[1] : std::nan(""); }
}  // namespace

BlockedEstimate DoublingSeries::mean(int min_blocks) const {
    BlockedEstimate e = blocked_jackknife(sums(), 2, ratio_of, min_blocks);
    e.block_length *= per_row_;  // in samples of the series, as blocked_mean counts them
    return e;
}

HalfComparison DoublingSeries::halves() const { return compare_halves(sums(), 2, ratio_of); }

void DoublingSeries::save(CheckpointWriter& out) const {
    out.vec(sums_);
    out.pod(static_cast<std::uint64_t>(rows_));
    out.pod(per_row_);
    out.pod(in_row_);
}

void DoublingSeries::load(CheckpointReader& in) {
    in.vec(sums_);
    std::uint64_t rows = 0;
    in.pod(rows);
    in.pod(per_row_);
    in.pod(in_row_);
    rows_ = static_cast<std::size_t>(rows);
    if (sums_.size() != 4 * kBlocks || rows_ >= 2 * kBlocks || per_row_ < 1 || in_row_ < 0 || in_row_ >= per_row_)
        throw CheckpointError("checkpoint: a blocked series of another size");
}

}  // namespace impulse
