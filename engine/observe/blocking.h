// Error bars for time-correlated measurements, with the block length chosen from the data.
//
// Successive windows of a flowing pile are correlated (a cluster or an arch lives for many
// windows), so the scatter of short batches underestimates the error of a run's mean.
// Blocking (Flyvbjerg & Petersen, J. Chem. Phys. 91, 461 (1989)) groups the time series into
// blocks of 1, 2, 4, ... base samples; the estimated error grows with the block length until the
// blocks are longer than the correlation time, then scatters about a plateau. The error reported
// is the largest of the levels with at least `min_blocks` (8) blocks. On a plateau that is an
// upper estimate (9% above sigma / sqrt(n) on average for independent samples in 384 base
// blocks); where the curve still rises, as for the hopper's slowest modes, it is the closest to
// the real error that the run can give. `plateau` says whether the curve levelled off, judged on
// the levels with at least 16 blocks: some level before the last that no later level exceeds by
// more than that level's own uncertainty, sigma / sqrt(2 (n_blocks - 1)). When it did not, the error is a lower bound. Measured across 16
// seeds (docs/statistics.md), this rule came closest to honest of those tried: the first level of
// the plateau with 16 or 8 blocks at least, the largest level with 16, the longest level, an
// extrapolation of the curve, and a fit of an exponential correlation to it.
//
// The estimator need not be a mean: each base sample is a fixed-width vector of additive sums
// (for a weighted mean: sum w x and sum w; for a ratio of histogram bins: the bin counts), and
// the error at each level is the delete-one-block jackknife of the estimator over the blocks.
// For a plain mean this equals the usual standard error of block means.
#pragma once
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

namespace impulse {

struct BlockedEstimate {
    double value = 0;              // the estimator on all the data
    double error = 0;              // 0 when there are too few samples for min_blocks blocks
    std::int64_t block_length = 0; // base samples per block at the chosen level
    std::int64_t blocks = 0;       // blocks at the chosen level
    bool plateau = false;          // the error stopped growing before the longest usable blocks
};

using Estimator = std::function<double(std::span<const double>)>;

// One level of the blocking curve, and the rule above applied to a curve (levels in order of
// growing block length, each with at least min_blocks blocks): the level whose error is reported.
struct BlockLevel {
    double error;
    std::int64_t length, blocks;
};
struct BlockChoice {
    std::size_t index = 0;
    bool plateau = false;
};
BlockChoice choose_level(std::span<const BlockLevel> levels);
inline constexpr int kMinBlocks = 8, kPlateauBlocks = 16;

// `sums`: n base samples of `width` additive sums each, row-major (n * width values).
BlockedEstimate blocked_jackknife(std::span<const double> sums, std::size_t width,
                                  const Estimator& estimator, int min_blocks = kMinBlocks);

// blocked_jackknife(sums, 2, sum c / sum m).error / value for n rows of (c, m), written out for
// a histogram's many bins (no std::function, no allocation but `theta`); 0 when either total is
// not positive. The rows come as prefix sums, pc[b] = c_0 + ... + c_{b-1} (pc[0] = 0, n + 1
// values) and likewise pm, so a replica (all rows but one block's) costs two subtractions however
// long its block: every level takes time in proportion to its blocks, not to n. For counts
// (whole numbers below 2^53) every sum and difference is exact, and each replica is the very
// double that summing its rows gives.
double blocked_ratio_relative_error(const double* pc, const double* pm, std::size_t n, std::vector<double>& theta);

// The weighted mean sum(w x) / sum(w) of a series and its blocked error.
BlockedEstimate blocked_mean(std::span<const double> x, std::span<const double> w,
                             int min_blocks = kMinBlocks);

// First half against second half of a measured run: is it stationary? z = (second - first) /
// sqrt(e_first^2 + e_second^2), each half with its own blocked error.
struct HalfComparison {
    BlockedEstimate first, second;
    double z = 0;  // 0 when either half has no error estimate
};
HalfComparison compare_halves(std::span<const double> sums, std::size_t width,
                              const Estimator& estimator, int min_blocks = kMinBlocks);

class CheckpointWriter;
class CheckpointReader;

// A weighted series (w x, w) in time order kept in a fixed 8 KB however long it runs: one sample a
// base block up to 2 kBlocks samples (the same as keeping the series), then, whenever 2 kBlocks
// blocks are full, neighbours merge pairwise, so 256 to 512 equal blocks of 2^k samples remain,
// plus the one being filled (the last base sample). The blocking above starts from these blocks.
class DoublingSeries {
public:
    static constexpr std::size_t kBlocks = 256;
    DoublingSeries() : sums_(4 * kBlocks, 0.0) {}
    void add(double wx, double w);
    // Rows of (sum w x, sum w), the last one possibly partial.
    std::span<const double> sums() const { return {sums_.data(), 2 * (rows_ + (in_row_ > 0))}; }
    BlockedEstimate mean(int min_blocks = kMinBlocks) const;  // as blocked_mean of the series (block_length in samples)
    HalfComparison halves() const;
    void save(CheckpointWriter& out) const;
    void load(CheckpointReader& in);

private:
    std::vector<double> sums_;
    std::size_t rows_ = 0;
    std::int64_t per_row_ = 1, in_row_ = 0;
};

}  // namespace impulse
