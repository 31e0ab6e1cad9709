// Impulse and speed distributions as densities, with blocked error bars (observe/blocking.h).
// Pure functions of recorded samples: testable alone, and the run's CSV files are written from
// their results by the CLI.
#pragma once
#include <bit>
#include <cstdint>
#include <vector>

#include "observe/blocking.h"

namespace impulse {

struct Bins {
    bool log = false;      // logarithmic bins (else linear)
    double lo = 0, hi = 8; // range (log: lo > 0)
    int count = 400;
    double edge(int k) const;  // k = 0..count
};

struct Histogram {
    Bins bins;
    std::vector<double> centre, count, density, error;  // density integrates to 1 over the range
    std::int64_t samples = 0;                           // all samples, in range or not
};

// Builds a Histogram from samples streamed in recorded order (no copy of the samples is kept:
// for a 2e6-event run, copying them into fresh vectors cost ~0.1 s of page faults, measured).
// `expected` is the number of samples that will be added, to assign them to `batches` equal base
// blocks in recorded order; each bin's error is blocked over them.
class HistogramBuilder {
public:
    static constexpr int kBaseBlocks = 256;
    HistogramBuilder(const Bins& bins, std::int64_t expected, int batches = kBaseBlocks);
    void add(double x);
    Histogram finish(double norm) const;

private:
    Bins bins_;
    std::int64_t expected_, seen_ = 0;
    int batches_;
    std::vector<double> count_, per_batch_;  // per_batch_: bin-major, batches_ per bin
};

// Density of `x` (already scaled, e.g. i = I/<I>) normalised by `norm` samples (the total that
// the distribution is a fraction of: pass x.size() for a normalised P, or the total of a larger
// set for a split such as frequent/rare, so the parts add up to the whole). Errors blocked over
// `batches` equal base blocks of the samples in recorded order.
Histogram histogram(const std::vector<double>& x, const Bins& bins, double norm,
                    int batches = HistogramBuilder::kBaseBlocks);

struct Ratio {
    double value = 0, error = 0;
    double i_peak = 0, p_peak = 0, p_min = 0;
    std::int64_t error_block = 0;  // samples per block where the blocked error levelled off
    bool error_plateau = false;    // false: the run is too short for the error to level off
};

// P(I_peak) / P(I_min) for samples in units of <I>: P(I_min) from the fraction of samples in
// [i_min * 2/3, i_min * 4/3] (the bin [0.005, 0.01] for i_min = 0.0075) over its width; P(I_peak)
// the largest density of linear bins of width 0.02 above i_min. value = 0 when P(I_min) is 0.
// The error is the blocked jackknife (observe/blocking.h) over 256 base blocks of the samples in
// recorded order, with the peak bin held where all the data put it: the jackknife needs a smooth
// estimator, and the maximum over bins is not one (noise alone would raise every replica's peak).
Ratio ratio_peak_min(const std::vector<double>& i, double i_min);

// The same, streamed (see HistogramBuilder).
class RatioBuilder {
public:
    RatioBuilder(double i_min, std::int64_t expected);
    // From base blocks already summed: rows of kWidthSums (samples, samples in the I_min bin,
    // then kBins peak-search bins of width kWidth), in time order, any number of rows.
    RatioBuilder(double i_min, std::vector<double> rows);
    static constexpr int kBins = 400;
    static constexpr double kWidth = 0.02;
    static constexpr std::size_t kWidthSums = 2 + kBins;
    void add(double i);
    Ratio finish() const;
    // The ratio of the first and of the second half of the samples, each with its own error.
    HalfComparison halves() const;

private:
    static constexpr int kBlocks = 256;
    int peak_bin(std::span<const double> sums) const;  // -1 when there is none
    double ratio_at(std::span<const double> sums, int peak) const;
    double i_min_, lo_, hi_;
    std::int64_t expected_, seen_ = 0;
    std::size_t blocks_ = kBlocks;
    std::vector<double> sums_;  // blocks_ rows of kWidthSums
};

// A histogram of raw positive values whose scale is not known yet (impulses, to be reported in
// units of a mean known only at the end), for rebinning into any bins later. Bins come from the
// bits of the double, so adding costs a shift, a table look-up and an increment (no log, no
// division). Values whose binary exponent lies in a window of kWindow octaves around `scale`
// get fine bins: each octave as many bits of mantissa as it needs for per_bin fine bins in each
// bin of `resolve` (the bins the values will be reported in, in units of about `scale`), at
// least floor_bits (relative width 2^-floor_bits), at most kMaxBits; every other positive double
// (down to subnormals, up to infinity) coarse bins of relative width 2^-kCoarseBits. Values <= 0
// (and NaN) are counted apart, as zeros. Fine counts are 32-bit: a fine bin holds < 2^32 values.
class FineHistogram {
public:
    static constexpr int kWindow = 32, kBelow = 24, kCoarseBits = 4, kMaxBits = 20;
    FineHistogram() = default;
    FineHistogram(int floor_bits, std::vector<Bins> resolve, int per_bin);
    // Lays out (and allocates) the fine bins around scale: kBelow octaves below its own, the rest
    // from it up. Once, before the first add.
    void place(double scale);
    void add(double x) {
        if (!(x > 0)) {
            zeros_ += 1;
            return;
        }
        const std::uint64_t b = std::bit_cast<std::uint64_t>(x);
        const std::uint64_t r = (b >> 52) - lo_exp_;
        if (r < kWindow)
            ++fine_[offset_[r] + ((b & kMantissa) >> shift_[r])];
        else
            coarse_[b >> (52 - kCoarseBits)] += 1;
    }
    // For each x of an ascending list: the number of values below x (zeros included for x > 0;
    // 0 for x <= 0), counting a bin that x splits in proportion to the part below x.
    std::vector<double> below(const std::vector<double>& xs) const;
    // Sum of ln x over the values in [a, b), each bin's part at the log-centre of that part.
    double sum_log(double a, double b) const;
    double total() const;
    std::uint64_t bytes() const { return fine_.size() * sizeof(std::uint32_t) + coarse_.size() * sizeof(double); }
    // The counts as stored (for checkpoints: the layout follows from the constructor and scale).
    double scale() const { return scale_; }
    double& zeros() { return zeros_; }
    double zeros() const { return zeros_; }
    std::vector<std::uint32_t>& fine() { return fine_; }
    const std::vector<std::uint32_t>& fine() const { return fine_; }
    std::vector<double>& coarse() { return coarse_; }
    const std::vector<double>& coarse() const { return coarse_; }

private:
    static constexpr std::uint64_t kMantissa = (std::uint64_t{1} << 52) - 1;
    // f(lo, hi, count) for every non-empty bin of exponents e_lo to e_hi, in ascending order.
    template <class F>
    void sweep(F&& f, std::uint64_t e_lo, std::uint64_t e_hi) const;
    // Exponent e (the biased exponent of a double) has fine bins, its mantissa bits, its bins.
    bool is_fine(std::uint64_t e) const { return e - lo_exp_ < static_cast<std::uint64_t>(kWindow) && !fine_.empty(); }
    int bits_of(std::uint64_t e) const { return is_fine(e) ? bits_[e - lo_exp_] : kCoarseBits; }
    std::uint64_t bins_in(std::uint64_t e) const { return std::uint64_t{1} << bits_of(e); }
    // The edges of bin m of exponent e, as bit patterns (the last bin ends at the next exponent).
    std::uint64_t bin_lo(std::uint64_t e, std::uint64_t m) const { return (e << 52) | (m << (52 - bits_of(e))); }
    std::uint64_t bin_hi(std::uint64_t e, std::uint64_t m) const {
        return m + 1 == bins_in(e) ? (e + 1) << 52 : bin_lo(e, m + 1);
    }
    // The counts of bins m0 .. m1 - 1 of exponent e, summed.
    double count_range(std::uint64_t e, std::uint64_t m0, std::uint64_t m1) const;
    int floor_bits_ = 0, per_bin_ = 1;
    std::vector<Bins> resolve_;
    double scale_ = 0;
    std::uint64_t lo_exp_ = 0;
    std::uint8_t bits_[kWindow] = {}, shift_[kWindow] = {};
    std::uint32_t offset_[kWindow + 1] = {};
    double zeros_ = 0;
    std::vector<std::uint32_t> fine_;
    std::vector<double> coarse_;
};

}  // namespace impulse
