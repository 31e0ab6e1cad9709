// The paper's measurements as one observer, run only when the scene asks (analysis.impulses,
// analysis.clusters), after the discarded collisions. Per window, in this order: count each
// disk's collisions, classify frequent disks, attribute the window's collisions, find clusters.
//
// Statistics stream, in memory and checkpoints of a fixed size whatever the run length. The
// first kWarmup disk-disk collisions are kept as samples, and a run that ends within them is
// computed from them exactly (as every earlier version did). Then the warm-up's means fix a
// provisional scale s, and every collision goes (a) into fine histograms of the raw value
// (FineHistogram: at least 512 fine bins in each reported P(I) bin), from which the distributions are
// rebinned in units of the final <I> (and mean speed, mean wall impulse) at the end, and (b) into
// base blocks in time order of L disk-disk collisions each: exact sums, and counts in the
// reported bins in units of s, for the blocked errors. When 2 kBlocks blocks are full, neighbours
// merge pairwise (L doubles), so there are always kBlocks to 2 kBlocks equal blocks (plus the
// one being filled). A bin's error is that of the same bin in units of s, scaled by the square
// root of the ratio of their counts (a bin's statistical inefficiency varies smoothly along the
// distribution; docs/statistics.md, "Streamed statistics").
#pragma once
#include <cmath>
#include <cstdint>
#include <vector>

#include "observe/frequent.h"
#include "observe/histogram.h"
#include "observe/observer.h"
#include "snapshot.h"

namespace impulse {

struct MeasureConfig {
    bool impulses = true;
    bool clusters = true;
    bool link_by_contact = false;   // clusters by contact distance instead of collisions
    double contact_distance = 1.1;  // d
    double frequent_factor = 50;
    bool frequent_by_count = false;  // analysis.frequent_rule = "count"
    double i_min = 0.0075;
    Bins bins;  // for P(I), in units of <I>
    std::int64_t expected_collisions = 0;  // unused: the memory is fixed whatever the length
};

struct MeasureResults {
    // Impulses of disk-disk collisions; zero impulses (I < 1e-12 <I>) reported apart.
    std::int64_t disk_collisions = 0, zero_impulses = 0;
    double mean_impulse = 0, mean_impulse_error = 0;
    Histogram p_all, p_frequent, p_rare, p_mixed;  // parts normalised by the count of all
    Ratio ratio, ratio_frequent, ratio_rare;
    // First against second half of the measured run (stationarity), each with its blocked error.
    HalfComparison mean_impulse_halves, ratio_halves, s_max_halves;
    // The small-impulse end of P(I) (disk-disk): the fraction of impulses below 1e-3, 1e-6, 1e-9
    // and 1e-12 <I> (zero impulses included; a finite fraction as the threshold goes to 0 is a
    // peak at I = 0), and the exponent of P(I) ~ I^a over [1e-3, 3e-2] <I> (maximum likelihood)
    // with its standard error (1: P ~ I, no plateau; 0: a plateau).
    static constexpr double kSmallThresholds[4] = {1e-3, 1e-6, 1e-9, 1e-12};
    double fraction_below[4] = {0, 0, 0, 0};
    double small_slope = 0, small_slope_error = 0;
    // Wall and sieve-reflection impulses, in units of their own mean.
    double mean_wall_impulse = 0;
    Histogram p_wall;
    // Every collision's impulse (disk-disk, wall, sieve reflection) in units of the disk-disk
    // <I>, normalised over all of them; its errors are counting errors only (sqrt(count)).
    Histogram p_every;
    // Frequent colliders and clusters.
    double tau_bar = 0, frequent_fraction = 0;
    std::vector<std::int64_t> cluster_count;  // index S (0 unused)
    double mean_cluster = 0, s_max = 0, s_max_error = 0;
    bool s_max_error_plateau = false;  // the blocked error levelled off (observe/blocking.h)
    double cluster_aspect = 0;  // mean over clusters of S >= 3
    std::int64_t aspect_clusters = 0;
    // Approach speeds |g_n| of disk-disk collisions: all, and a rare disk hitting a frequent one.
    Histogram speed_all, speed_rare_on_frequent;
    double mean_speed = 0;
    // The model's P(v), a Gaussian core + exponential tail, fitted to speed_rare_on_frequent (or
    // to all speeds when fewer than 1000 rare-on-frequent collisions were seen, as the flag
    // says). The engine only chooses the histogram; the fit is the application's
    // (analysis::fit_speed_model), and the three numbers stay 0 until it runs.
    double fit_v0 = 0, fit_s = 0, fit_v_star = 0;
    bool fit_on_rare_on_frequent = false;
};

class Measurements final : public Observer {
public:
    Measurements(const MeasureConfig& config, std::size_t disks);
    void on_window(const Window& w) override;
    void save(CheckpointWriter& out) const override;
    void load(CheckpointReader& in) override;
    MeasureResults results() const;
    static constexpr std::int64_t kWarmup = 65536;  // disk-disk collisions kept as samples
    static constexpr std::size_t kBlocks = 256;      // 256 to 512 base blocks
    // Bytes of the fixed-size accumulators (fine histograms and base blocks).
    std::uint64_t accumulator_bytes() const;
    // The last window's frequent flags written into a snapshot's classes (parked disks stay
    // parked), for the trajectory writer and the renderer.
    void classify(Snapshot& s) const;

private:
    MeasureConfig cfg_;
    std::size_t disks_;
    double ratio_lo_, ratio_hi_;  // the I_min bin, in units of <I>
    double time_ = 0;
    std::int64_t collisions_ = 0, windows_ = 0;
    double frequent_sum_ = 0;
    std::vector<std::uint8_t> frequent_;
    // The warm-up's samples, 12 bytes each: float keeps 7 digits, plenty for histograms (the
    // exact sums n_disk_, sum_impulse_, ... are kept apart, in double).
    struct Sample {
        float impulse, speed;
        Attribution attribution;
    };
    std::vector<Sample> disk_;  // the warm-up's disk-disk collisions in time order
    std::vector<double> wall_impulse_;  // the warm-up's wall and sieve-reflection impulses
    std::vector<std::int64_t> wall_at_;  // disk-disk collisions before each of them
    void end_warmup();
    void next_block();
    inline void stream_disk(double impulse, double speed, Attribution a);  // measurements.cpp
    void stream_wall(double impulse);
    void results_streamed(MeasureResults& r) const;
    // The parts of results_streamed, over the base blocks (Blocks): <I> and <v>, the
    // small-impulse statistics, the disk-disk histograms, the ratios, the speeds, every
    // collision's P(I), the walls' P(I).
    struct Blocks;
    void streamed_means(MeasureResults& r, const Blocks& blocks) const;
    double streamed_small_impulses(MeasureResults& r, double part_n[3]) const;
    void streamed_histograms(MeasureResults& r, const Blocks& blocks, double nonzero, const double part_n[3]) const;
    void streamed_ratios(MeasureResults& r, const Blocks& blocks) const;
    void streamed_speeds(MeasureResults& r, const Blocks& blocks) const;
    void streamed_every_collision(MeasureResults& r) const;
    void streamed_wall(MeasureResults& r, const Blocks& blocks) const;
    void results_exact(MeasureResults& r) const;
    // The parts of results_exact: <I> and the speeds (pass 1), the small-impulse statistics,
    // the disk-disk histograms and ratios (pass 2), every collision's P(I), the walls' P(I).
    void exact_means(MeasureResults& r, std::int64_t part_n[3]) const;
    void exact_small_impulses(MeasureResults& r) const;
    void exact_histograms(MeasureResults& r, const std::int64_t part_n[3]) const;
    void exact_every_collision(MeasureResults& r) const;
    void exact_wall(MeasureResults& r) const;
    // After the warm-up.
    bool streaming_ = false;
    double scale_ = 0, speed_scale_ = 0, wall_scale_ = 0;  // provisional units of the blocks
    double inv_scale_ = 0, inv_speed_scale_ = 0, inv_wall_scale_ = 0;
    std::int64_t n_disk_ = 0, n_part_[3] = {0, 0, 0}, n_wall_ = 0;
    double sum_impulse_ = 0, sum_speed_ = 0, sum_wall_ = 0;
    FineHistogram part_[3];  // disk-disk impulses by attribution
    FineHistogram speed_all_, speed_mixed_, wall_;
    // Base blocks: kDoubles sums and count_width_ counts per block, 2 kBlocks blocks.
    // (kSumV and kSumW are not kept: nothing reports an error of the mean speed or wall impulse.)
    enum : std::size_t { kN, kSumI, kSumV, kNonzero0, kNonzero1, kNonzero2, kMixed, kWalls, kSumW, kDoubles };
    static constexpr std::size_t kSpeedBins = 200;  // [0, 8 <v>)
    // The bin of a value as Bins has it, by a multiplication (the hot path's).
    struct BinIndex {
        bool log = false;
        double lo = 0, hi = 0, mul = 0;
        int last = 0;
        int operator()(double x) const {
            if (!(x >= lo) || !(x < hi)) return -1;
            const double f = log ? std::log(x / lo) * mul : (x - lo) * mul;
            const int k = static_cast<int>(f);
            return k < last ? k : last;
        }
    };
    BinIndex p_index_, speed_index_;
    std::size_t count_width_ = 0, off_ratio_ = 0, off_speed_ = 0, off_mixed_ = 0, off_wall_ = 0;
    std::int64_t block_length_ = 0, in_block_ = 0;
    std::uint64_t block_ = 0;  // the block being filled
    std::vector<double> block_sums_;
    std::vector<std::uint32_t> block_counts_;
    std::vector<std::int64_t> cluster_count_;
    // Per kept window with clusters (sum S, clusters), summed over blocks of windows that double
    // like the impulse blocks: windows_per_block_ windows each, 2 kBlocks at most.
    std::int64_t windows_per_block_ = 1, windows_in_block_ = 0;
    std::size_t window_rows_ = 0;
    std::vector<double> window_sums_;
    double aspect_sum_ = 0;
    std::int64_t aspect_n_ = 0;
};

}  // namespace impulse
